"""``racekit report DIR``: tables and figures over a run, a multirun, or a tune study.

A *member* is one run directory: ``DIR`` itself when it is a run, otherwise every run found below it (Hydra's
``multirun/<date>/<time>/<job>/``, ``racekit tune``'s ``trial_<n>/``). Each member gives one row: its overrides
(those that differ between members), status, completion, best and mean lap time, the limit ``t_ref_s`` and the
ratio to it, steps and wall time. A member that failed (``error.json``, written by the train task) or never
finished shows as such, with its error, and the rest of the report goes on.

Two more tables follow: per stage (each stage's model evaluated on the whole track, from ``racekit evaluate RUN
model=stages``, beside the stage's training episodes) and per car (one model on other cars, from ``racekit evaluate
RUN vehicle=A,B,...``). The reference results a run's experiment declares (``references: [thesis]``, read from the
run's ``.hydra/config.yaml``; :mod:`racekit.core.reference_results`) stand beside racekit's, each in columns named
by its label (``thesis_completion``, ...); a run that declares none gets racekit's numbers only.

An evaluation on a track set (``racekit evaluate RUN track_set=tum_test``, or a run trained on one) adds a section
per track: each track's completion, best lap, ``T_ref`` and ratio, trained or unseen, and per evaluation the median
ratio over the trained and over the unseen tracks (``tracks.csv``, ``sets.csv``).

Everything is written to ``DIR/report/``: ``report.md`` (also printed), ``members.csv``, ``stages.csv``,
``transfer.csv``, and ``members.png``, ``stages.png``, ``transfer.png``.
"""

from __future__ import annotations

import contextlib
import csv
import functools
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from racekit.core import reference_results
from racekit.core.catalog import options
from racekit.core.errors import ConfigError
from racekit.run.rundir import RunDir

DASH = "—"
# Folders inside a run that never hold another run.
_RUN_PARTS = {".hydra", "models", "logs", "eval", "figures", "report", ".submitit"}


@dataclass
class Member:
    """One run directory and what it left behind.

    Args:
        name: its path relative to the report's directory (``.`` for a single run).
        path: the run directory.
        overrides: its Hydra overrides (``.hydra/overrides.yaml``).
        status: ``ok`` (evaluated), ``failed`` (an error record, or nothing at all), ``incomplete`` (a checkpoint
            but no evaluation: still running, or killed; ``racekit train resume=`` finishes it), or for a
            ``racekit tune`` trial ``pruned`` or ``interrupted``.
        error: the error's one-line message for a failed or incomplete member.
        summary: ``eval/summary.json``.
        evaluations: the summaries of later ``racekit evaluate`` runs (``eval/<tag>/summary.json``), each with
            its ``tag``.
        config: the composed config (``.hydra/config.yaml``), or None.
    """

    name: str
    path: Path
    overrides: list[str]
    status: str
    error: str | None = None
    summary: dict[str, Any] | None = None
    evaluations: list[dict[str, Any]] = field(default_factory=list)
    config: dict[str, Any] | None = None
    progress: dict[str, Any] | None = None


def _is_run(path: Path) -> bool:
    run = RunDir(path)
    return any(p.exists() for p in (run.overrides, run.error, run.progress))


def _natural(path: Path) -> list[Any]:
    """Sort key: ``2`` before ``10``."""
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", str(path))]


def find_runs(root: Path) -> list[Path]:
    """``root`` if it is a run, else every run below it (depth-first, naturally sorted, runs not searched inside)."""
    if not root.is_dir():
        raise ConfigError(f"{root}: no such directory")
    if _is_run(root):
        return [root]
    found: list[Path] = []

    def walk(folder: Path, depth: int) -> None:
        for child in sorted((c for c in folder.iterdir() if c.is_dir()), key=_natural):
            if child.name in _RUN_PARTS or child.name.startswith("."):
                continue
            if _is_run(child):
                found.append(child)
            elif depth < 4:
                walk(child, depth + 1)

    walk(root, 0)
    if not found:
        raise ConfigError(f"{root}: no racekit runs found (a run has .hydra/overrides.yaml or models/progress.json)")
    return found


