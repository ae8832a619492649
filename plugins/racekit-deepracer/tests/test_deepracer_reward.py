"""Reward functions: loading any file, the shipped seven on a real step, DeepRacer's episode rules for the reward
(no call on the prepare step, called on the terminal step), and a bad value stopping the run."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from drhelpers import DEEPRACER, deepracer_spec, route, start_line_core
from racekit_deepracer import RewardFunctionError, Session
from racekit_deepracer.reward import SAMPLES, call_reward, load_reward_function
from stable_baselines3 import PPO

from racekit.components.context import snapshot
from racekit.core.errors import ConfigError
from racekit.tools.cli import main


def _write(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "reward_function.py"
    path.write_text(body)
    return path


def test_a_users_file_is_the_step_reward_from_the_second_step_on(tmp_path: Path) -> None:
    path = _write(tmp_path, "def reward_function(params):\n    return params['steps'] * 10 + params['speed']\n")
    core = start_line_core(deepracer_spec("reward=deepracer", f"reward.file={path}", "action.speed_low=0.5"))
    first = core.step(np.array([[0.0, -1.0]]))  # steps 2, commanded speed 0.5
    assert first.reward[0] == pytest.approx(20.5)
    core.reset()
    prepare = core.step(np.array([[0.0, 1.0]]))
    assert prepare.reward[0] == 0.0  # the prepare step is not rewarded (the function is not called)


# object_avoidance needs objects (an empty objects_distance fails, as in a DeepRacer time trial):
# test_deepracer_objects.py trains it.
@pytest.mark.parametrize("name", [s for s in SAMPLES if s != "object_avoidance"])
def test_shipped_functions_load_and_score_a_centred_car(name: str) -> None:
    core = start_line_core(deepracer_spec(f"reward.sample={name}", "track=reinvent2018_2020"))
    result = core.step(np.array([[0.0, 1.0]]))  # on the centre line, straight, 1.0 m/s (ranges 0.5-1.0)
    expected = {
        "ex1": 3.0 + 0.5 * 0 + 1.0,  # within marker 1, all wheels on, speed >= 1 -> 3.0 + 1.0
        "ex2": 100 * (100 * 0.14 / Session.of(core.world).geometry.length) / 2 + 1.0,  # progress/steps*100 + speed^2
        "ex3": 30 + 10 + 10 - 10,  # waypoint 1: centre lane (+10), fast zone but 1.0 m/s (-10)
        "ex4": 1.0,  # heading along the track
        "follow_centerline": 1.0,
        "stay_inside_borders": 1.0,
        "prevent_zigzag": 1.0,
    }[name]
    assert result.reward[0] == pytest.approx(expected, rel=1e-6)


def test_reward_on_the_terminal_step_is_the_functions_value(tmp_path: Path) -> None:
    path = _write(tmp_path, "def reward_function(params):\n    return 7.0 if params['is_offtrack'] else 1.0\n")
    rows = route("reinvent_base")
    core = start_line_core(deepracer_spec("reward=deepracer", f"reward.file={path}"))
    p0, p1 = rows[0, 0:2], rows[1, 0:2]
    t = (p1 - p0) / np.linalg.norm(p1 - p0)
    car = p0 + np.array([-t[1], t[0]]) * 0.6  # 0.6 m to the left: all four wheels off
    core.backend.place(np.arange(1), car[:1], car[1:], np.array([math.atan2(t[1], t[0])]), np.zeros(1))
    core.snap = snapshot(core.track, core.backend.state, hint=None)
    result = core.step(np.zeros((1, 2)))
    assert result.terminated[0] and result.reason[0] == "off_track" and result.reward[0] == 7.0


@pytest.mark.parametrize(
    "body, line, what",
    [
        ("def reward_function(params):\n    x = 1\n    return params['nope']\n", 3, "KeyError"),
        ("def reward_function(params):\n    r = float('nan')\n    return r\n", 3, "returned nan"),
        ("def reward_function(params):\n    return 1e300 * 1e300\n", 2, "returned inf"),
        (
            "def reward_function(params):\n    if params['steps'] > 0:\n        return 'fast'\n    return 1.0\n",
            3,
            "not a number",
        ),
        ("def reward_function(params):\n    return 2e5\n", 2, "outside [-1e5, 1e5]"),
        # it used to end the whole run with exit 0, as a success
        ("import sys\n\ndef reward_function(params):\n    sys.exit(0)\n", 4, "raised SystemExit"),
        # it hung the run forever; its own `except Exception` does not swallow the time limit
        (
            "def reward_function(params):\n    while True:\n        try:\n            pass\n"
            "        except Exception:\n            pass\n",
            2,  # the loop's line: Python runs a signal handler at the loop's jump back
            "took longer than 0.2 s (reward.time_limit_s=0.2",
        ),
    ],
)
def test_bad_values_name_the_file_the_line_and_the_params(tmp_path: Path, body: str, line: int, what: str) -> None:
    path = _write(tmp_path, body)
    core = start_line_core(deepracer_spec("reward=deepracer", f"reward.file={path}", "reward.time_limit_s=0.2"))
    with pytest.raises(RewardFunctionError) as err:
        core.step(np.zeros((1, 2)))
    message = str(err.value)
    assert f"{path}, line {line}:" in message and what in message
    assert "'steps': 2.0" in message and "'track_width':" in message  # that step's params


def test_loading_errors_name_the_file(tmp_path: Path) -> None:
    with pytest.raises(RewardFunctionError, match=r"line 1: syntax error: expected ':'"):
        load_reward_function(_write(tmp_path, "def reward_function(params)\n    return 1\n"))
    with pytest.raises(RewardFunctionError, match="defines no function reward_function"):
        load_reward_function(_write(tmp_path, "def reward(params):\n    return 1\n"))
    with pytest.raises(RewardFunctionError, match="file not found"):
        load_reward_function(tmp_path / "missing.py")
    with pytest.raises(ConfigError, match=r"reward\.file=PATH"):
        deepracer_spec("reward=deepracer")
    assert call_reward(lambda p: 3, Path("x.py"), {"steps": 2.0}) == 3.0


@pytest.mark.slow
def test_a_raising_function_stops_training_with_exit_2_and_keeps_the_checkpoint(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A real tiny PPO training; the function raises on its 400th call. The run exits 2 naming the file and line,
    and the checkpoint written before (every 128 steps) is intact and loads. In this process, through the console
    script's entry point (a process start added seconds and no check)."""
    path = _write(
        tmp_path,
        "calls = 0\n\ndef reward_function(params):\n    global calls\n    calls += 1\n"
        "    if calls >= 400:\n        raise ValueError('boom')\n    return 1.0\n",
    )
    run = tmp_path / "run"
    args = [
        "train", *DEEPRACER, "track=reinvent2018", "reward=deepracer", f"reward.file={path}",
        "algo.n_steps=64", "algo.batch_size=64", "budget.steps=2000", "checkpoint.every_steps=128",
        "eval.select_every_steps=null", "log.progress_bar=false", f"hydra.run.dir={run}",
    ]  # fmt: skip
    code = main(args)
    err = capsys.readouterr().err
    assert code == 2, err[-3000:]
    assert f"{path}, line 7: reward_function raised ValueError: boom" in err
    assert "Traceback" not in err
    progress = json.loads((run / "models" / "progress.json").read_text())
    assert progress["checkpoint"] and 128 <= progress["total_steps"] < 400
    model = PPO.load(run / "models" / progress["checkpoint"])
    assert model.num_timesteps == progress["total_steps"]


