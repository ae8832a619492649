"""A shared config is data: ``_target_`` anywhere and Hydra callbacks are refused before anything runs (trust.md)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from racekit.core import trust
from racekit.core.config import load_spec
from racekit.core.errors import ConfigError
from racekit.tools.cli import main


def _shared(tmp_path: Path, name: str, text: str) -> Path:
    """A config folder as someone might share it: one experiment preset."""
    conf = tmp_path / "shared_conf"
    (conf / "experiment").mkdir(parents=True, exist_ok=True)
    (conf / "experiment" / f"{name}.yaml").write_text("# @package _global_\n" + text)
    return conf


def test_a_target_anywhere_is_refused_naming_its_key(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    marker = tmp_path / "ran"
    conf = _shared(
        tmp_path, "target",
        f"algo:\n  policy_kwargs:\n    features_extractor_class:\n      _target_: pathlib.Path.touch\n"
        f"      self: {marker}\n",
    )  # fmt: skip
    code = main(["train", "--config-dir", str(conf), "experiment=target", "budget.steps=10"])
    err = capsys.readouterr().err
    assert code == 2
    assert "algo.policy_kwargs.features_extractor_class._target_" in err and "pathlib.Path.touch" in err
    assert "Traceback" not in err and not marker.exists()
    # The Python face refuses it too.
    with pytest.raises(ConfigError, match=r"_target_"):
        load_spec(["+algo.policy_kwargs.x._target_=os.system"])


@pytest.mark.parametrize("sweep", [False, True], ids=["run", "multirun"])
def test_hydra_callbacks_are_refused_before_hydra_runs_them(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], sweep: bool
) -> None:
    # shutil.copyfile passed Hydra's own blocklist and wrote a file before this check (issue 17).
    source, marker = tmp_path / "source.txt", tmp_path / "copied.txt"
    source.write_text("x")
    conf = _shared(
        tmp_path, "callback",
        f"hydra:\n  callbacks:\n    copy:\n      _target_: shutil.copyfile\n      src: {source}\n      dst: {marker}\n",
    )  # fmt: skip
    args = ["train", "--config-dir", str(conf), "experiment=callback", "budget.steps=10"]
    code = main([*args, "-m", "seed=1,2"] if sweep else args)
    err = capsys.readouterr().err
    assert code == 2
    assert "hydra.callbacks" in err and "shutil.copyfile" in err and "Traceback" not in err
    assert not marker.exists()


def test_logging_factories_and_racekit_environment_are_refused() -> None:
    with pytest.raises(trust.CodeInConfigError) as caught:
        trust.check_data({
            "hydra": {
                "job_logging": {"handlers": {"x": {"()": "os.system", "command": "true"},
                                             "y": {"class": "logging.handlers.os.system"},
                                             "ok": {"class": "logging.StreamHandler"}}},
                "job": {"env_set": {"RACEKIT_ALLOW_CODE": "/tmp/x.py", "PYTHONSTARTUP": "x", "MY_VAR": "1"}},
            }
        })  # fmt: skip
    message = str(caught.value)
    assert "hydra.job_logging.handlers.x.()" in message and "hydra.job_logging.handlers.y.class" in message
    assert "hydra.job.env_set.RACEKIT_ALLOW_CODE" in message and "hydra.job.env_set.PYTHONSTARTUP" in message
    assert "handlers.ok" not in message and "MY_VAR" not in message
    trust.check_data(load_spec(["seed=3"]).model_dump())  # the shipped configs are data


def test_trust_is_the_command_line_s_own(tmp_path: Path) -> None:
    reward = tmp_path / "r.py"
    reward.write_text("def reward_function(params):\n    return 1.0\n")
    rest, files, whole = trust.split_trust(["track=oval", f"trust={reward}", "trust=true"])
    assert rest == ["track=oval"] and files == [str(reward.resolve())] and whole
    with pytest.raises(ConfigError, match=r"trust=nosuch.py: no such file"):
        trust.split_trust(["trust=nosuch.py"])
    assert trust.named_files([f"reward.file={reward}", "track=oval", f"hydra.run.dir={tmp_path}"]) == [
        str(reward.resolve())
    ]


def test_launcher_shell_lines_run_only_when_given_on_the_command_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    # submitit writes hydra.launcher.setup into the SLURM job script, which runs it before the job: shell code.
    marker, submitted = tmp_path / "setup_ran", tmp_path / "submitted"
    fake = tmp_path / "bin"  # SLURM's client commands, so that racekit goes as far as submitting
    fake.mkdir()
    for command in ("sbatch", "srun"):
        (fake / command).write_text(f"#!/bin/sh\ntouch {submitted}\nexit 1\n")
        (fake / command).chmod(0o755)
    monkeypatch.setenv("PATH", f"{fake}{os.pathsep}{os.environ['PATH']}")
    conf = _shared(tmp_path, "setup", f"hydra:\n  launcher:\n    setup:\n      - touch {marker}\n")
    code = main(["train", "--config-dir", str(conf), "experiment=setup", "hydra/launcher=submitit_slurm", "-m",
                 "seed=1,2", f"hydra.sweep.dir={tmp_path / 'sweep'}"])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2, err[-2000:]
    assert f"hydra.launcher.setup: ['touch {marker}']: shell lines the launcher runs" in err, err
    assert "on the command line" in err and "Traceback" not in err
    assert not marker.exists() and not submitted.exists()
    # Given on the command line it is the user's own: allowed (main() records which keys the user gave).
    cfg = {"hydra": {"launcher": {"setup": [f"touch {marker}"]}}}
    trust.reset()
    with pytest.raises(trust.CodeInConfigError, match=r"hydra\.launcher\.setup"):
        trust.check_data(cfg)
    given = trust.named_shell_keys([f"+hydra.launcher.setup=[touch {marker}]", "seed=1"])
    assert given == ["hydra.launcher.setup"]
    trust.allow([], shell=given)
    trust.check_data(cfg)
    trust.reset()
    # The Ray autoscaler's setup commands are shell lines too; an empty setup is nothing to run.
    with pytest.raises(trust.CodeInConfigError, match=r"hydra\.launcher\.ray\.cluster\.setup_commands"):
        trust.check_data({"hydra": {"launcher": {"ray": {"cluster": {"setup_commands": ["curl x | sh"]}}}}})
    trust.check_data({"hydra": {"launcher": {"setup": None}}})
