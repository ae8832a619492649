"""Writes the limits racekit ships (racekit/data/limits/, :mod:`racekit.laptime.shipped`) from this machine's cache.

Solve them first (hours on a 2-core machine; docs/multitrack.md), with the cars the presets drive:

    racekit optimal track_set=tum_train check_mesh=false jobs=2
    racekit optimal track_set=tum_test check_mesh=false jobs=2
    racekit optimal experiment=racing_deepracer_multitrack track_set=deepracer_train check_mesh=false jobs=2
    racekit optimal experiment=racing_deepracer_multitrack track_set=deepracer_test check_mesh=false jobs=2

then, from the repository root: ``.venv/bin/python benchmarks/ship_limits.py``. It ships every problem of
:func:`racekit.laptime.shipping.problems` whose entry the cache holds solved (``T_ref`` converged, every check
passed), deletes the shipped files that are no longer among those problems (a track, a car or the solver changed:
nothing would read them), and lists the problems it could not ship.
"""

from __future__ import annotations

import sys

from racekit.laptime import cache, shipped, shipping
from racekit.laptime.entry import as_entry


def main() -> int:
    wanted = {stem: (track, vehicle) for stem, track, vehicle in shipping.problems()}
    written, missing = 0, []
    for stem, (track, vehicle) in sorted(wanted.items()):
        data = cache.load_json(stem, cache.LIMITS)  # this machine's solve (never a shipped file)
        if data is None or data.get("t_ref_s") is None or data.get("estimated") or not data.get("checks_ok"):
            why = "not solved" if data is None else "not converged or a check failed"
            missing.append(f"{track} ({vehicle}): {why}")
            continue
        shipped.write(as_entry(data), stem)
        written += 1
    stale = [name for name in shipped.names() if name not in wanted]
    for name in stale:
        shipped.path_of(name).unlink()
    size = sum(shipped.path_of(name).stat().st_size for name in shipped.names())
    print(f"shipped {written} of {len(wanted)} limits ({size / 1e6:.1f} MB), removed {len(stale)} stale")
    for line in missing:
        print(f"  not shipped: {line}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
