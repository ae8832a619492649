"""Kill anywhere (issue 17, item 8): a real tiny training run (SB3's SAC, 200 steps, lap selection every 25 steps,
a checkpoint every 40) is killed with SIGKILL, or interrupted with Ctrl-C, at seeded random points of its life, and
``racekit train resume=RUN`` brings it to the end the uninterrupted run reaches.

Each run is a child forked from this process (the imports are paid once, and a fork is killed as a process is). The
child counts three kinds of events and stops itself at the one drawn: ``start`` (the training job begins, before
the run is built or its record written), ``replace`` (every atomic rename: the run's record, checkpoints, the
progress record, ``best.zip``, the stage models, ``final.zip``, ``trust.json``, ``summary.json``) and ``step`` (every
simulator step: training, the selection laps and the final evaluation). The points are drawn per phase from the
uninterrupted run's own counts, so every phase the issue names is hit: the first moments, a stage, a write, the
final evaluation and the summary's writing.

What the resumed run must show (docs/evaluation.md, "Resume"): the same record (``.hydra/``), the same selection
clock (laps at the same steps), the episode log without a repeated row, and identical up to the record the kill
left; no temporary file; the same number of steps and the same model choice; and where the kill left nothing to
redo (before the first record, or after training), the uninterrupted run's result exactly.
"""

from __future__ import annotations

import csv
import json
import os
import random
import shutil
import signal
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

import racekit.run.evaluation
import racekit.run.runner  # the training's imports, paid once here and shared by every fork
from racekit.envs.core import RaceCore
from racekit.tools.cli import main

pytestmark = [pytest.mark.xdist_group("kill_anywhere"), pytest.mark.skipif(not hasattr(os, "fork"), reason="fork")]

ARGS = [
    "experiment=thesis_formulation", "budget.steps=200", "algo.learning_starts=20", "log.progress_bar=false",
    "eval.episodes=1", "eval.select_every_steps=25", "checkpoint.every_steps=40", "algo.policy_kwargs.net_arch=[16,16]",
    "seed=3",
]  # fmt: skip
# The draw of the kill points; RACEKIT_KILL_SEED=N draws others (a longer search: run it with several).
SEED = int(os.environ.get("RACEKIT_KILL_SEED", "17"))


def _fork(args: list[str], log: Path, stop: tuple[str, int] | None = None, sig: int = signal.SIGKILL) -> int:
    """Run ``racekit <args>`` in a forked child; its exit code, or ``-signal`` when a signal ended it.

    Args:
        args: the command line after ``racekit``.
        log: the child's stdout and stderr, and (``log.json``) its event counts at the end.
        stop: (kind, k): the child sends itself ``sig`` at the k-th event of that kind (None: never).
        sig: SIGKILL, or SIGINT (Ctrl-C).
    """
    pid = os.fork()
    if pid == 0:  # the child: never returns into pytest
        code = 99
        counts = {"start": 0, "replace": 0, "step": 0, "eval_replace": -1, "eval_step": -1}
        try:
            out = open(log, "w")  # noqa: SIM115  # the child's whole life
            sys.stdout = sys.stderr = out
            signal.signal(signal.SIGINT, signal.default_int_handler)  # as in a terminal, whatever pytest set
            root = next(a.split("=", 1)[1] for a in args if a.startswith(("hydra.run.dir=", "resume=")))
            _arm(counts, stop, sig, root)
            code = main(args)
        except BaseException as exc:  # the child reports, the test asserts
            print(f"child: {type(exc).__name__}: {exc}")
        finally:
            sys.stdout.flush()
            log.with_suffix(".json").write_text(json.dumps(counts))
            os._exit(code)
    _, status = os.waitpid(pid, 0)
    return -os.WTERMSIG(status) if os.WIFSIGNALED(status) else os.WEXITSTATUS(status)


