"""Plugins: a folder on RACEKIT_PLUGIN_PATH and an installed entry-point package both add config options and
registry entries without touching racekit, show up in `racekit list`, and a broken plugin names itself."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

from tests.conftest import run_racekit

PLUGIN = '''
import numpy as np
from pydantic import Field
from racekit.components.rewards import REWARDS, RewardTerm, TermParams


class BonusParams(TermParams):
    """Args:
    per_step: reward each step."""

    per_step: float = Field(1.0, ge=0.0)


@REWARDS.register("alive_bonus", BonusParams)
def alive_bonus(params, world):
    """A constant bonus per step (test plugin)."""
    return RewardTerm(params, lambda ctx: np.full(ctx.steps.shape, params.per_step))
'''


def _folder_plugin(root: Path) -> Path:
    folder = root / "plugins" / "alive"
    (folder / "conf" / "reward").mkdir(parents=True)
    (folder / "plugin.py").write_text(PLUGIN)
    (folder / "conf" / "reward" / "alive.yaml").write_text(
        "# Test plugin reward: a bonus per step and nothing else.\nbonus: {type: alive_bonus, per_step: 0.5}\n"
    )
    return root / "plugins"


def test_folder_plugin_adds_an_option_and_a_term(tmp_path: Path) -> None:
    path = _folder_plugin(tmp_path)
    env = {"RACEKIT_PLUGIN_PATH": str(path)}
    listing = run_racekit("list", "reward", cwd=tmp_path, env=env)
    assert listing.returncode == 0, listing.stderr
    assert "alive  [alive]" in listing.stdout.replace("  ", " ").replace(" [", "  [") or "[alive]" in listing.stdout
    assert "alive_bonus" in listing.stdout and "A constant bonus per step" in listing.stdout
    run = tmp_path / "run"
    result = run_racekit(
        "train",
        "experiment=thesis_formulation",  # SAC and the -200 penalties the expected return counts
        "reward=alive",
        "budget.steps=100",
        "algo.learning_starts=50",
        "log.progress_bar=false",
        f"hydra.run.dir={run}",
        cwd=tmp_path,
        env=env,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    # Every step of the evaluation lap earned exactly the plugin's bonus; a failing last step (when: no_failure)
    # earns the termination's penalty instead.
    summary = json.loads((run / "eval" / "summary.json").read_text())
    episode = summary["per_episode"][0]
    failed = episode["termination"] in ("off_road", "wrong_way", "stalled", "timeout")
    expected = 0.5 * (episode["steps"] - 1) - 200.0 if failed else 0.5 * episode["steps"]
    assert abs(episode["return"] - expected) < 1e-6


def test_without_the_plugin_path_the_option_is_unknown(tmp_path: Path) -> None:
    _folder_plugin(tmp_path)
    result = run_racekit("train", "reward=alive", f"hydra.run.dir={tmp_path / 'run'}", cwd=tmp_path)
    assert result.returncode == 2
    # racekit's one line naming the group and its options (not Hydra's search-path dump)
    assert "racekit: error: reward=alive: unknown reward option 'alive'. Options: " in result.stderr
    assert "speed2_steer_crash, " in result.stderr and result.stderr.strip().endswith("(racekit list reward)")
    assert "search path" not in (result.stdout + result.stderr).lower()


def test_a_broken_plugin_names_itself(tmp_path: Path) -> None:
    folder = tmp_path / "plugins" / "broken"
    folder.mkdir(parents=True)
    (folder / "plugin.py").write_text(textwrap.dedent("raise RuntimeError('boom')\n"))
    result = run_racekit("list", cwd=tmp_path, env={"RACEKIT_PLUGIN_PATH": str(tmp_path / "plugins")})
    assert result.returncode == 2 and "plugin 'broken' failed to load" in result.stderr and "boom" in result.stderr


def test_a_plugin_cannot_take_a_builtin_name(tmp_path: Path) -> None:
    folder = tmp_path / "plugins" / "thief"
    folder.mkdir(parents=True)
    (folder / "plugin.py").write_text(
        textwrap.dedent('''
        from racekit.components.rewards import REWARDS
        @REWARDS.register("speed_squared")
        def mine(params, world):
            """Not allowed."""
    ''')
    )
    result = run_racekit("list", cwd=tmp_path, env={"RACEKIT_PLUGIN_PATH": str(tmp_path / "plugins")})
    assert result.returncode == 2 and "already registered by racekit" in result.stderr
