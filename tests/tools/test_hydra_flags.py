"""Hydra's flags work where Hydra users put them: before the overrides, after them, between them.

Every check runs the real ``racekit`` entry point and real Hydra (in this process where Hydra only prints, in a
subprocess where it launches jobs); an unknown option is answered in racekit's own line, exit 2.
"""

from __future__ import annotations

import io
import logging
import sys
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml

from racekit.tools.cli import main
from tests.conftest import run_racekit

OVERRIDES = ["vehicle=legran", "seed=5"]


def _job(out: str) -> None:
    cfg = yaml.safe_load(out)
    assert (cfg["vehicle"]["name"], cfg["seed"]) == ("legran", 5) and "hydra" not in cfg


def _hydra(out: str) -> None:
    cfg = yaml.safe_load(out)
    assert list(cfg) == ["hydra"] and cfg["hydra"]["job"]["name"] == "train"
    assert cfg["hydra"]["overrides"]["task"] == OVERRIDES


def _all(out: str) -> None:
    cfg = yaml.safe_load(out)
    assert cfg["seed"] == 5 and cfg["hydra"]["job"]["name"] == "train"


def _package(out: str) -> None:
    # -p picks one package; --resolve resolves it (the vehicle's name is plain, its section a mapping of numbers)
    assert out.startswith("# @package vehicle")
    assert yaml.safe_load(out)["name"] == "legran"


def _defaults(out: str) -> None:
    assert "Defaults List" in out and "vehicle/legran" in out and "track/oval" in out


def _info_all(out: str) -> None:
    assert "Config search path" in out and "Defaults List" in out and "seed: 5" in out


def _searchpath(out: str) -> None:
    rows = [line for line in out.splitlines() if line.startswith("|")]
    providers = [row.split("|")[1].strip() for row in rows[1:]]
    # racekit's own groups first, then the plugins' (the first-party plugins are installed in the test env)
    assert providers[:2] == ["hydra", "main"] and providers[-1] == "schema"
    assert "racekit plugin deepracer" in providers and "racekit plugin smooth" in providers


def _app_help(out: str) -> None:
    assert "== Configuration groups ==" in out and "vehicle: bastion" in out and "seed: 5" in out


def _hydra_help(out: str) -> None:
    assert out.startswith("Hydra (1.3") and "hydra/launcher: basic" in out


FLAGS: dict[str, tuple[list[str], Callable[[str], None]]] = {
    "cfg_job": (["--cfg", "job"], _job),
    "cfg_hydra": (["--cfg", "hydra"], _hydra),
    "cfg_all": (["-c", "all"], _all),
    "cfg_package_resolve": (["--cfg", "job", "-p", "vehicle", "--resolve"], _package),
    "info_defaults": (["--info", "defaults"], _defaults),
    "info_bare": (["--info"], _info_all),
    "info_searchpath": (["-i", "searchpath"], _searchpath),
    "help": (["--help"], _app_help),
    "hydra_help": (["--hydra-help"], _hydra_help),
}
PLACES = {
    "before": lambda flags: [*flags, *OVERRIDES],
    "after": lambda flags: [*OVERRIDES, *flags],
    "between": lambda flags: [OVERRIDES[0], *flags, OVERRIDES[1]],
}


@pytest.mark.parametrize("place", list(PLACES))
@pytest.mark.parametrize("flag", list(FLAGS))
def test_a_hydra_flag_works_before_or_after_the_overrides(
    flag: str, place: str, capsys: pytest.CaptureFixture[str]
) -> None:
    flags, check = FLAGS[flag]
    root = logging.getLogger()
    handlers, level, argv = list(root.handlers), root.level, list(sys.argv)
    code = main(["train", *PLACES[place](flags)])
    out = capsys.readouterr().out
    assert code == 0, out
    check(out)
    # The process goes on as it was: Hydra's --info binds a DEBUG root handler to this test's captured stdout, which
    # pytest closes after the test, and every later log record in the worker then failed on the closed file.
    assert (root.handlers, root.level, sys.argv) == (handlers, level, argv)


def test_a_hydra_app_leaves_the_callers_log_handlers_open(capsys: pytest.CaptureFixture[str]) -> None:
    # absl's handler (TensorBoard's, imported by SB3's logger) closes the stream it writes to when it is closed, and
    # Hydra's logging setup closed every handler in the process: in a pytest worker that stream was pytest's own
    # capture file, and every later test on the worker errored in pytest's capture.
    from absl import logging as absl_logging  # the real handler class, as TensorBoard's import creates it

    stream = io.StringIO()
    handler = absl_logging.PythonHandler(stream)
    assert main(["train", "--help"]) == 0
    assert "== Configuration groups ==" in capsys.readouterr().out
    assert not stream.closed
    handler.close()  # the caller's to close
    assert stream.closed