def _read_json(path: Path) -> dict[str, Any] | None:
    try:
        value = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return value if isinstance(value, dict) else None


def _error_line(error: dict[str, Any]) -> str:
    """The message of an ``error.json``: the exception line of a traceback, or the racekit error's text."""
    text = str(error.get("error", "")).strip()
    lines = [line for line in text.splitlines() if line.strip()]
    if error.get("type") == "internal" and lines:
        return lines[-1].strip()
    return " ".join(line.strip() for line in lines) or "unknown error"


def load_member(path: Path, root: Path) -> Member:
    """Read one run directory; never raises for a broken run (it becomes a failed member)."""
    name = "." if path == root else str(path.relative_to(root))
    run = RunDir(path)
    overrides: list[str] = []
    with contextlib.suppress(OSError, yaml.YAMLError, TypeError):
        overrides = [str(o) for o in yaml.safe_load(run.overrides.read_text()) or []]
    config = None
    with contextlib.suppress(OSError, yaml.YAMLError):
        config = yaml.safe_load(run.config.read_text())
    member = Member(name, path, overrides, "ok", config=config if isinstance(config, dict) else None)
    member.progress = _read_json(run.progress)
    member.summary = _read_json(run.summary)
    error = _read_json(run.error)
    if error is not None:
        # `racekit tune` records trials it pruned or that were interrupted the same way; they are not failures.
        kind = str(error.get("type", ""))
        member.status = kind if kind in ("pruned", "interrupted") else "failed"
        member.error = _error_line(error)
    elif member.summary is None:
        if member.progress is not None:
            steps = member.progress.get("total_steps", 0)
            member.status = "incomplete"
            member.error = f"no evaluation yet: stopped at {steps} steps (racekit train resume={path})"
        else:
            member.status, member.error = "failed", "no summary, no checkpoint and no error record"
    for summary_path in sorted(run.eval.root.glob(f"*/{run.summary.name}"), key=_natural):
        summary = _read_json(summary_path)
        if summary is not None:
            member.evaluations.append({**summary, "tag": summary_path.parent.name})
    return member


def load_members(root: Path) -> list[Member]:
    """Every member of the report over ``root`` (see :func:`find_runs`)."""
    return [load_member(p, root) for p in find_runs(root)]


# ------------------------------------------------------------------------------------------------ tables


def _fmt(value: Any, spec: str = "", unit: str = "") -> str:
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return DASH
    return f"{value:{spec}}{unit}"


def _lap(summary: dict[str, Any] | None, key: str) -> float | None:
    lap = (summary or {}).get("lap_time_s")
    return None if not lap else lap.get(key)


def _ratio(summary: dict[str, Any] | None) -> float | None:
    """``ratio`` from the summary; else best lap / ``t_ref_s`` where both are there."""
    if not summary:
        return None
    if summary.get("ratio") is not None:
        return float(summary["ratio"])
    best, t_ref = _lap(summary, "best"), summary.get("t_ref_s")
    return best / t_ref if (best is not None and t_ref) else None


def _worst_corner(summary: dict[str, Any] | None) -> str | None:
    """The corner the best lap lost the most in against the limit's plan (``T2 (s=544-777 m) +2.10 s``)."""
    worst = ((summary or {}).get("telemetry") or {}).get("worst_corners") or []
    return f"{worst[0]['corner']} {worst[0]['time_lost_s']:+.2f} s" if worst else None


def _varying(members: list[Member]) -> dict[str, list[str]]:
    """Each member's overrides that not every member shares (all of them for a single run)."""
    if len(members) == 1:
        return {members[0].name: members[0].overrides}
    common = set.intersection(*(set(m.overrides) for m in members)) if members else set()
    return {m.name: [o for o in m.overrides if o not in common] for m in members}


MEMBER_COLUMNS = [
    "member", "overrides", "status", "completion", "laps", "best_lap_s", "mean_lap_s", "t_ref_s", "ratio",
    "worst_corner", "steps", "wall_time_s", "error",
]  # fmt: skip


