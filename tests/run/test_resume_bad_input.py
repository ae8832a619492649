"""A damaged run directory, and racekit's own arguments, answered with exit 2 and a message naming the file, field
or argument, never a traceback (issue 17; docs/bad_input.md). In this process, through the console script's entry
point (``main``): each case ends before any training."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from racekit.tools.cli import main
from tests.conftest import SHARED_RUN, copy_of_tiny_run, run_racekit

TinyRun = tuple[Path, subprocess.CompletedProcess[str]]


def _exits_2(args: list[str], capsys: pytest.CaptureFixture[str], *expected: str) -> str:
    code = main(args)
    out, err = capsys.readouterr()
    assert code == 2, (args, out[-1500:], err[-1500:])
    assert "Traceback" not in err, err[-3000:]
    for text in expected:
        assert text in err, (args, err[-1500:])
    return err


@SHARED_RUN
@pytest.mark.parametrize(
    ("content", "expected"),
    [
        (b"", "the run record is empty"),  # Hydra's plain write cut short: it used to resume with the default config
        (b"\x00\xff\xfe garbage \x81", "unreadable run record"),
        (b"- seed=1\n- [unclosed\n", "unreadable run record"),
        (b"seed: 1\n", "not a list of key=value overrides"),
        (b"- 5\n", "not a list of key=value overrides"),
    ],
    ids=["empty", "binary", "not-yaml", "mapping", "not-overrides"],
)
def test_a_damaged_overrides_yaml_is_named_for_resume_and_evaluate(
    tiny_run: TinyRun, tmp_path: Path, capsys: pytest.CaptureFixture[str], content: bytes, expected: str
) -> None:
    run = copy_of_tiny_run(tiny_run, tmp_path)
    (run / ".hydra" / "overrides.yaml").write_bytes(content)
    for args in (["train", f"resume={run}"], ["evaluate", str(run)]):
        _exits_2(args, capsys, "overrides.yaml", expected)
    assert (run / ".hydra" / "overrides.yaml").read_bytes() == content  # nothing rewritten


def _progress(run: Path, **changes: object) -> None:
    path = run / "models" / "progress.json"
    path.write_text(json.dumps({**json.loads(path.read_text()), **changes}))


@SHARED_RUN
@pytest.mark.parametrize(
    ("changes", "expected"),
    [
        ({"stage": "1"}, "stage='1': expected a whole number from 0 to 2"),
        ({"stage": 9}, "stage=9: expected a whole number from 0 to 2"),
        ({"stage": 1, "stage_steps": 151, "finished": False}, "stage_steps=151: expected a whole number from 0 to 150"),
        ({"total_steps": 10**9}, "total_steps=1000000000: expected a whole number from 0 to 300"),
        ({"completed_stages": [0, 7]}, "completed_stages=7"),
        ({"checkpoint": "../../x.zip", "finished": False}, "checkpoint='../../x.zip': expected a file name in models/"),
    ],
    ids=["string-stage", "stage-past-the-curriculum", "more-steps-than-its-stage", "steps", "stages", "path"],
)
def test_a_progress_record_this_run_cannot_have_written_is_refused(
    tiny_run: TinyRun, tmp_path: Path, capsys: pytest.CaptureFixture[str], changes: dict, expected: str
) -> None:
    run = copy_of_tiny_run(tiny_run, tmp_path)
    _progress(run, **changes)
    before = (run / "models" / "progress.json").read_bytes()
    _exits_2(["train", f"resume={run}"], capsys, "progress.json", expected)
    assert (run / "models" / "progress.json").read_bytes() == before


@SHARED_RUN
def test_a_binary_progress_record_is_refused(
    tiny_run: TinyRun, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = copy_of_tiny_run(tiny_run, tmp_path)
    (run / "models" / "progress.json").write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff")
    _exits_2(["train", f"resume={run}"], capsys, "progress.json: unreadable progress record")


def _mid_stage(run: Path) -> Path:
    """Make the finished tiny run a run stopped at a checkpoint 50 steps into stage 1 (its stage_1 model as the
    checkpoint, a file racekit wrote and recorded), with its replay buffer; return the buffer's path."""
    models = run / "models"
    shutil.copyfile(models / "stage_1.zip", models / "ckpt_200.zip")
    shutil.copyfile(models / "stage_1_replay_buffer.pkl", models / "ckpt_200_replay_buffer.pkl")
    _progress(run, completed_stages=[0], stage=1, stage_steps=50, total_steps=200, finished=False,
              checkpoint="ckpt_200.zip", replay_buffer="ckpt_200_replay_buffer.pkl", selected_at=200)  # fmt: skip
    return models / "ckpt_200_replay_buffer.pkl"