def _arm(counts: dict[str, int], stop: tuple[str, int] | None, sig: int, root: str) -> None:
    """Count the events in this (child) process, and stop it at ``stop``; ``root``: the run directory, the only
    place whose renames count (the limit's cache, written once per session, would shift the count)."""

    def event(kind: str) -> None:
        counts[kind] += 1
        if stop is not None and stop == (kind, counts[kind]):
            os.kill(os.getpid(), sig)

    real_replace, real_step, real_train = os.replace, RaceCore.step, racekit.run.runner.train
    real_evaluate = racekit.run.evaluation.evaluate_model

    def replace(src: Any, dst: Any, *a: Any, **k: Any) -> None:
        if str(dst).startswith(root):
            event("replace")
        real_replace(src, dst, *a, **k)

    def step(self: RaceCore, actions: Any) -> Any:
        event("step")
        return real_step(self, actions)

    def train(*a: Any, **k: Any) -> Any:
        event("start")
        return real_train(*a, **k)

    def evaluate(*a: Any, **k: Any) -> Any:  # where the final evaluation begins, in each kind's count
        counts["eval_replace"], counts["eval_step"] = counts["replace"], counts["step"]
        return real_evaluate(*a, **k)

    os.replace = replace  # type: ignore[assignment]
    RaceCore.step = step  # type: ignore[method-assign]
    racekit.run.runner.train = train  # type: ignore[assignment]
    racekit.run.runner.evaluate_model = evaluate  # type: ignore[attr-defined]


def _rows(path: Path) -> list[list[str]]:
    with open(path, newline="") as handle:
        return list(csv.reader(handle))


def _upto(rows: list[list[str]], steps: int, drop: tuple[int, ...] = ()) -> list[list[str]]:
    """The body rows with ``step <= steps`` (the step column first found in the header), less the ``drop`` columns."""
    column = rows[0].index("step")
    return [[v for j, v in enumerate(r) if j not in drop] for r in rows[1:] if int(r[column]) <= steps]


def _summary(run: Path) -> dict[str, Any]:
    summary = json.loads((run / "eval" / "summary.json").read_text())
    summary["train"].pop("wall_time_s")  # a clock reading, the one number a kill must change
    return summary


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Path, dict[str, int]]]:
    """The uninterrupted run, and its event counts."""
    root = tmp_path_factory.mktemp("kill_reference")
    run = root / "run"
    assert _fork(["train", *ARGS, f"hydra.run.dir={run}"], root / "log") == 0, (root / "log").read_text()[-3000:]
    yield run, json.loads((root / "log.json").read_text())


def _points(counts: dict[str, int]) -> list[tuple[str, str, int, int]]:
    """The seeded draw: (phase, kind, k, signal) per phase of the run's life."""
    rng = random.Random(SEED)
    train_steps, train_replaces = counts["eval_step"], counts["eval_replace"]
    return [
        # its first moments: before the run is built, or while its record (.hydra/: three renames) is written
        ("first moments", *rng.choice([("start", 1), ("replace", rng.randint(1, 3))]), signal.SIGKILL),
        ("mid-stage", "step", rng.randint(1, train_steps), signal.SIGKILL),
        ("a write", "replace", rng.randint(4, train_replaces), signal.SIGKILL),
        # the end: the final evaluation's laps, or the writing of summary.json
        (
            "the end",
            *rng.choice(
                [
                    ("step", rng.randint(train_steps + 1, counts["step"])),
                    ("replace", rng.randint(train_replaces + 1, counts["replace"])),
                ]
            ),
            signal.SIGKILL,
        ),
        (
            "Ctrl-C",
            *rng.choice([("step", rng.randint(1, train_steps)), ("replace", rng.randint(4, train_replaces))]),
            signal.SIGINT,
        ),
    ]