def member_rows(members: list[Member]) -> list[dict[str, Any]]:
    """One row per member (``MEMBER_COLUMNS``); None where there is no value."""
    varying = _varying(members)
    rows = []
    for m in members:
        s = m.summary
        train = (s or {}).get("train") or {}
        steps = train.get("steps", (m.progress or {}).get("total_steps"))
        rows.append(
            {
                "member": m.name,
                "overrides": " ".join(varying[m.name]),
                "status": m.status,
                "completion": None if s is None else s.get("completion"),
                "laps": None if s is None else f"{s.get('laps_completed', 0)}/{s.get('episodes', 0)}",
                "best_lap_s": _lap(s, "best"),
                "mean_lap_s": _lap(s, "mean"),
                "t_ref_s": (s or {}).get("t_ref_s"),
                "ratio": _ratio(s),
                "worst_corner": _worst_corner(s),
                "steps": steps,
                "wall_time_s": train.get("wall_time_s"),
                "error": m.error,
            }
        )
    return rows


def _stage_fractions(member: Member) -> list[float]:
    stages = ((member.config or {}).get("curriculum") or {}).get("stages") or []
    return [float(st.get("fraction", float("nan"))) for st in stages if isinstance(st, dict)]


def _training_by_stage(member: Member) -> dict[int, dict[str, Any]]:
    """From ``logs/episodes.csv``: per stage the training episodes, last step, mean and best episode reward, and
    the mean share of the (stage's) lap driven."""
    path = member.path / "logs" / "episodes.csv"
    if not path.exists():
        return {}
    with open(path) as handle:
        rows = list(csv.DictReader(handle))
    out: dict[int, dict[str, Any]] = {}
    for stage in sorted({int(r["stage"]) for r in rows}):
        mine = [r for r in rows if int(r["stage"]) == stage]
        rewards = np.array([float(r["reward"]) for r in mine])
        out[stage] = {
            "train_episodes": len(mine),
            "train_last_step": max(int(r["step"]) for r in mine),
            "train_mean_reward": float(rewards.mean()),
            "train_best_reward": float(rewards.max()),
        }
    return out


@functools.cache
def _reference(entry: str) -> dict[str, Any]:
    return reference_results.load(entry)


def _preset_references(overrides: list[str]) -> list[str]:
    """What the ``experiment=NAME`` among ``overrides`` declares now (for runs recorded before ``references``)."""
    chosen = [o.split("=", 1)[1] for o in overrides if o.startswith("experiment=")]
    if not chosen:
        return []
    for option in options("experiment"):
        if option.name == chosen[-1]:
            with contextlib.suppress(OSError, yaml.YAMLError):
                preset = yaml.safe_load(option.path.read_text())
                return [str(r) for r in (preset or {}).get("references") or []]
    return []


def references(member: Member) -> list[dict[str, Any]]:
    """The reference results ``member``'s experiment declares: its composed config's ``references``, or for a run
    whose config predates the key, its ``experiment=`` preset's; loaded (each with its ``label``)."""
    config = member.config or {}
    declared = config.get("references") if "references" in config else _preset_references(member.overrides)
    try:
        return [_reference(str(entry)) for entry in declared or []]
    except ConfigError as exc:
        raise ConfigError(f"{member.path}: references: {exc}") from None


def thesis_results() -> dict[str, Any]:
    """The thesis's tables 5 and 6 (``racekit/data/thesis.yaml``, with their source): ``references: [thesis]``."""
    return _reference("thesis")


TRAINING_KEYS = ("train_episodes", "train_last_step", "train_mean_reward", "train_best_reward")
STAGE_COLUMNS = [
    "member", "stage", "fraction", "train_episodes", "train_last_step", "train_mean_reward", "train_best_reward",
    "eval_episodes", "completion", "mean_lap_s", "best_lap_s", "ratio", "lap_vs_best_stage",
]  # fmt: skip
# A reference's columns, after racekit's, prefixed by its label (thesis_completion, ...).
STAGE_REFERENCE_KEYS = ("completion", "lap_s", "lap_vs_best_stage")
TRANSFER_REFERENCE_KEYS = ("completion", "lap_s")