@SHARED_RUN
def test_a_deleted_or_truncated_replay_buffer_is_named_on_resume(
    tiny_run: TinyRun, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = copy_of_tiny_run(tiny_run, tmp_path / "deleted")
    _mid_stage(run).unlink()
    _exits_2(["train", f"resume={run}"], capsys, "ckpt_200_replay_buffer.pkl", "is missing")
    run = copy_of_tiny_run(tiny_run, tmp_path / "cut")
    buffer = _mid_stage(run)
    buffer.write_bytes(buffer.read_bytes()[:1000])
    _exits_2(["train", f"resume={run}"], capsys, "ckpt_200_replay_buffer.pkl", "cut short")


@SHARED_RUN
def test_evaluating_with_another_observation_space_is_named(
    tiny_run: TinyRun, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = copy_of_tiny_run(tiny_run, tmp_path)
    _exits_2(
        ["evaluate", str(run), "observation.lidar.rays=61"], capsys,
        "trained on the observation space Box (41,), this config gives Box (71,)",
    )  # fmt: skip


@pytest.mark.parametrize("command", [["train"], ["optimal"], ["evaluate", "/nonexistent/run"], ["bench"]])
def test_an_override_without_a_key_is_named(command: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    _exits_2([*command, "=5"], capsys, "'=5': an override needs a key before '='")


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["bench", "seconds=abc"], "seconds=abc: not a number"),
        (["bench", "train_steps=1.5"], "train_steps=1.5: not a whole number"),
        (["bench", "seconds=-1"], "seconds=-1: must be a finite number above 0"),
        (["bench", "quick=maybe"], "quick=maybe: not a boolean"),  # it ran the whole benchmark (minutes)
        (["bench", "quick=true", "out=MISSING/x.json"], "does not exist (create it first)"),
        (["bench", "cold_start", "out=MISSING/x.json"], "does not exist (create it first)"),
        (["optimal", "track=oval", "out=/proc/racekit"], "out=/proc/racekit: cannot create this folder"),
        (["optimal", "track=oval", "out=FILE/x"], "cannot create this folder (Not a directory)"),
        (["train", "hydra.run.dir=/proc/racekit"], "hydra.run.dir=/proc/racekit: cannot create this folder"),
        (["train", "hydra.run.dir=FILE/run"], "cannot create this folder (Not a directory)"),
    ],
)
def test_racekit_s_own_arguments_are_checked_before_the_work(
    args: list[str], expected: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "file").write_text("a regular file")
    places = {"MISSING": str(tmp_path / "missing"), "FILE": str(tmp_path / "file")}
    for name, place in places.items():
        args = [a.replace(f"={name}/", f"={place}/") for a in args]
    _exits_2(args, capsys, expected)


def test_a_quoted_run_dir_is_checked_as_the_folder_hydra_uses(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Quoted, as racekit bench learning passes it: the check made a folder named "'" beside the real one.
    (tmp_path / "file").write_text("a regular file")
    with pytest.MonkeyPatch.context() as patch:
        patch.chdir(tmp_path)
        _exits_2(["train", f"hydra.run.dir='{tmp_path / 'file' / 'run'}'"], capsys, "(Not a directory)")
        _exits_2(["train", "hydra.run.dir='file/run'"], capsys, "(Not a directory)")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_a_sweep_with_a_failed_member_exits_2_naming_it(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # Hydra's basic launcher runs the members in this process; the valid one trains 20 steps.
    sweep = tmp_path / "sweep"
    code = main(["train", "-m", "experiment=thesis_formulation", "seed=abc,1", "budget.steps=20",
                 "algo.learning_starts=5", "log.progress_bar=false", f"hydra.sweep.dir={sweep}"])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2, err[-2000:]
    assert f"1 sweep member(s) failed: {sweep / '0'} (each has its error.json)" in err and "Traceback" not in err
    assert (sweep / "1" / "eval" / "summary.json").exists()  # the other member ran to its end
    assert json.loads((sweep / "0" / "error.json").read_text())["type"] == "ConfigError"

    # The same sweep again into the same folder is refused before any member starts: Hydra's launchers would
    # overwrite the members' records and models (issue 17).
    kept = (sweep / "1" / "eval" / "summary.json").read_bytes()
    code = main(["train", "-m", "experiment=thesis_formulation", "seed=2,1", "budget.steps=20",
                 "algo.learning_starts=5", "log.progress_bar=false", f"hydra.sweep.dir={sweep}"])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2, err[-2000:]
    assert f"hydra.sweep.dir={sweep}: this folder holds a sweep already (2 member run(s): 0, 1)" in err
    assert f"resume={sweep / '1'}" in err and "Traceback" not in err
    assert (sweep / "1" / "eval" / "summary.json").read_bytes() == kept
    assert json.loads((sweep / "0" / "error.json").read_text())["type"] == "ConfigError"  # the first sweep's


def test_a_joblib_sweep_without_a_sweep_dir_exits_2_naming_its_failed_members(tmp_path: Path) -> None:
    # joblib's workers are other processes: the master finds their error.json in the sweep folder it fixed itself
    # (Hydra's default, outputs/multirun/DATE/TIME); it exited 0 when no hydra.sweep.dir= was given (issue 17).
    result = run_racekit(
        "train", "-m", "experiment=thesis_formulation", "seed=abc,xyz", "hydra/launcher=joblib",
        "hydra.launcher.n_jobs=2", cwd=tmp_path,
    )  # fmt: skip
    assert result.returncode == 2, result.stderr[-3000:]
    (sweep,) = (tmp_path / "outputs" / "multirun").glob("*/*")
    members = [sweep.resolve() / "0", sweep.resolve() / "1"]
    assert all(json.loads((m / "error.json").read_text())["type"] == "ConfigError" for m in members)
    assert "2 sweep member(s) failed:" in result.stderr and "Traceback" not in result.stderr