def test_a_run_killed_anywhere_resumes_to_the_uninterrupted_end(
    reference: tuple[Path, dict[str, int]], tmp_path: Path
) -> None:
    ref, counts = reference
    assert counts["start"] == 1 and counts["eval_step"] > 200 and counts["replace"] > counts["eval_replace"] > 3
    ref_episodes, ref_laps = _rows(ref / "logs" / "episodes.csv"), _rows(ref / "logs" / "selection_laps.csv")
    assert [r[0] for r in ref_laps[1:]] == ["125", "150", "175", "200"]  # every 25 steps of the whole-lap stage
    for phase, kind, k, sig in _points(counts):
        where = f"{phase} ({kind} #{k}, {signal.Signals(sig).name})"
        run = tmp_path / f"{kind}{k}_{sig}"
        code = _fork(["train", *ARGS, f"hydra.run.dir={run}"], tmp_path / "killed.log", (kind, k), sig)
        assert code == (-signal.SIGKILL if sig == signal.SIGKILL else 130), (where, code)
        progress_file = run / "models" / "progress.json"
        left = json.loads(progress_file.read_text()) if progress_file.exists() else {"total_steps": 0}
        record = {p.name: p.read_bytes() for p in (run / ".hydra").glob("*")} if (run / ".hydra").exists() else {}

        code = _fork(["train", f"resume={run}"], tmp_path / "resume.log")
        said = (tmp_path / "resume.log").read_text()
        if "overrides.yaml" not in record:
            # Stopped before its record was written: nothing trained; the message says to start again, and the
            # same command is accepted in the same folder.
            assert code == 2 and "start it again" in said and not record.get("overrides.yaml"), (where, said[-2000:])
            code = _fork(["train", *ARGS, f"hydra.run.dir={run}"], tmp_path / "resume.log")
            said = (tmp_path / "resume.log").read_text()
        else:  # a plain resume leaves the record as it was
            assert {p.name: p.read_bytes() for p in (run / ".hydra").glob("*")} == record, where
        assert code == 0, (where, said[-3000:])
        assert "was not written by racekit" not in said, where  # every file it wrote is in its trust record

        progress = json.loads(progress_file.read_text())
        assert progress["finished"] and progress["completed_stages"] == [0, 1] and progress["total_steps"] == 200
        for name in ("config.yaml", "overrides.yaml"):
            assert (run / ".hydra" / name).read_bytes() == (ref / ".hydra" / name).read_bytes(), (where, name)
        assert not [p.name for p in run.rglob(".*.tmp*")], where
        assert not list((run / "models").glob("ckpt_*")), where

        # The episode log: one header, each step once, and the uninterrupted run's rows up to the record.
        episodes = _rows(run / "logs" / "episodes.csv")
        steps = [int(r[1]) for r in episodes[1:]]
        assert episodes[0] == ref_episodes[0] and "stage" not in {r[0] for r in episodes[1:]}, where
        assert steps == sorted(set(steps)) and steps[-1] <= 200, (where, steps)
        upto = int(left["total_steps"])
        assert _upto(episodes, upto) == _upto(ref_episodes, upto), where
        # The selection clock: laps at the uninterrupted run's steps, identical up to the record (wall_s aside).
        laps = _rows(run / "logs" / "selection_laps.csv")
        assert [r[0] for r in laps[1:]] == [r[0] for r in ref_laps[1:]], (where, laps)
        assert _upto(laps, upto, drop=(1,)) == _upto(ref_laps, upto, drop=(1,)), where

        summary = _summary(run)
        assert summary["train"]["steps"] == 200 and summary["model"] == "best" and (run / "models/best.zip").exists()
        assert summary["selection"] == progress["best"] and str(progress["best"]["step"]) in [r[0] for r in laps]
        if upto == 200 or (not left.get("total_steps") and not left.get("completed_stages")):
            # Nothing redone (killed after training, or before its first record): the uninterrupted result.
            assert summary == _summary(ref), where
            assert episodes == ref_episodes, where
        shutil.rmtree(run)


def test_a_failed_resume_and_a_new_run_in_a_used_folder_leave_the_run_as_it_was(
    reference: tuple[Path, dict[str, int]], tmp_path: Path
) -> None:
    run = tmp_path / "run"
    shutil.copytree(reference[0], run)
    files = [*(run / ".hydra").glob("*"), run / "eval" / "summary.json", run / "models" / "progress.json"]
    before = {p: p.read_bytes() for p in files}
    for args, expected in (
        (["train", f"resume={run}", "algo=td3"], "cannot load the model"),  # another algorithm's model
        (["train", f"resume={run}", "observation.lidar.rays=61"], "another observation space"),
        (["train", *ARGS, f"hydra.run.dir={run}"], f"resume it with racekit train resume={run}"),  # no resume=
        (["train", *ARGS, "budget.steps=300", f"hydra.run.dir={run}"], "holds a run already"),
    ):
        assert _fork(args, tmp_path / "log") == 2, args
        said = (tmp_path / "log").read_text()
        assert expected in said and "Traceback" not in said, (args, said[-2000:])
        assert {p: p.read_bytes() for p in files} == before, args
        assert not (run / "error.json").exists(), args  # `racekit report` would call the run failed
    # The plain resume still works: the failed ones were not saved into the record.
    assert _fork(["train", f"resume={run}"], tmp_path / "log") == 0, (tmp_path / "log").read_text()[-2000:]
    assert (run / ".hydra" / "overrides.yaml").read_bytes() == before[run / ".hydra" / "overrides.yaml"]