def _labels(members: list[Member], table: str) -> list[str]:
    """The labels of the references with a ``table`` (``stages``, ``vehicles``) that any member declares."""
    return list(dict.fromkeys(r["label"] for m in members for r in references(m) if r.get(table)))


def reference_columns(members: list[Member], table: str, keys: tuple[str, ...]) -> list[str]:
    """The columns the declared references add to ``table``."""
    return [f"{label}_{key}" for label in _labels(members, table) for key in keys]


def stage_rows(members: list[Member]) -> list[dict[str, Any]]:
    """The thesis's table 5 for each member: every stage, its training episodes and the whole-track evaluation of
    its model (``racekit evaluate RUN model=stages``; empty where not evaluated).

    ``lap_vs_best_stage`` is a stage's mean lap over the fastest stage's mean lap: on different tracks it is the
    part of the table that compares with the thesis.
    """
    rows: list[dict[str, Any]] = []
    for m in members:
        fractions = _stage_fractions(m)
        training = _training_by_stage(m)
        # The stage's model on the training car and track (whatever the evaluation's overrides said).
        vehicle = (m.summary or {}).get("vehicle") or ((m.config or {}).get("vehicle") or {}).get("name")
        track = (m.summary or {}).get("track")
        evals: dict[int, dict[str, Any]] = {}
        for ev in m.evaluations:
            model = str(ev.get("model", ""))
            same = (vehicle is None or ev.get("vehicle") == vehicle) and (track is None or ev.get("track") == track)
            if model.startswith("stage_") and model[6:].isdigit() and same:
                evals[int(model[6:])] = ev  # the last evaluation of a stage wins
        if not training and not evals:
            continue  # a member that never trained (failed before its first stage) has no stages to show
        n = max([len(fractions), *(k + 1 for k in training), *(k + 1 for k in evals)], default=0)
        mine: list[dict[str, Any]] = []
        for stage in range(n):
            e: dict[str, Any] | None = evals.get(stage)
            t = training.get(stage, {})
            mine.append(
                {
                    "member": m.name,
                    "stage": stage,
                    "fraction": fractions[stage] if stage < len(fractions) else None,
                    **{k: t.get(k) for k in TRAINING_KEYS},
                    "eval_episodes": None if e is None else e.get("episodes"),
                    "completion": None if e is None else e.get("completion"),
                    "mean_lap_s": _lap(e, "mean"),
                    "best_lap_s": _lap(e, "best"),
                    "ratio": _ratio(e),
                    "lap_vs_best_stage": None,
                }
            )
        laps = [float(r["mean_lap_s"]) for r in mine if r["mean_lap_s"] is not None]
        for r in mine:
            if laps and r["mean_lap_s"] is not None:
                r["lap_vs_best_stage"] = float(r["mean_lap_s"]) / min(laps)
        for ref in references(m):
            _set_stage_reference(mine, ref)
        rows.extend(mine)
    return rows


def _set_stage_reference(rows: list[dict[str, Any]], ref: dict[str, Any]) -> None:
    """A reference's per-stage numbers beside one member's stage rows (stage k beside the reference's k-th)."""
    stages = ref.get("stages") or []
    if not stages:
        return
    label = ref["label"]
    best = min((st["lap_time_s"] for st in stages if st.get("lap_time_s") is not None), default=None)
    for r in rows:
        if int(r["stage"]) < len(stages):
            st = stages[int(r["stage"])]
            lap = st.get("lap_time_s")
            r[f"{label}_completion"], r[f"{label}_lap_s"] = st.get("completion"), lap
            r[f"{label}_lap_vs_best_stage"] = lap / best if (lap and best) else None


TRANSFER_COLUMNS = [
    "member", "model", "vehicle", "track", "episodes", "completion", "laps", "mean_lap_s", "best_lap_s", "ratio",
    "evaluation",
]  # fmt: skip


