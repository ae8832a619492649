"""Where training episodes start when they start on the limit's plan (``random_start.from_plan``): how many start
with the car's centre off the road, as racekit places them and as an unclipped sideways shift would.

Run from the repository root: ``.venv/bin/python benchmarks/start_placement.py [N]`` (seconds a track once the
limits are cached; N starts per track, default 4096). For each preset it draws N plan starts through the env's own
reset (the standing starts left out) and counts the cars whose centre is off the road before their first step;
then the same plan points shifted by ``rng.uniform(-lateral_m, lateral_m)`` along the plan's normal, the rule
before the shift was clipped to the road (2026-12-18), counted the same way. Results:
``docs/results/learning/2026-12-18-starts/README.md``.
"""

from __future__ import annotations

import sys

import numpy as np

from racekit.core.config import load_spec
from racekit.envs import RaceCore

PRESETS = (
    ["experiment=racing_batched", "track=oval"],
    ["experiment=racing_batched", "track=spielberg"],
    ["experiment=racing_deepracer"],
)


def main(n: int = 4096) -> None:
    print(f"{'preset':<45} {'lateral_m':>9} {'off the road now':>16} {'unclipped':>9}")
    for overrides in PRESETS:
        spec = load_spec([*overrides, "curriculum.random_start.standing_share=0.0"])
        core = RaceCore(spec, n=n, seed=0)
        core.reset()
        assert core.snap is not None and core.start_plan is not None
        now = float(np.mean(~core.snap.on_road))
        plan, lateral = core.start_plan, spec.curriculum.random_start.lateral_m
        rng = np.random.default_rng(0)
        j = rng.integers(0, len(plan), n)
        shift = rng.uniform(-lateral, lateral, n)
        xy = np.stack([plan.x[j] - shift * np.sin(plan.yaw[j]), plan.y[j] + shift * np.cos(plan.yaw[j])], axis=1)
        unclipped = float(np.mean(~core.track.contains(xy)))
        print(f"{' '.join(overrides):<45} {lateral:>9.2f} {now:>16.1%} {unclipped:>9.1%}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 4096)
