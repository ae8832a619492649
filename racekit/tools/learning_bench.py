"""``racekit bench learning``: how fast presets learn to lap near the limit, over seeds, in wall time and env steps.

Each preset trains once per seed, ``jobs`` runs at a time (default one; each run takes one core: at most one job
per core), for a fixed wall-clock budget (``budget.wall_s``), with a lap selection every ``every`` env steps (default:
each preset's own ``eval.select_every_steps``, so 256 PPO cars are not stopped every few hundredths of a second). The
selection laps are the learning curve: the ratio of the best deterministic lap from rest so far to ``T_ref``, the
lap the run would keep (:class:`racekit.run.runner.BestLap`). The benchmark writes, into ``out``:

- ``runs/<preset>/seed<k>/``: every run directory, as ``racekit train`` writes it;
- ``learning.csv``: every selection lap of every run (preset, seed, step, wall_s, completion, lap_time_s, ratio);
- ``learning.md``: a table per preset (each seed's final evaluation and best selection lap, then the median);
  with ``eval_track_set=NAME`` (``tum_test``) each run is also evaluated on that set of tracks once it has trained
  (``racekit evaluate RUN track_set=NAME``, in ``eval/track_set=NAME/``), and the table gives each run's median
  ratio over the set's tracks it never trained on and how many of them it completed;
- ``learning_wall.png`` and ``learning_steps.png``: the median and range over seeds of the best ratio so far
  against wall time and against env steps, with ``T_ref`` (1.0) and the classical baseline's ratio as lines.

The machine's load average is recorded beside the results; a figure is comparable only with one measured on the
same machine at the same load.
"""

from __future__ import annotations

import csv
import json
import math
import os
import platform
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from racekit.core.errors import ConfigError
from racekit.run.rundir import RunDir

# Preset name -> the overrides that select it ("default": `racekit train` as it ships).
BUILTIN_PRESETS: dict[str, list[str]] = {
    "default": [],
    "racing": ["experiment=racing"],
    "thesis": ["experiment=thesis"],
    # The thesis's formulation on a two-stage schedule that reaches whole laps within minutes: the reference curve
    # on any track (experiment=thesis's 8 stages of 400k steps spend a short budget on fractions of a lap).
    "thesis_formulation": ["experiment=thesis_formulation"],
}


@dataclass
class RunResult:
    """One preset x seed.

    Args:
        preset, seed: which run.
        laps: ``(step, wall_s, completion, lap_time_s or None)`` per selection lap.
        final: the final evaluation's summary (``summary.json``).
        ratios: each selection's median ratio to ``T_ref`` over its tracks, for a run on a track set (its
            ``lap_time_s`` are None: lap times of different tracks do not add up); None on one track.
        test: the summary of its evaluation on ``eval_track_set`` (None: not asked for).
    """

    preset: str
    seed: int
    laps: list[tuple[int, float, float, float | None]]
    final: dict[str, Any]
    ratios: list[float | None] | None = None
    test: dict[str, Any] | None = None

    @property
    def t_ref(self) -> float | None:
        value = self.final.get("t_ref_s")
        return float(value) if value else None


def preset_overrides(name: str) -> list[str]:
    """The overrides of preset ``name``: a built-in name, ``experiment=X`` for any experiment, or ``a+b`` joined
    override lists separated by ``+`` (``racing+reward=progress``)."""
    parts = name.split("+")
    head = parts[0]
    base = BUILTIN_PRESETS.get(head, [f"experiment={head}"] if "=" not in head else [head])
    return base + parts[1:]


