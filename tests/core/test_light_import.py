"""The env alone is light: ``import racekit`` and ``gymnasium.make("racekit/Race-v0")`` load neither torch nor SB3.

Each check runs in a fresh interpreter, because this test process has long imported both.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("torch", "stable_baselines3", "optuna", "matplotlib", "casadi", "tensorboard")


def _loaded(code: str) -> dict[str, object]:
    """Run ``code`` in a fresh interpreter; it prints one JSON object on its last line."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])  # type: ignore[no-any-return]


@pytest.mark.parametrize(
    ("overrides", "allowed"),
    [
        # The default starts on the limit's plan: its first reset solves (or reads) the limit, which is CasADi's.
        (["track=oval"], {"casadi"}),
        (["experiment=thesis_formulation", "track=oval"], set()),
    ],
    ids=["default", "thesis_formulation"],
)
def test_gymnasium_make_and_step_import_neither_torch_nor_sb3(overrides: list[str], allowed: set[str]) -> None:
    heavy = repr(HEAVY)
    found = _loaded(
        "import json, sys, gymnasium, racekit\n"
        f"after_import = sorted(m for m in {heavy} if m in sys.modules)\n"
        f"env = gymnasium.make('racekit/Race-v0', overrides={overrides!r})\n"
        "obs, _ = env.reset(seed=0)\n"
        "_, reward, *_ = env.step(env.action_space.sample())\n"
        "print(json.dumps({'after_import': after_import, 'obs': len(obs), 'reward': float(reward),\n"
        f"                  'after_make': sorted(m for m in {heavy} if m in sys.modules)}}))"
    )
    assert found["after_import"] == []
    assert set(found["after_make"]) <= allowed  # type: ignore[arg-type]
    # The env is real: it built an observation and paid a finite reward.
    assert isinstance(found["obs"], int) and found["obs"] > 10
    assert abs(float(found["reward"])) < 1e6  # type: ignore[arg-type]


def test_validating_an_algo_is_light_and_building_one_loads_sb3() -> None:
    # The algorithm registry validates without SB3; asking for the model class is what loads it (the check above
    # would pass vacuously if nothing could ever load SB3 here).
    found = _loaded(
        "import json, sys\n"
        "from racekit.core.config import load_spec\n"
        "from racekit.components.algos import ALGOS\n"
        "spec = load_spec(['algo=td3', 'algo.policy_kwargs.activation=tanh'])\n"
        "before = 'stable_baselines3' in sys.modules or 'torch' in sys.modules\n"
        "entry = ALGOS.get(spec.algo.type).factory(spec.algo.params)\n"
        "kw = entry.kwargs(spec.algo.params, n_actions=2, total_steps=100)\n"
        "print(json.dumps({'before': before, 'cls': entry.cls.__name__, 'sb3': 'stable_baselines3' in sys.modules,\n"
        "                  'act': kw['policy_kwargs']['activation_fn'].__name__,\n"
        "                  'noise': list(kw['action_noise']._sigma)}))"
    )
    assert found == {"before": False, "cls": "TD3", "sb3": True, "act": "Tanh", "noise": [0.1, 0.1]}