STATEFUL = """
calls = 0                      # module global, as lap-record functions keep
history = []


class Memory:
    previous_progress = None   # class attribute, as "previous progress" functions keep
    resets = 0


def reward_function(params):
    global calls
    calls += 1
    if Memory.previous_progress is not None and params["progress"] < Memory.previous_progress:
        Memory.resets += 1     # "Progress was reset": a new episode, or another car's progress
    Memory.previous_progress = params["progress"]
    history.append((calls, Memory.resets, params["steps"]))
    return 1.0 + 0.001 * calls + Memory.resets + 0.01 * params["progress"]
"""


def _rewards(tmp_path: Path, n: int, cars: list[int], steps: int = 120) -> np.ndarray:
    """(steps, n) rewards of ``n`` cars from the start line; car k of the batch drives car ``cars[k]``'s actions."""
    (tmp_path / "stateful.py").write_text(STATEFUL)
    core = start_line_core(deepracer_spec("reward=deepracer", f"reward.file={tmp_path / 'stateful.py'}"), n=n)
    out = np.zeros((steps, n))
    for k in range(steps):
        steer = np.array([0.6 * np.sin(0.05 * k + car) for car in cars])
        result = core.step(np.stack([steer, np.full(n, 0.5)], axis=1))
        out[k] = result.reward
        done = result.terminated | result.truncated
        if done.any():
            core.reset(np.flatnonzero(done))
    return out


def test_each_car_has_its_own_copy_of_a_stateful_reward_function(tmp_path: Path) -> None:
    """DeepRacer's workers each load the file: module globals and class attributes belong to one car. Eight cars
    together give, car by car, the rewards each gives alone."""
    together = _rewards(tmp_path, 8, list(range(8)))
    for car in range(8):
        alone = _rewards(tmp_path, 1, [car])[:, 0]
        np.testing.assert_array_equal(together[:, car], alone)
    # The cars drove differently (different resets and rewards), so one shared copy could not have matched.
    assert len({tuple(together[:, car]) for car in range(8)}) > 1
