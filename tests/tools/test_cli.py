"""The ``racekit`` command end to end: a real tiny training run, a multirun through the joblib launcher, resume
after ``kill -9``, evaluate, list, and exit code 2 with a message naming the key for every kind of bad input."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from racekit.tools.cli import main
from tests.conftest import SHARED_RUN, SMALL_SAC, copy_of_tiny_run, run_racekit


def _summary(run: Path) -> dict:
    return json.loads((run / "eval" / "summary.json").read_text())


@SHARED_RUN
def test_tiny_training_run_writes_the_contracted_run_directory(
    tiny_run: tuple[Path, subprocess.CompletedProcess[str]],
) -> None:
    run, result = tiny_run
    # The composed config and the overrides, one model per stage plus final, with replay buffers (SAC).
    assert (run / ".hydra" / "config.yaml").exists() and (run / ".hydra" / "overrides.yaml").exists()
    models = run / "models"
    for stage in (0, 1):  # the default curriculum has two stages
        assert (models / f"stage_{stage}.zip").stat().st_size > 10_000
        assert (models / f"stage_{stage}_replay_buffer.pkl").exists()
    assert (models / "final.zip").exists()
    progress = json.loads((models / "progress.json").read_text())
    assert progress["finished"] and progress["completed_stages"] == [0, 1]
    assert progress["total_steps"] == 300  # budget.steps caps the run exactly
    # Logs: TensorBoard events and CSV per stage, and the episode log.
    assert list((run / "logs" / "stage_0").glob("events.out.tfevents.*"))
    assert (run / "logs" / "stage_1" / "progress.csv").exists()
    assert (run / "logs" / "episodes.csv").read_text().startswith("stage,step,")
    summary = _summary(run)
    for key in (
        "episodes",
        "completion",
        "laps_completed",
        "lap_time_s",
        "t_ref_s",
        "ratio",
        "track",
        "vehicle",
        "backend",
    ):
        assert key in summary
    assert summary["vehicle"] == "etk800" and summary["backend"] == "simple2d" and summary["track"] == "oval"
    assert 0.0 <= summary["completion"] <= 1.0 and summary["episodes"] == 1
    assert summary["train"]["steps"] == 300
    assert (run / "eval" / "path.png").stat().st_size > 5_000
    assert (run / "eval" / "trajectories.csv").exists()
    assert "lap time" in result.stdout and "completion" in result.stdout
    # The physical limit of this car on this track, solved (or read from the cache) at the end of the run.
    assert summary["t_ref_s"] > 0 and "physical limit t_ref" in result.stdout


def test_same_seed_same_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """seed=N makes a run reproducible: identical episode logs and evaluation. Both runs in this process, through
    the console script's entry point: the second starts from what the first left in the process's random states
    (and those of the tests before them), which the seed must override."""
    logs = []
    for name in ("a", "b"):
        run = tmp_path / name
        code = main(
            [
                "train",
                "experiment=thesis_formulation",  # SAC: its replay buffer's sampling must be seeded too
                "budget.steps=200",
                "algo.learning_starts=50",
                *SMALL_SAC,
                "seed=7",
                "log.progress_bar=false",
                f"hydra.run.dir={run}",
            ]
        )
        assert code == 0, capsys.readouterr().err[-2000:]
        logs.append((run / "logs" / "episodes.csv").read_text())
        logs.append((run / "eval" / "trajectories.csv").read_text())
    assert logs[0] == logs[2] and logs[1] == logs[3]


def test_multirun_with_the_joblib_launcher(tmp_path: Path) -> None:
    sweep = tmp_path / "sweep"
    result = run_racekit(
        "train",
        "-m",
        "experiment=thesis_formulation",
        "seed=1,2",
        "budget.steps=150",
        "algo.learning_starts=50",
        *SMALL_SAC,
        "log.progress_bar=false",
        "hydra/launcher=joblib",
        "hydra.launcher.n_jobs=2",
        f"hydra.sweep.dir={sweep}",
        cwd=tmp_path,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    members = sorted(p for p in sweep.iterdir() if p.is_dir() and not p.name.startswith("."))
    assert [m.name for m in members] == ["0", "1"]
    seeds = set()
    for member in members:
        assert _summary(member)["episodes"] == 1
        seeds.add(json.loads((member / "models" / "progress.json").read_text())["total_steps"])
        assert "seed=" in (member / ".hydra" / "overrides.yaml").read_text()
    assert seeds == {150}


@pytest.mark.slow
def test_resume_after_kill_9(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = tmp_path / "run"
    exe = Path(sys.executable).with_name("racekit")
    args = [
        str(exe),
        "train",
        "experiment=thesis_formulation",
        "budget.steps=600",
        "algo.learning_starts=50",
        *SMALL_SAC,
        "checkpoint.every_steps=100",
        "log.progress_bar=false",
        f"hydra.run.dir={run}",
    ]
    proc = subprocess.Popen(
        args,
        cwd=tmp_path,
        env={**os.environ, "OMP_NUM_THREADS": "1"},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    progress_file = run / "models" / "progress.json"
    deadline = time.time() + 300
    killed_at = None
    while time.time() < deadline and proc.poll() is None:
        if progress_file.exists():
            progress = json.loads(progress_file.read_text())
            if progress["total_steps"] >= 200:
                killed_at = progress["total_steps"]
                proc.send_signal(signal.SIGKILL)
                break
        time.sleep(0.2)
    proc.wait(timeout=30)
    assert killed_at is not None, "the run finished or stalled before a checkpoint could be killed"
    assert not (run / "eval" / "summary.json").exists()

    # The resume in this process, through the console script's entry point (the killed run was a process).
    code = main(["train", f"resume={run}"])
    out, err = capsys.readouterr()
    assert code == 0, err[-3000:]
    assert "resuming" in out
    progress = json.loads(progress_file.read_text())
    assert progress["finished"] and progress["resumed"] == 1 and progress["total_steps"] == 600
    # Continued from the checkpoint, not from zero: the resumed stage's SB3 log starts past the killed step.
    resumed_logs = sorted((run / "logs").glob("stage_*_resumed1"))
    assert resumed_logs
    with open(resumed_logs[0] / "progress.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert rows and int(float(rows[0]["time/total_timesteps"])) > killed_at
    assert _summary(run)["train"]["steps"] == 600
    assert not list((run / "models").glob("ckpt_*")), "in-progress checkpoints are cleaned up after the stage"


@SHARED_RUN
def test_resume_of_a_finished_run_only_re_evaluates(
    tiny_run: tuple[Path, subprocess.CompletedProcess[str]], tmp_path: Path
) -> None:
    run = copy_of_tiny_run(tiny_run, tmp_path)
    before = (run / "models" / "stage_1.zip").stat().st_mtime_ns
    assert main(["train", f"resume={run}"]) == 0  # in this process, through the console script's entry point
    assert (run / "models" / "stage_1.zip").stat().st_mtime_ns == before


@SHARED_RUN
def test_evaluate_on_another_vehicle(
    tiny_run: tuple[Path, subprocess.CompletedProcess[str]],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    run = copy_of_tiny_run(tiny_run, tmp_path)
    # In this process, through the console script's entry point, as the bad arguments below.
    assert main(["evaluate", str(run), "vehicle=bastion", "episodes=2"]) == 0, capsys.readouterr().err[-2000:]
    out = run / "eval" / "vehicle=bastion_episodes=2"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["vehicle"] == "bastion" and summary["episodes"] == 2
    # Bad arguments (a process start each added seconds):
    # a stage the run does not have, a model named by a path out of the run, a gif= that is not a boolean: exit 2
    # before any lap, no traceback.
    monkeypatch.chdir(tmp_path)
    for arg, expected in (
        ("model=stage_9", "stage_0"),
        ("model=../../x", "not a path"),
        ("gif=maybe", "not a boolean"),
    ):
        assert main(["evaluate", str(run), arg]) == 2, arg
        err = capsys.readouterr().err
        assert expected in err and arg.split("=")[1] in err and "Traceback" not in err, err


def test_list_shows_options_sources_and_docs(capsys: pytest.CaptureFixture[str]) -> None:
    # In this process through the console script's entry point: `racekit list` only prints.
    assert main(["list"]) == 0
    stdout = capsys.readouterr().out
    for group in (
        "backend",
        "track",
        "vehicle",
        "observation",
        "action",
        "reward",
        "termination",
        "curriculum",
        "algo",
        "experiment",
    ):
        assert f"{group}  (choose with {group}=NAME)" in stdout
    assert "thesis_speed2  [racekit]" in stdout.replace("   ", "  ") or "thesis_speed2" in stdout
    assert "[smooth]" in stdout  # the first-party plugin's option and terms
    assert main(["list", "curriculum"]) == 0
    one = capsys.readouterr().out
    assert "stages8" in one and "reward" not in one.split("\n")[0]
    assert main(["list", "nonsense"]) == 2


@pytest.mark.parametrize(
    ("overrides", "expected"),
    [
        (["+algo.foo=1"], "algo.foo: unknown key"),
        (["seed=abc"], "seed:"),
        (["budget.steps=-5"], "budget.steps"),
        (["observation.lidar.rays=0"], "observation.lidar.rays"),
        (["observation.lidar.fov_deg=400"], "observation.lidar.fov_deg"),
        (["reward=nope"], "reward=nope: unknown reward option 'nope'. Options: progress, "),
        (["reward.progress.type=nope"], "reward.progress.type: unknown reward term 'nope'"),
        (["algo.batch_sizee=3"], "algo.batch_sizee"),
        (["vehicle.mass_kg=-3"], "vehicle.mass_kg"),
        (["track=file", "track.path=/nonexistent/track.npy"], "track.path"),
        (["track=file"], "track.path"),
        (["curriculum.stages.0.fraction=1.5"], "curriculum.stages.0.fraction"),
    ],
)
def test_bad_config_exits_2_naming_the_key(
    tmp_path: Path, overrides: list[str], expected: str, capsys: pytest.CaptureFixture[str]
) -> None:
    # In this process, through the same entry point (`main`) the console script calls: a process start per case
    # added seconds and no check; the installed command itself is run on bad input below.
    code = main(["train", *overrides, f"hydra.run.dir={tmp_path / 'run'}"])
    out, err = capsys.readouterr()
    assert code == 2, (out[-1000:], err[-2000:])
    assert expected in err + out
    assert "Traceback" not in err


def test_the_installed_command_exits_2_on_a_bad_key(tmp_path: Path) -> None:
    # One process start: the console script's exit status is main()'s, whose answer to each kind of bad input
    # (a bad track file among them: "not,a,track" below) is checked in this process.
    result = run_racekit("train", "+algo.foo=1", f"hydra.run.dir={tmp_path / 'run'}", cwd=tmp_path)
    assert result.returncode == 2, (result.stdout[-1000:], result.stderr[-2000:])
    assert "algo.foo: unknown key" in result.stderr and "Traceback" not in result.stderr


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        ("# x_m,y_m,w_tr_right_m,w_tr_left_m\n0,0,5,5\n10,0,5,5\n", "at least 4 points"),
        ("# x_m,y_m,w_tr_right_m,w_tr_left_m\n0,0,5,5\n100,0,5,5\n100,100,nan,5\n0,100,5,5\n", "NaN"),
        (
            "# x_m,y_m,w_tr_right_m,w_tr_left_m\n0,0,5,5\n100,0,-1,5\n100,100,5,5\n0,100,5,5\n",
            "must be > 0, got -1 in row 1 (line 3)",
        ),
        ("not,a,track\n", "bad.csv"),
    ],
)
def test_malformed_track_file_exits_2_naming_the_file(
    tmp_path: Path, content: str, expected: str, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text(content)
    code = main(["train", "track=file", f"track.path={bad}", f"hydra.run.dir={tmp_path / 'run'}"])
    err = capsys.readouterr().err
    assert code == 2, err[-2000:]
    assert "bad.csv" in err and expected.lower() in err.lower()
    assert "Traceback" not in err


def test_resume_of_something_that_is_not_a_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["train", f"resume={tmp_path}"]) == 2
    assert "not a racekit run directory" in capsys.readouterr().err


@SHARED_RUN
def test_corrupt_checkpoint_record_exits_2(
    tiny_run: tuple[Path, subprocess.CompletedProcess[str]], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = copy_of_tiny_run(tiny_run, tmp_path)
    (run / "models" / "progress.json").write_text("{not json")
    assert main(["train", f"resume={run}"]) == 2
    assert "progress.json" in capsys.readouterr().err


def test_batched_training_with_ppo_and_four_cars(tmp_path: Path) -> None:
    """n_envs > 1 steps the batched backend through the SB3 VecEnv: PPO's rollouts fill from 4 cars at once."""
    run = tmp_path / "run"
    result = run_racekit(
        "train", "experiment=thesis_formulation", "algo=ppo", "n_envs=4", "algo.n_steps=32", "algo.batch_size=64",
        "budget.steps=256", "log.progress_bar=false", f"hydra.run.dir={run}", cwd=tmp_path,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr[-3000:]
    progress = json.loads((run / "models" / "progress.json").read_text())
    assert progress["total_steps"] == 256  # 2 stages x 128 steps = 2 x 32 steps x 4 cars
    assert not (run / "models" / "stage_0_replay_buffer.pkl").exists()  # on-policy: no buffer to keep
    with open(run / "logs" / "stage_0" / "progress.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert int(float(rows[-1]["time/total_timesteps"])) == 128


@pytest.mark.slow
def test_ctrl_c_saves_a_checkpoint_and_resume_finishes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = tmp_path / "run"
    exe = Path(sys.executable).with_name("racekit")
    args = [str(exe), "train", "experiment=thesis_formulation", "budget.steps=400", "algo.learning_starts=50",
            *SMALL_SAC, "checkpoint.every_steps=100", "log.progress_bar=false", f"hydra.run.dir={run}"]  # fmt: skip
    # A job started in the background by a non-interactive shell (as CI may start the suite) inherits SIGINT
    # ignored; give the child the default disposition, as a terminal would.
    proc = subprocess.Popen(args, cwd=tmp_path, env={**os.environ, "OMP_NUM_THREADS": "1"},
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # fmt: skip
    progress_file = run / "models" / "progress.json"
    deadline = time.time() + 300
    while time.time() < deadline and proc.poll() is None:
        if progress_file.exists() and json.loads(progress_file.read_text())["total_steps"] >= 100:
            proc.send_signal(signal.SIGINT)
            break
        time.sleep(0.2)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 130, out[-2000:]
    assert "resume with: racekit train resume=" in out.lower()
    interrupted = json.loads(progress_file.read_text())
    assert interrupted["checkpoint"] and (run / "models" / interrupted["checkpoint"]).exists()
    assert not interrupted["finished"]
    # The resume in this process, through the console script's entry point (the interrupted run was a process).
    assert main(["train", f"resume={run}"]) == 0, capsys.readouterr().err[-2000:]
    assert json.loads(progress_file.read_text())["total_steps"] == 400


@SHARED_RUN
def test_lap_selection_keeps_the_best_model_and_evaluation_uses_it(
    tiny_run: tuple[Path, subprocess.CompletedProcess[str]], tmp_path: Path
) -> None:
    run = copy_of_tiny_run(tiny_run, tmp_path)
    progress = json.loads((run / "models" / "progress.json").read_text())
    best = progress["best"]
    # Selection runs only in whole-lap stages: the second half of the 300-step budget.
    assert best is not None and 150 < best["step"] <= 300 and 0.0 <= best["completion"] <= 1.0
    assert (run / "models" / "best.zip").exists() and (run / "models" / "final.zip").exists()
    summary = _summary(run)
    assert summary["model"] == "best" and summary["selection"] == best
    # The selection lap and the final evaluation are the same deterministic lap of the same model.
    assert summary["completion"] == pytest.approx(best["completion"])
    # Evaluating the run again (in this process, through the console script's entry point) uses it too.
    assert main(["evaluate", str(run), "episodes=1"]) == 0
    assert json.loads((run / "eval" / "episodes=1" / "summary.json").read_text())["model"] == "best"