def _train(
    preset: str, seed: int, out: Path, wall_s: float, track: str | None, every: int | None, extra: list[str]
) -> Path:
    run_dir = out / "runs" / preset / f"seed{seed}"
    overrides = [
        *preset_overrides(preset), *([f"track={track}"] if track else []), f"seed={seed}", f"budget.wall_s={wall_s}",
        *([f"eval.select_every_steps={every}"] if every else []), "log.tensorboard=false", "log.progress_bar=false",
        f"hydra.run.dir='{run_dir}'", *extra,
    ]  # fmt: skip  # quoted: a joined preset's folder (racing+track_set=x) has an '=' Hydra's grammar refuses
    if (RunDir(run_dir).eval.summary).exists():
        print(f"racekit bench learning: {run_dir} is done, kept", flush=True)
        return run_dir
    run_dir.mkdir(parents=True, exist_ok=True)
    print(f"racekit bench learning: {preset} seed {seed}: racekit train {' '.join(overrides)}", flush=True)
    with open(run_dir / "bench.log", "w") as log:
        code = subprocess.call([sys.executable, "-m", "racekit.tools.cli", "train", *overrides], stdout=log, stderr=log)
    if code != 0:
        raise ConfigError(f"racekit bench learning: {preset} seed {seed} failed (exit {code}); see {run_dir}/bench.log")
    return run_dir


def _read(preset: str, seed: int, run_dir: Path) -> RunResult:
    run = RunDir(run_dir)
    laps: list[tuple[int, float, float, float | None]] = []
    if run.selection_laps.exists():
        with open(run.selection_laps) as handle:
            for row in csv.DictReader(handle):
                lap = float(row["lap_time_s"]) if row["lap_time_s"] else None
                laps.append((int(row["step"]), float(row["wall_s"]), float(row["completion"]), lap))
    final = json.loads(run.eval.summary.read_text())
    ratios = _set_ratios(run) if final.get("track_set") else None
    return RunResult(preset, seed, laps, final, ratios)


def _set_ratios(run: RunDir) -> list[float | None]:
    """Each selection's median ratio (``logs/selection_laps.csv``'s ``ratio``) of a run on a track set."""
    if not run.selection_laps.exists():
        return []
    with open(run.selection_laps) as handle:
        return [float(row["ratio"]) if row.get("ratio") else None for row in csv.DictReader(handle)]


def evaluate_on(run_dir: Path, track_set: str) -> dict[str, Any]:
    """The run's evaluation on the track set ``track_set`` (``racekit evaluate RUN track_set=NAME``; kept where it
    is already there), its summary.

    Raises:
        ConfigError: the evaluation failed (its log is ``eval_<set>.log`` in the run).
    """
    summary = RunDir(run_dir).evaluation(f"track_set={track_set}").summary
    if not summary.exists():
        log_path = run_dir / f"eval_{track_set}.log"
        args = [sys.executable, "-m", "racekit.tools.cli", "evaluate", str(run_dir), f"track_set={track_set}"]
        with open(log_path, "w") as log:
            if subprocess.call(args, stdout=log, stderr=log) != 0:
                raise ConfigError(f"racekit bench learning: evaluating {run_dir} on {track_set} failed; see {log_path}")
    return dict(json.loads(summary.read_text()))


def trains_on_a_set(preset: str, extra: list[str]) -> bool:
    """Whether ``preset`` (with the bench's ``extra`` overrides) trains on a track set (then the bench's default
    ``track=oval`` is not added: it would be ignored for the set's first track, and the baseline is skipped)."""
    from racekit.core.config import load_spec

    return bool(load_spec([*preset_overrides(preset), *extra]).track_set.enabled)


def best_so_far(result: RunResult, xs: np.ndarray, by: str) -> np.ndarray:
    """The best selection lap's ratio to ``T_ref`` at or before each ``xs`` (wall seconds or env steps; NaN
    before the first completed lap)."""
    out = np.full(xs.shape, np.nan)
    t_ref = result.t_ref
    if result.ratios is not None:  # a track set's selections: their median ratio
        ratios = result.ratios
    elif t_ref:
        ratios = [None if lap[3] is None else lap[3] / t_ref for lap in result.laps]
    else:
        return out
    best = math.inf
    points = sorted(
        ((lap[1] if by == "wall" else lap[0], ratio) for lap, ratio in zip(result.laps, ratios, strict=True)),
        key=lambda p: p[0],
    )
    j = 0
    for i, x in enumerate(xs):
        while j < len(points) and points[j][0] <= x:
            ratio = points[j][1]
            if ratio is not None:
                best = min(best, ratio)
            j += 1
        out[i] = best if math.isfinite(best) else np.nan
    return out