def transfer_rows(members: list[Member]) -> list[dict[str, Any]]:
    """The thesis's table 6 for each member: its evaluation on the training car, then every evaluation on another
    car (``racekit evaluate RUN vehicle=A,B,...``), one row each."""
    rows: list[dict[str, Any]] = []
    for m in members:
        candidates = [] if m.summary is None else [{**m.summary, "tag": "eval"}]
        base = (m.summary or {}).get("vehicle")
        candidates += [e for e in m.evaluations if e.get("vehicle") != base or any(
            o.startswith("vehicle=") for o in e.get("overrides", []))]  # fmt: skip
        if len(candidates) < 2:
            continue  # no other car was driven: no transfer to show
        by_vehicle = {ref["label"]: {v["vehicle"]: v for v in ref.get("vehicles") or []} for ref in references(m)}
        for e in candidates:
            beside: dict[str, Any] = {}
            for label, table in by_vehicle.items():
                if table:
                    t = table.get(str(e.get("vehicle")))
                    beside[f"{label}_completion"] = None if t is None else t.get("completion")
                    beside[f"{label}_lap_s"] = None if t is None else t.get("lap_time_s")
            rows.append(
                {
                    "member": m.name,
                    "model": e.get("model"),
                    "vehicle": e.get("vehicle"),
                    "track": e.get("track"),
                    "episodes": e.get("episodes"),
                    "completion": e.get("completion"),
                    "laps": f"{e.get('laps_completed', 0)}/{e.get('episodes', 0)}",
                    "mean_lap_s": _lap(e, "mean"),
                    "best_lap_s": _lap(e, "best"),
                    "ratio": _ratio(e),
                    "evaluation": e["tag"],
                    **beside,
                }
            )
    return rows


TRACK_COLUMNS = [
    "member", "evaluation", "track", "trained", "completion", "laps", "best_lap_s", "t_ref_s", "ratio",
]  # fmt: skip
SET_COLUMNS = [
    "member", "evaluation", "set", "tracks", "completed", "trained_tracks", "trained_completed",
    "trained_median_ratio", "unseen_tracks", "unseen_completed", "unseen_median_ratio",
]  # fmt: skip


def _set_evaluations(member: Member) -> list[dict[str, Any]]:
    """``member``'s evaluations on a track set (``tracks`` in the summary): the training's, then each
    ``racekit evaluate``'s, each with its ``tag``."""
    found = [] if member.summary is None else [{**member.summary, "tag": "eval"}]
    return [e for e in [*found, *member.evaluations] if e.get("tracks")]


def track_rows(members: list[Member]) -> list[dict[str, Any]]:
    """One row per track of every evaluation on a track set (:mod:`racekit.run.track_sets`): its completion, best
    lap, ``T_ref`` and ratio, and whether the run trained on it."""
    rows: list[dict[str, Any]] = []
    for m in members:
        for e in _set_evaluations(m):
            for t in e["tracks"]:
                rows.append(
                    {
                        "member": m.name,
                        "evaluation": e["tag"],
                        "track": t["name"],
                        "trained": "yes" if t["trained"] else "no",
                        "completion": t["completion"],
                        "laps": f"{t['laps_completed']}/{e.get('episodes', 0) // max(len(e['tracks']), 1)}",
                        "best_lap_s": t["lap_time_s"],
                        "t_ref_s": t["t_ref_s"],
                        "ratio": t["ratio"],
                    }
                )
    return rows


def set_rows(members: list[Member]) -> list[dict[str, Any]]:
    """One row per evaluation on a track set: how many tracks it completed, and the median ratio over the trained
    and over the unseen tracks (a track without a lap counts as infinitely slow; — where half or more have none)."""
    rows: list[dict[str, Any]] = []
    for m in members:
        for e in _set_evaluations(m):
            result = e.get("track_set") or {}
            trained, unseen = result.get("trained") or {}, result.get("unseen") or {}
            rows.append(
                {
                    "member": m.name,
                    "evaluation": e["tag"],
                    "set": e.get("track"),
                    "tracks": result.get("tracks"),
                    "completed": result.get("completed"),
                    "trained_tracks": trained.get("tracks"),
                    "trained_completed": trained.get("completed"),
                    "trained_median_ratio": trained.get("median_ratio"),
                    "unseen_tracks": unseen.get("tracks"),
                    "unseen_completed": unseen.get("completed"),
                    "unseen_median_ratio": unseen.get("median_ratio"),
                }
            )
    return rows


