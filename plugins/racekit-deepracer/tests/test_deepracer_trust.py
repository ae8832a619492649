"""A reward file named only inside a shared config does not run until the user names or allows it (docs/trust.md)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from drhelpers import DEEPRACER

from racekit.core import trust
from racekit.core.config import add_config_dir, clear_config_dirs, load_spec
from racekit.core.errors import ConfigError
from racekit.envs.core import RaceCore


@pytest.fixture(autouse=True)
def _fresh_permissions(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    monkeypatch.setenv(trust.KEY_ENV, str(tmp_path / "trust.key"))
    trust.reset()
    yield
    trust.reset()
    clear_config_dirs()


def test_a_reward_file_named_by_a_shared_config_runs_only_once_allowed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    marker = tmp_path / "imported"
    reward = tmp_path / "shared_reward.py"
    reward.write_text(f"open({str(marker)!r}, 'w').close()\n\ndef reward_function(params):\n    return 1.0\n")
    conf = tmp_path / "conf" / "experiment"
    conf.mkdir(parents=True)
    (conf / "shared.yaml").write_text(
        f"# @package _global_\ndefaults:\n  - deepracer\n  - override /reward: deepracer\nreward:\n  file: {reward}\n"
    )
    add_config_dir(str(tmp_path / "conf"))
    overrides = ["track=reinvent2018", "experiment=shared"]  # a shared preset on experiment=deepracer
    spec = load_spec(overrides)  # composing and validating run nothing
    with pytest.raises(ConfigError, match=r"reward\.file: .*shared_reward\.py: this code file is named by a config"):
        RaceCore(spec, n=1, seed=0)
    assert not marker.exists()

    rest, allowed, whole = trust.split_trust([*overrides, f"trust={reward}"])  # racekit train ... trust=PATH
    trust.allow(allowed, whole=whole)
    RaceCore(load_spec(rest), n=1, seed=0)
    assert marker.exists()
    assert f"racekit: running reward.file: {reward.resolve()}" in capsys.readouterr().out


def test_a_reward_file_on_the_command_line_runs_and_is_recorded_in_the_run(tmp_path: Path) -> None:
    reward = tmp_path / "mine.py"
    reward.write_text("def reward_function(params):\n    return 1.0\n")
    run = tmp_path / "run"
    run.mkdir()
    named = [*DEEPRACER, "track=reinvent2018", "reward=deepracer", f"reward.file={reward}"]
    spec = load_spec(named)
    trust.allow([], run=run)  # as a racekit train job does
    RaceCore(spec, n=1, seed=0)
    assert trust.is_recorded(run, reward)
    # Later (racekit evaluate RUN / resume=RUN): the run's saved overrides name it, and its record vouches for it.
    trust.reset()
    trust.allow([], run=run)
    RaceCore(load_spec(named, named=False))
    reward.write_text("def reward_function(params):\n    return 2.0\n")  # changed since: no longer vouched for
    with pytest.raises(ConfigError, match=r"named by a config"):
        RaceCore(load_spec(named, named=False))