def baseline_ratio(track: str | None, out: Path, vehicle: str | None = None) -> float | None:
    """The classical baseline's ratio on the track (``racekit evaluate controller=baseline``), None where it could
    not be driven.

    Args:
        track: the track option (None: the baseline's default).
        out: the benchmark's folder (the baseline's run goes to ``baseline/``).
        vehicle: the car the presets drove (None: the baseline's default car).
    """
    target = out / "baseline"
    summary = target / "summary.json"
    if not summary.exists():
        args = [sys.executable, "-m", "racekit.tools.cli", "evaluate", "controller=baseline"]
        args += [f"track={track}"] if track else []
        args += [f"vehicle={vehicle}"] if vehicle else []
        with open(out / "baseline.log", "w") as log:
            if subprocess.call([*args, f"out={target}"], stdout=log, stderr=log) != 0:
                return None
    data = json.loads(summary.read_text())
    ratio = data.get("ratio")
    return float(ratio) if ratio else None


def _median_range(curves: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Median, best and worst over seeds; a seed without a lap yet counts as infinitely slow, so the median is
    finite only where at least half the seeds have lapped (as the table's median)."""
    stack = np.where(np.isnan(np.vstack(curves)), np.inf, np.vstack(curves))
    median, low, high = np.median(stack, axis=0), stack.min(axis=0), stack.max(axis=0)
    return tuple(np.where(np.isfinite(a), a, np.nan) for a in (median, low, high))  # type: ignore[return-value]


def write_results(results: list[RunResult], out: Path, baseline: float | None, meta: dict[str, Any]) -> str:
    """``learning.csv``, ``learning.md`` and the two figures; return the markdown."""
    import matplotlib  # imported on call: the training runs are subprocesses, only the figures need it

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with open(out / "learning.csv", "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["preset", "seed", "step", "wall_s", "completion", "lap_time_s", "ratio"])
        for r in results:
            for i, (step, wall, completion, lap) in enumerate(r.laps):
                value = r.ratios[i] if r.ratios is not None else (lap / r.t_ref if (lap and r.t_ref) else None)
                ratio = "" if value is None else f"{value:.4f}"
                writer.writerow([r.preset, r.seed, step, wall, completion, "" if lap is None else lap, ratio])
    presets = list(dict.fromkeys(r.preset for r in results))
    tested = any(r.test for r in results)
    test_names = sorted({str(r.test.get("track")) for r in results if r.test})
    lines = [
        f"# Learning benchmark: {meta['track'] or 'the preset tracks'}, {meta['wall_s']:g} s of training per run",
        "",
        f"Machine: {meta['machine']}; load average before / after: {meta['load_before']} / {meta['load_after']}; "
        f"{meta['jobs']} run(s) side by side (each one torch and one numba thread).",
        f"Command: `{meta['command']}`. Ratios: the deterministic lap from rest against `T_ref` (1.00 is the limit).",
        f"Classical baseline (LQR on the T_ref plan): {baseline:.3f}." if baseline else "No baseline ratio.",
        *(
            [f"Test: each run's kept model on {', '.join(test_names)}, every track alone; the median ratio over the "
             "tracks it never trained on (a track without a lap counts as infinitely slow) and how many it completed."]
            if tested else []
        ),
        "",
        "| preset | seed | env steps | final lap, s | T_ref, s | final ratio | best selection ratio |"
        + (" unseen median ratio | unseen completed |" if tested else ""),
        "|---|---|---|---|---|---|---|" + ("---|---|" if tested else ""),
    ]  # fmt: skip
    for preset in presets:
        finals: list[float] = []
        bests: list[float] = []
        unseen_ratios: list[float] = []
        for r in (r for r in results if r.preset == preset):
            lap, t_ref = (r.final.get("lap_time_s") or {}).get("best"), r.t_ref
            final_ratio: float | None = float(r.final["ratio"]) if r.final.get("ratio") else None
            best = best_so_far(r, np.array([math.inf]), "wall")[0]
            steps = r.final.get("train", {}).get("steps", "")
            finals.append(final_ratio if final_ratio else math.inf)
            bests.append(best if np.isfinite(best) else math.inf)
            completion = float(r.final.get("completion") or 0.0)
            final_text = f"{final_ratio:.3f}" if final_ratio else f"off at {completion:.0%}"
            best_text = f"{best:.3f}" if np.isfinite(best) else "none"
            lap_text = f"{lap:.2f}" if lap else ("set" if r.final.get("track_set") else "not completed")
            name = f"{preset} (demonstrations)" if r.final.get("demonstrations") else preset
            t_ref_text = f"{t_ref:.2f}" if t_ref else ""
            row = f"| {name} | {r.seed} | {steps} | {lap_text} | {t_ref_text} | {final_text} | {best_text} |"
            if tested:
                unseen = ((r.test or {}).get("track_set") or {}).get("unseen") or {}
                value = unseen.get("median_ratio")
                unseen_ratios.append(float(value) if value else math.inf)
                done = f"{unseen.get('completed', 0)}/{unseen.get('tracks', 0)}" if unseen else "—"
                row += f" {_fmt(value) if value else 'none'} | {done} |"
            lines.append(row)
        median_row = (
            f"| **{preset}** | median | | | | **{_fmt(float(np.median(finals)))}** | "
            f"**{_fmt(float(np.median(bests)))}** |"
        )
        if tested:
            median_row += f" **{_fmt(float(np.median(unseen_ratios)))}** | |"
        lines.append(median_row)
    text = "\n".join(lines) + "\n"
    (out / "learning.md").write_text(text)
    for by, label in (("wall", "wall time, s"), ("steps", "env steps")):
        fig, ax = plt.subplots(figsize=(7.5, 4.5))
        for preset in presets:
            runs = [r for r in results if r.preset == preset]
            top = (
                max((lap[1] if by == "wall" else lap[0]) for r in runs for lap in r.laps)
                if any(r.laps for r in runs)
                else 1.0
            )
            xs = np.linspace(0.0, top, 200)
            median, low, high = _median_range([best_so_far(r, xs, by) for r in runs])
            demos = " with demonstrations" if any(r.final.get("demonstrations") for r in runs) else ""
            (line,) = ax.plot(xs, median, label=f"{preset}{demos} (median of {len(runs)})")
            ax.fill_between(
                xs, low, np.where(np.isnan(high) & ~np.isnan(low), 3.0, high), color=line.get_color(), alpha=0.2
            )
            # Each run's final evaluation (the kept model's lap from rest), where the run ended.
            ends = [
                (r.final.get("train", {}).get("wall_time_s" if by == "wall" else "steps"), r.final.get("ratio"))
                for r in runs
            ]
            ends = [(x, y) for x, y in ends if x is not None and y]
            if ends:
                ax.scatter(*zip(*ends, strict=True), color=line.get_color(), marker="x", zorder=3)
        ax.axhline(1.0, color="k", lw=1, ls="--", label="T_ref (the limit)")
        if baseline:
            ax.axhline(baseline, color="grey", lw=1, ls=":", label=f"classical baseline ({baseline:.2f})")
        ax.set_xlabel(label)
        ax.set_ylabel("best selection lap so far / T_ref (x: final evaluation)")
        ax.set_ylim(0.9, 3.0)
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(out / f"learning_{by}.png", dpi=110)
        plt.close(fig)
    return text


def _fmt(value: float) -> str:
    return f"{value:.3f}" if math.isfinite(value) else "none"


def _load() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "unknown"


def main(args: list[str]) -> int:
    """``racekit bench learning [presets=a,b] [seeds=3] [wall_s=900] [track=NAME] [every=STEPS] [jobs=1] [out=DIR]
    [eval_track_set=NAME] [OVERRIDES]``: every other ``KEY=VALUE`` is an override of every run; ``jobs`` runs side
    by side (at most one per core: each takes one core); ``eval_track_set`` evaluates each trained run on that
    track set too (``tum_test``: the circuits no preset trains on). A preset that trains on a track set gets no
    ``track=`` unless one is given."""
    options: dict[str, str] = {}
    extra: list[str] = []
    keys = ("presets", "seeds", "wall_s", "track", "every", "out", "jobs", "eval_track_set")
    for arg in args:
        key, sep, value = arg.partition("=")
        if sep and key in keys:
            options[key] = value
        elif sep:
            extra.append(arg)
        else:
            raise ConfigError(f"racekit bench learning: '{arg}' is not KEY=VALUE (keys: {', '.join(keys)})")
    try:
        seeds = int(options.get("seeds", "3"))
        wall_s = float(options.get("wall_s", "900"))
        every = int(options["every"]) if options.get("every") else None
    except ValueError as exc:
        raise ConfigError(f"racekit bench learning: seeds, wall_s and every must be numbers ({exc})") from None
    if seeds < 1 or wall_s <= 0 or (every is not None and every < 1):
        raise ConfigError("racekit bench learning: seeds >= 1, wall_s > 0 and every >= 1")
    presets = [p for p in options.get("presets", "default,racing,thesis").split(",") if p]
    track = options.get("track", "oval") or None
    test_set = options.get("eval_track_set") or None
    # A preset on a track set drives its set: the default track=oval would stand in for its first track.
    on_set = {p: "track" not in options and trains_on_a_set(p, extra) for p in presets}
    out = Path(options.get("out", f"outputs/bench_learning/{time.strftime('%Y-%m-%d_%H-%M-%S')}"))
    out.mkdir(parents=True, exist_ok=True)
    meta = {
        "track": track if not all(on_set.values()) else "the preset track sets",
        "wall_s": wall_s,
        "jobs": options.get("jobs", "1"),
        "load_before": _load(),
        "command": "racekit bench learning " + " ".join(args),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}",
    }
    jobs = int(options.get("jobs", "1"))
    if jobs < 1:
        raise ConfigError("racekit bench learning: jobs >= 1")
    runs = [(preset, seed) for preset in presets for seed in range(seeds)]
    # Side by side, each run gets one numba thread (unless told otherwise), so runs do not fight over the cores.
    if jobs > 1 and not any(arg.startswith("threads.numba=") for arg in extra):
        extra = [*extra, "threads.numba=1"]
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        dirs = list(
            pool.map(lambda run: _train(run[0], run[1], out, wall_s, None if on_set[run[0]] else track, every, extra),
                     runs)
        )  # fmt: skip
    results = [_read(preset, seed, run_dir) for (preset, seed), run_dir in zip(runs, dirs, strict=True)]
    if test_set:
        for result, run_dir in zip(results, dirs, strict=True):
            result.test = evaluate_on(run_dir, test_set)
    # The baseline drives the car the presets drove (a preset may name its own, as racing_deepracer does); none
    # where every preset drives a set (the baseline laps one track).
    vehicles = {str(r.final["vehicle"]) for r in results if r.final.get("vehicle")}
    baseline = None
    if not all(on_set.values()):
        baseline = baseline_ratio(track, out, vehicles.pop() if len(vehicles) == 1 else None)
    meta["load_after"] = _load()
    print(write_results(results, out, baseline, meta))
    print(f"racekit bench learning: results in {out}")
    return 0