# ------------------------------------------------------------------------------------------------ output

_FORMATS: dict[str, tuple[str, str]] = {
    "completion": (".1%", ""), "best_lap_s": (".2f", ""), "mean_lap_s": (".2f", ""), "t_ref_s": (".2f", ""),
    "ratio": (".3f", ""), "trained_median_ratio": (".3f", ""), "unseen_median_ratio": (".3f", ""),
    "wall_time_s": (".0f", ""), "fraction": (".0%", ""), "train_mean_reward": (".1f", ""),
    "train_best_reward": (".1f", ""), "lap_vs_best_stage": (".3f", ""),
}  # fmt: skip
# A reference's columns, by what follows its label.
_REFERENCE_FORMATS: dict[str, tuple[str, str]] = {
    "completion": (".1%", ""), "lap_s": (".1f", ""), "lap_vs_best_stage": (".3f", ""),
}  # fmt: skip
_REFERENCE_HEADERS = {"completion": "completion", "lap_s": "lap (s)", "lap_vs_best_stage": "lap / best stage"}


def _reference_key(key: str) -> tuple[str, str] | None:
    """(label, what) of a reference column (``thesis_lap_s`` -> ``("thesis", "lap_s")``), None for racekit's."""
    if key in {*MEMBER_COLUMNS, *STAGE_COLUMNS, *TRANSFER_COLUMNS, *TRACK_COLUMNS, *SET_COLUMNS}:
        return None
    for what in sorted(_REFERENCE_FORMATS, key=len, reverse=True):
        if key.endswith(f"_{what}"):
            return key[: -len(what) - 1], what
    return None


def _cell(key: str, value: Any) -> str:
    if value is None or value == "":
        return DASH
    ref = _reference_key(key)
    spec, unit = _REFERENCE_FORMATS[ref[1]] if ref else _FORMATS.get(key, ("", ""))
    if isinstance(value, str):
        return value.replace("|", "\\|")
    return _fmt(value, spec, unit)


def markdown_table(rows: list[dict[str, Any]], columns: list[str], headers: dict[str, str] | None = None) -> str:
    """A Markdown table of ``rows``; "—" for a missing value; columns empty in every row are left out."""
    shown = [c for c in columns if any(r.get(c) not in (None, "") for r in rows) or c in ("member", "status")]
    headers = headers or {}

    def header(column: str) -> str:
        ref = _reference_key(column)
        return (
            f"{ref[0]} {_REFERENCE_HEADERS[ref[1]]}" if ref and column not in headers else headers.get(column, column)
        )

    lines = [
        "| " + " | ".join(header(c) for c in shown) + " |",
        "|" + "|".join("---" for _ in shown) + "|",
    ]
    lines += ["| " + " | ".join(_cell(c, r.get(c)) for c in shown) + " |" for r in rows]
    return "\n".join(lines)


def write_csv(rows: list[dict[str, Any]], columns: list[str], path: Path) -> None:
    """``rows`` as CSV, empty cells for missing values."""
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, columns, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: "" if row.get(k) is None else row.get(k) for k in columns})


HEADERS = {
    "completion": "completion", "best_lap_s": "best lap (s)", "mean_lap_s": "mean lap (s)", "t_ref_s": "t_ref (s)",
    "ratio": "ratio", "worst_corner": "worst corner", "wall_time_s": "wall (s)", "train_episodes": "train episodes",
    "train_last_step": "last step",
    "train_mean_reward": "mean reward", "train_best_reward": "best reward", "eval_episodes": "eval episodes",
    "lap_vs_best_stage": "lap / best stage", "trained_tracks": "trained", "trained_completed": "completed",
    "trained_median_ratio": "trained median ratio", "unseen_tracks": "unseen", "unseen_completed": "completed",
    "unseen_median_ratio": "unseen median ratio",
}  # fmt: skip


def _beside(declared: list[dict[str, Any]], table: str) -> str:
    """`` (the thesis's table 5)``: what the section sets beside racekit's, from each reference's ``<table>_table``;
    empty when no reference has that table."""
    names = [f"the {r['label']}'s {r.get(f'{table}_table', table)}" for r in declared if r.get(table)]
    return f" ({', '.join(names)})" if names else ""


