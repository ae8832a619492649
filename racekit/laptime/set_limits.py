"""``racekit optimal`` on a track set: every member's limit, solved once and cached, ``jobs`` solves at a time.

A run on a set solves each member's limit before training's clock starts, one after the other, minutes a circuit:
on the 20 TUM circuits that is hours before the first step. Solved here first, side by side, the run reads them all
from the cache. Each solve runs in a process of its own (the solver holds the GIL and keeps its own memory), with
one BLAS and OpenMP thread each so that ``jobs`` solves share the machine's cores instead of fighting over them.
"""

from __future__ import annotations

import csv
import os
import time
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from racekit.core.spec import ExperimentSpec
from racekit.laptime.envelope import Envelope

# Threads a solve's native libraries may start: one each, ``jobs`` solves side by side.
_ONE_THREAD = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


@dataclass(frozen=True)
class MemberLimit:
    """One member's limit as ``racekit optimal`` on a set reports it.

    Args:
        track: the member as the set names it.
        t_ref_s: the flying lap's limit, s (None: the solver did not converge; the estimate on pybullet).
        t_ref_standing_s: the limit from rest at the start line, s, what evaluations compare with.
        wall_s: this solve's wall time, s (a cached entry: the time to read it).
        cached: read from the cache, not solved.
        out: the member's folder (``limit.json``, ``line.csv``, ``line.png``).
    """

    track: str
    t_ref_s: float | None
    t_ref_standing_s: float | None
    wall_s: float
    cached: bool
    out: str


@dataclass(frozen=True)
class SolveOptions:
    """What every member's solve shares (``racekit optimal``'s options; None: the solver's default).

    Args:
        ds: grid step, m.
        margin_m: edge margin, m.
        max_iter: IPOPT's iteration cap per solve.
        use_cache: read and write the limit cache.
        check_mesh: also solve at ``ds / 2`` (the mesh check; an evaluation's solve skips it).
        envelope: an envelope identified in another backend (pybullet): the estimated limit.
    """

    ds: float | None = None
    margin_m: float | None = None
    max_iter: int = 3000
    use_cache: bool = True
    check_mesh: bool = True
    envelope: Envelope | None = None


def solve_member(name: str, spec: ExperimentSpec, options: SolveOptions, out: Path) -> MemberLimit:
    """Solve (or read) the limit of ``spec``'s car on its one track and write its outputs into ``out``.

    Args:
        name: the member as the set names it.
        spec: the spec of that track alone (:meth:`~racekit.core.spec.ExperimentSpec.per_track`).
        options: the solve's settings.
        out: the member's output folder.
    """
    from racekit.envs.core import build_track
    from racekit.laptime.limit import solve_limit
    from racekit.laptime.outputs import write_outputs

    track = build_track(spec)
    start = time.perf_counter()
    entry = solve_limit(
        track, spec.vehicle, ds=options.ds, margin_m=options.margin_m, check_mesh=options.check_mesh,
        max_iter=options.max_iter, use_cache=options.use_cache, envelope=options.envelope,
    )  # fmt: skip
    wall = time.perf_counter() - start
    write_outputs(entry, track, out)
    estimated = bool(entry.get("estimated"))
    return MemberLimit(
        track=name,
        t_ref_s=entry.get("t_est_s") if estimated else entry.get("t_ref_s"),
        t_ref_standing_s=entry.get("t_est_standing_s") if estimated else entry.get("t_ref_standing_s"),
        wall_s=round(wall, 1),
        cached=bool(entry["stats"].get("cache_hit")),
        out=str(out),
    )


@contextmanager
def _one_thread_children() -> Iterator[None]:
    """Children spawned inside inherit one thread per native library (set before they import numpy)."""
    saved = {k: os.environ.get(k) for k in _ONE_THREAD}
    os.environ.update(dict.fromkeys(_ONE_THREAD, "1"))
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def solve_set(
    members: list[tuple[str, ExperimentSpec]], options: SolveOptions, out: Path, jobs: int = 1, echo: Any = print
) -> list[MemberLimit]:
    """Every member's limit, ``jobs`` at a time; the results in the set's order, ``out/limits.csv`` beside them.

    Args:
        members: ``(name, spec of that track alone)`` in the set's order.
        options: the solves' settings.
        out: the set's folder: one folder per member (:func:`~racekit.run.track_sets.folder_name`).
        jobs: solves side by side (processes; 1: one after the other in this process).
        echo: prints a line as each member finishes.
    """
    from racekit.run.track_sets import folder_name

    folders = [out / folder_name(name) for name, _ in members]
    results: dict[str, MemberLimit] = {}

    def done(result: MemberLimit) -> None:
        results[result.track] = result
        how = "cached" if result.cached else f"solved in {result.wall_s:.0f} s"
        echo(f"racekit optimal: {len(results)}/{len(members)} {result.track}: T_ref {_s(result.t_ref_s)} flying, "
             f"{_s(result.t_ref_standing_s)} from rest ({how})")  # fmt: skip

    if jobs <= 1:
        for (name, spec), folder in zip(members, folders, strict=True):
            done(solve_member(name, spec, options, folder))
    else:
        with _one_thread_children(), ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn")) as pool:
            futures = [
                pool.submit(solve_member, name, spec, options, folder)
                for (name, spec), folder in zip(members, folders, strict=True)
            ]
            for future in as_completed(futures):
                done(future.result())
    ordered = [results[name] for name, _ in members]
    write_table(ordered, out / "limits.csv")
    return ordered


def write_table(results: list[MemberLimit], path: Path) -> None:
    """The set's limits as CSV, one row per member."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fields = list(MemberLimit.__dataclass_fields__)
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        writer.writerows(asdict(r) for r in results)


def format_set(results: list[MemberLimit]) -> str:
    """The table ``racekit optimal`` prints for a set."""
    lines = [f"{'track':<28} {'T_ref flying':>12} {'from rest':>10} {'solve':>9}"]
    for r in results:
        solve = "cached" if r.cached else f"{r.wall_s:.0f} s"
        lines.append(f"{r.track:<28} {_s(r.t_ref_s):>12} {_s(r.t_ref_standing_s):>10} {solve:>9}")
    return "\n".join(lines)


def _s(value: float | None) -> str:
    return f"{value:.2f} s" if value is not None else "none"