@pytest.mark.parametrize("command", ["optimal", "tune", "evaluate", "baseline"])
def test_commands_that_compose_show_their_config_through_hydra(
    command: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["vehicle=legran", "--cfg", "job", "seed=5"]
    if command == "evaluate":  # the run's own overrides, then the evaluation's
        (tmp_path / ".hydra").mkdir()
        (tmp_path / ".hydra" / "overrides.yaml").write_text("- track=spielberg\n- seed=9\n")
        args = [str(tmp_path), *args, "episodes=3"]
    if command == "tune":
        args = ["tune.n_trials=2", *args, "tune.study=x"]
    if command == "baseline":  # the tracking controller's own defaults are in the config it shows
        command, args = "evaluate", ["controller=baseline", *args, "episodes=2"]
    assert main([command, *args]) == 0
    cfg = yaml.safe_load(capsys.readouterr().out)
    assert (cfg["vehicle"]["name"], cfg["seed"]) == ("legran", 5)
    if "controller=baseline" in args:
        assert cfg["action"]["type"] == "throttle_steer" and cfg["env"]["action_hz"] > 5.0  # action=direct
    if (tmp_path / ".hydra").exists():
        assert cfg["track"]["circuit"] == "Spielberg" and cfg["eval"]["episodes"] == 3


def test_config_dir_adds_a_folder_for_train_and_for_optimal(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = tmp_path / "more" / "track"
    folder.mkdir(parents=True)
    (folder / "tiny.yaml").write_text("# a tiny oval\ntype: oval\nstraight: 50.0\nradius: 20.0\nwidth: 8.0\n")
    for args in (
        ["train", "track=tiny", "--cfg", "job", "--config-dir", str(tmp_path / "more")],
        ["train", f"--config-dir={tmp_path / 'more'}", "track=tiny", "--cfg", "job"],
        ["optimal", "track=tiny", "-cd", str(tmp_path / "more"), "--cfg", "job"],
    ):
        assert main(args) == 0, args
        assert yaml.safe_load(capsys.readouterr().out)["track"]["radius"] == 20.0
    # Without it the option is unknown again: the folder belongs to one command line.
    assert main(["train", "track=tiny", "--cfg", "job"]) == 2
    assert main(["train", "--config-dir", str(tmp_path / "nowhere"), "--cfg", "job"]) == 2
    assert "--config-dir" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["train", "track=nosuch"], "track=nosuch: unknown track option 'nosuch'. Options: "),
        (["train", "--cfg", "job", "reward=nosuch"], "reward=nosuch: unknown reward option 'nosuch'. Options: "),
        (["train", "-m", "algo=sac,nosuch"], "algo=sac,nosuch: unknown algo option 'nosuch'. Options: "),
        (["optimal", "vehicle=nosuch"], "vehicle=nosuch: unknown vehicle option 'nosuch'. Options: "),
        (["train", "--resolve", "seed=1"], "--resolve: only with --cfg or --help"),
        (["train", "-m", "--cfg", "job"], "--multirun and --cfg: give only one of"),
        (["optimal", "-m", "track=oval"], "racekit optimal: -m/--multirun sweeps racekit train"),
        (["evaluate", "RUN", "--config-name", "x"], "racekit evaluate: --config-name is for racekit train"),
    ],
)
def test_an_unknown_option_or_a_flag_misused_is_one_line_and_exit_2(
    args: list[str], expected: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(args) == 2
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert err.startswith(f"racekit: error: {expected}"), err
    assert len(err.splitlines()) == 1 and "search path" not in (captured.out + err).lower()
    if "Options: " in expected:  # the group's options as racekit lists them, shipped and plugins' alike
        group = expected.split("=")[0]
        listed = err.split("Options: ")[1].split(" (racekit list")[0].split(", ")
        assert err.endswith(f"(racekit list {group})") and len(listed) >= 3
    if "reward" in expected:
        assert "deepracer" in listed and "smooth_speed2" in listed


@pytest.mark.parametrize("place", ["before", "after"])
def test_multirun_flag_before_or_after_the_overrides_launches_every_member(
    tmp_path: Path, place: str, capsys: pytest.CaptureFixture[str]
) -> None:
    # budget.steps=0 fails validation in each member, so Hydra launches the sweep without training anything;
    # Hydra's logging stays off, as it would otherwise take over this test process's root logger.
    overrides = [
        "seed=1,2", "budget.steps=0", f"hydra.sweep.dir={tmp_path / 'sweep'}",
        "hydra/job_logging=disabled", "hydra/hydra_logging=disabled",
    ]  # fmt: skip
    args = ["-m", *overrides] if place == "before" else [*overrides, "--multirun"]
    main(["train", *args])
    members = {p.name: p for p in (tmp_path / "sweep").iterdir() if (p / ".hydra" / "overrides.yaml").exists()}
    assert sorted(members) == ["0", "1"]
    seeds = [yaml.safe_load((members[m] / ".hydra" / "overrides.yaml").read_text())[0] for m in ("0", "1")]
    assert seeds == ["seed=1", "seed=2"]
    assert capsys.readouterr().err.count("budget.steps") == 2  # each member validated, and refused


def test_the_reported_command_line_works_in_a_fresh_process(tmp_path: Path) -> None:
    """The issue's own case: ``racekit train track=oval --cfg job`` (a search path appended after it broke it)."""
    (tmp_path / "conf" / "reward").mkdir(parents=True)
    (tmp_path / "conf" / "reward" / "mine.yaml").write_text("# mine\nprogress: {type: progress, per_metre: 3.0}\n")
    result = run_racekit("train", "track=oval", "reward=mine", "--cfg", "job", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    cfg = yaml.safe_load(result.stdout)
    assert cfg["track"]["type"] == "oval" and cfg["reward"]["progress"]["per_metre"] == 3.0