def build_report(root: Path) -> tuple[str, Path]:
    """Gather ``root``'s members, write the tables and figures into ``root/report/``, return the Markdown."""
    # matplotlib: `racekit list` and the CLI's start must not pay for it.
    from racekit.run.figures import plot_report_members, plot_report_stages, plot_report_transfer

    members = load_members(root)
    out = root / "report"
    out.mkdir(exist_ok=True)
    members_table = member_rows(members)
    stages = stage_rows(members)
    transfer = transfer_rows(members)
    stage_columns = [*STAGE_COLUMNS, *reference_columns(members, "stages", STAGE_REFERENCE_KEYS)]
    transfer_columns = [*TRANSFER_COLUMNS, *reference_columns(members, "vehicles", TRANSFER_REFERENCE_KEYS)]
    declared = list({r["label"]: r for m in members for r in references(m)}.values())
    write_csv(members_table, MEMBER_COLUMNS, out / "members.csv")
    write_csv(stages, stage_columns, out / "stages.csv")
    write_csv(transfer, transfer_columns, out / "transfer.csv")
    plot_report_members(members_table, out / "members.png")

    ok = sum(m.status == "ok" for m in members)
    parts = [
        f"# racekit report: {root}",
        "",
        f"{len(members)} member(s): {ok} evaluated, {len(members) - ok} failed or unfinished.",
        "",
        "## Members",
        "",
        markdown_table(members_table, MEMBER_COLUMNS, HEADERS),
        "",
        "`ratio` is the best lap over `t_ref_s`, the physical limit of the car on the track (— until computed).",
    ]
    if any(r["completion"] is not None or r["train_episodes"] is not None for r in stages):
        plot_report_stages(stages, out / "stages.png", {r["label"]: r["label"] for r in declared if r.get("stages")})
        parts += ["", "## Per stage" + _beside(declared, "stages"), ""]
        parts += [markdown_table(stages, stage_columns, HEADERS), ""]
        if all(r["completion"] is None for r in stages):
            parts.append("No stage evaluated yet: `racekit evaluate RUN_DIR model=stages` drives each stage's model.")
        parts.append(
            "Training columns are from `logs/episodes.csv`; evaluation columns drive each stage's model over the whole "
            "track from the start line."
        )
    if transfer:
        legends = {
            r["label"]: r["label"] + (f" ({r['vehicles_table']})" if r.get("vehicles_table") else "")
            for r in declared
            if r.get("vehicles")
        }
        plot_report_transfer(transfer, out / "transfer.png", legends)
        parts += [
            "",
            "## Per car" + _beside(declared, "vehicles"),
            "",
            markdown_table(transfer, transfer_columns, HEADERS),
        ]
    tracks, sets = track_rows(members), set_rows(members)
    if tracks:
        write_csv(tracks, TRACK_COLUMNS, out / "tracks.csv")
        write_csv(sets, SET_COLUMNS, out / "sets.csv")
        parts += [
            "",
            "## Per track",
            "",
            markdown_table(sets, SET_COLUMNS, HEADERS),
            "",
            markdown_table(tracks, TRACK_COLUMNS, HEADERS),
            "",
            "Each track of a set is evaluated alone (deterministic laps from rest); trained: the run trained on it. "
            "A median counts a track without a lap as infinitely slow (— where half or more have none).",
        ]
    for ref in declared:
        source = f"{str(ref['label']).capitalize()} numbers: {ref.get('source', ref['label'])}"
        if ref.get("track"):
            source += f", on the {ref['track']} (lap times there are not comparable with another track's; "
            source += "`lap / best stage` is)"
        parts += ["", source + "."]
    parts += [
        "",
        "Files: members.csv, stages.csv, transfer.csv, members.png"
        + (", stages.png" if (out / "stages.png").exists() else "")
        + (", transfer.png" if transfer else "")
        + (", tracks.csv, sets.csv" if tracks else ""),
    ]
    text = "\n".join(parts) + "\n"
    (out / "report.md").write_text(text)
    return text, out
