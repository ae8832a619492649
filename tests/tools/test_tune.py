"""``racekit tune``: a real Optuna study of tiny racekit runs, continued by running the command again, per-stage
values for the median pruner, and a study that survives ``kill -9`` in the middle of a trial."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import optuna
import pytest

from racekit.core.errors import ConfigError
from racekit.tools.cli import main
from racekit.tools.tune import NO_LAP_S, objective_value, parse_args, trial_value
from tests.conftest import SMALL_SAC, run_racekit

SPACE = ["tune.space.reward.steer.beta=uniform(0.1,0.5)", "tune.space.algo.learning_rate=loguniform(1e-4,1e-3)"]
QUICK = ["experiment=thesis_formulation", "budget.steps=120", "algo.learning_starts=50", "log.progress_bar=false"]
QUICK += SMALL_SAC


def _study(tune_dir: Path) -> optuna.Study:
    return optuna.load_study(study_name="racekit", storage=f"sqlite:///{tune_dir / 'study.db'}")


def test_objective_orders_like_lap_selection() -> None:
    assert objective_value(1.0, 54.2) == 54.2
    # No lap: worse than any lap, better the more of the lap was driven.
    assert objective_value(0.9, None) == pytest.approx(1.1 * NO_LAP_S)
    assert objective_value(0.0, None) > objective_value(0.5, None) > objective_value(1.0, 9_999.0)


def _track(name: str, lap_s: float | None, t_ref_s: float | None, trained: bool = True) -> dict[str, object]:
    completion = 1.0 if lap_s else 0.25
    return {"name": name, "trained": trained, "completion": completion, "lap_time_s": lap_s, "t_ref_s": t_ref_s,
            "track_length_m": 1000.0}  # fmt: skip


def test_a_set_trial_is_valued_by_its_median_pace_over_the_trained_tracks() -> None:
    # Laps of 60 s over T_ref 50 s (1.2), 33 over 30 (1.1), one track without a lap (the slowest), and an unseen
    # track (never ranked, however fast): the median of 1.1, 1.2 and infinity.
    tracks = [_track("a", 60.0, 50.0), _track("b", None, 40.0), _track("c", 33.0, 30.0), _track("d", 1.0, 30.0, False)]
    summary = {"completion": 0.8, "lap_time_s": None, "tracks": tracks}
    assert trial_value(summary) == pytest.approx(1.2)
    # Where the backend has no limit, lap over length (s/m) ranks them instead.
    no_limit = [_track("a", 60.0, None), _track("c", 90.0, None)]
    assert trial_value({**summary, "tracks": no_limit}) == pytest.approx(0.075)
    # Two of three trained tracks without a lap: no pace; the mean completion (1 + 0.25 + 0.25) / 3 decides.
    lapless = [_track("a", 60.0, 50.0), _track("b", None, 40.0), _track("c", None, 30.0)]
    assert trial_value({**summary, "tracks": lapless}) == pytest.approx(NO_LAP_S * (2.0 - 0.5))
    # One track: its best lap, as before.
    assert trial_value({"completion": 1.0, "lap_time_s": {"best": 54.2, "mean": 55.0}}) == 54.2


def test_bad_tune_arguments_name_the_key() -> None:
    with pytest.raises(ConfigError, match=r"tune.space.algo.gamma=uniform\(1\): uniform needs two numbers"):
        parse_args(["tune.space.algo.gamma=uniform(1)"])
    with pytest.raises(ConfigError, match="loguniform needs low > 0"):
        parse_args(["tune.space.algo.learning_rate=loguniform(0,1)"])
    with pytest.raises(ConfigError, match=r"tune\.bogus: unknown tune option"):
        parse_args([*SPACE, "tune.bogus=1"])
    with pytest.raises(ConfigError, match="give a search space"):
        parse_args(["budget.steps=10"])
    with pytest.raises(ConfigError, match=r"tune\.workers=0: out of range"):
        parse_args([*SPACE, "tune.workers=0"])
    with pytest.raises(ConfigError, match=r"tune\.workers=two: expected a whole number"):
        parse_args([*SPACE, "tune.workers=two"])
    assert parse_args([*SPACE, "tune.workers=3"]).workers == 3


def test_study_continues_when_the_command_runs_again(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # Every command in this process, through the entry point the console script calls (one worker: the trials run
    # in the command's process; a process start each added seconds and no check).
    tune_dir = tmp_path / "tune"
    args = ["tune", f"tune.dir={tune_dir}", *SPACE, "tune.startup_trials=1", *QUICK]
    assert main([*args, "tune.n_trials=1"]) == 0, capsys.readouterr().err[-3000:]
    before = _study(tune_dir).trials
    assert [t.state for t in before] == [optuna.trial.TrialState.COMPLETE]

    capsys.readouterr()
    assert main([*args, "tune.n_trials=3"]) == 0, capsys.readouterr().err[-3000:]
    assert "1 trial(s) done, 2 to run" in capsys.readouterr().out
    trials = _study(tune_dir).trials
    assert len(trials) == 3
    assert trials[0].params == before[0].params and trials[0].value == before[0].value  # kept, not rerun
    assert trials[1].params != trials[0].params  # the sampler was not reseeded to the same first draw

    completed: list[optuna.trial.FrozenTrial] = []
    for t in trials:
        run = tune_dir / f"trial_{t.number}"
        overrides = (run / ".hydra" / "overrides.yaml").read_text()
        for name, value in t.params.items():
            assert f"{name}={value!r}" in overrides  # the trial ran with its sampled values
        # The median rule, both ways: a trial stops at the first non-final stage where its best value so far is
        # worse than the median of the completed trials there (once tune.startup_trials=1 have completed).
        expected_stop = None
        for stage in (0,):  # the two-stage default curriculum: only stage 0 may prune
            if completed and stage in t.intermediate_values:
                best_so_far = min(v for k, v in t.intermediate_values.items() if k <= stage)
                if best_so_far > np.median([c.intermediate_values[stage] for c in completed]):
                    expected_stop = stage
                    break
        if expected_stop is None:
            assert t.state == optuna.trial.TrialState.COMPLETE
            summary = json.loads((run / "eval" / "summary.json").read_text())
            lap = summary["lap_time_s"]
            assert t.value == pytest.approx(objective_value(summary["completion"], lap and lap["best"]))
            assert sorted(t.intermediate_values) == [0, 1]  # one value per curriculum stage
            completed.append(t)
        else:
            assert t.state == optuna.trial.TrialState.PRUNED and max(t.intermediate_values) == expected_stop
            assert json.loads((run / "error.json").read_text())["type"] == "pruned"
            assert not (run / "eval" / "summary.json").exists() and not (run / "models" / "stage_1.zip").exists()
    assert (tune_dir / "trials.csv").read_text().count("\n") == 4 and (tune_dir / "best.json").exists()

    # The rest runs no trial.
    capsys.readouterr()
    assert main([*args, "tune.n_trials=3"]) == 0 and "3 trial(s) done, 0 to run" in capsys.readouterr().out
    assert len(_study(tune_dir).trials) == 3
    # Another space in the same folder is refused rather than mixed in.
    assert main(["tune", f"tune.dir={tune_dir}", "tune.space.algo.gamma=uniform(0.9,0.99)", *QUICK]) == 2
    assert "another search space" in capsys.readouterr().err


def test_a_study_on_a_track_set_ranks_trials_across_its_tracks(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    tune_dir = tmp_path / "tune"
    args = ["tune", f"tune.dir={tune_dir}", *SPACE, "tune.pruner=none", "tune.n_trials=1", *QUICK,
            "track=[oval,generated]", "eval.select_tracks=2"]  # fmt: skip
    assert main(args) == 0, capsys.readouterr().err[-3000:]
    (trial,) = _study(tune_dir).trials
    summary = json.loads((tune_dir / "trial_0" / "eval" / "summary.json").read_text())
    # The set's evaluation, every trained track of it, gave the value: not one track's lap in seconds.
    assert [t["name"] for t in summary["tracks"]] == ["oval", "generated"]
    assert trial.value == pytest.approx(trial_value(summary))
    assert sorted(trial.intermediate_values) == [0, 1]  # a value per stage, from laps on both tracks


@pytest.mark.slow
def test_study_survives_kill_9_in_a_trial(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    tune_dir = tmp_path / "tune"
    args = ["tune", f"tune.dir={tune_dir}", *SPACE, "tune.n_trials=1", "tune.pruner=none", "budget.steps=200",
            "experiment=thesis_formulation", "algo.learning_starts=50", *SMALL_SAC, "log.progress_bar=false",
            "checkpoint.every_steps=50"]  # fmt: skip
    exe = Path(sys.executable).with_name("racekit")
    proc = subprocess.Popen([str(exe), *args], cwd=tmp_path, env={**os.environ, "OMP_NUM_THREADS": "1"},
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    progress = tune_dir / "trial_0" / "models" / "progress.json"
    deadline = time.time() + 300
    while time.time() < deadline and proc.poll() is None and not progress.exists():
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert progress.exists(), "the trial ended before a checkpoint could be killed"
    killed = _study(tune_dir).trials
    assert [t.state for t in killed] == [optuna.trial.TrialState.RUNNING]

    # The same command again, in this process through the console script's entry point (the killed one was a
    # process of its own).
    code = main(args)
    out, err = capsys.readouterr()
    assert code == 0, err[-3000:]
    assert "marked failed, queued again" in out
    trials = _study(tune_dir).trials
    assert [t.state.name for t in trials] == ["FAIL", "COMPLETE"]
    assert trials[1].params == killed[0].params  # the interrupted trial's parameters were tried again
    assert json.loads((tune_dir / "trial_0" / "error.json").read_text())["type"] == "interrupted"


@pytest.mark.slow
def test_workers_share_one_study_and_a_rerun_continues_it(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    tune_dir = tmp_path / "tune"
    args = ["tune", f"tune.dir={tune_dir}", *SPACE, "tune.pruner=none", "tune.workers=2", *QUICK]
    first = run_racekit(*args, "tune.n_trials=2", cwd=tmp_path, timeout=1200)
    assert first.returncode == 0, first.stderr[-3000:]
    assert "0 trial(s) done, 2 to run, 2 at a time" in first.stdout
    trials = _study(tune_dir).trials
    # Exactly tune.n_trials: both processes asked for a third trial under the claim lock and got none.
    assert [t.state for t in trials] == [optuna.trial.TrialState.COMPLETE] * 2
    owners = {json.loads((tune_dir / f"trial_{t.number}" / "owner.json").read_text())["pid"] for t in trials}
    assert len(owners) == 2  # two processes, one trial each
    a, b = trials
    assert a.datetime_start < b.datetime_complete and b.datetime_start < a.datetime_complete  # side by side
    assert a.params != b.params  # each process samples from its own seed

    # The same study, one more trial: one trial to run takes one worker, this process (through the console
    # script's entry point).
    code = main([*args, "tune.n_trials=3"])
    out, err = capsys.readouterr()
    assert code == 0, err[-3000:]
    assert "2 trial(s) done, 1 to run" in out and "at a time" not in out
    again = _study(tune_dir).trials
    assert [t.state for t in again] == [optuna.trial.TrialState.COMPLETE] * 3
    assert [(t.params, t.value) for t in again[:2]] == [(t.params, t.value) for t in trials]  # kept, not rerun
    for t in again:
        summary = json.loads((tune_dir / f"trial_{t.number}" / "eval" / "summary.json").read_text())
        lap = summary["lap_time_s"]
        assert t.value == pytest.approx(objective_value(summary["completion"], lap and lap["best"]))
    assert (tune_dir / "trials.csv").read_text().count("\n") == 4
