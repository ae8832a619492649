"""observation=deepracer_camera: the image spaces, the stacked frames, what it refuses, and a CnnPolicy that trains."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
from drhelpers import deepracer_spec

from racekit.core.errors import ConfigError
from racekit.envs import RaceCore
from racekit.run.runner import policy_for
from racekit.tools.cli import main

CAMERA = "observation=deepracer_camera"


@pytest.mark.parametrize(
    "overrides, shape",
    [((), (1, 120, 160)), (("observation.camera.channels=3",), (3, 120, 160)),
     (("observation.camera.stack=4",), (4, 120, 160)),
     (("observation.camera.channels=3", "observation.camera.stack=3", "observation.camera.width=80",
       "observation.camera.height=60"), (9, 60, 80))],
)  # fmt: skip
def test_the_observation_is_a_uint8_image_sb3_takes_as_one(overrides: tuple[str, ...], shape: tuple[int, ...]) -> None:
    from stable_baselines3.common.preprocessing import is_image_space, is_image_space_channels_first

    core = RaceCore(deepracer_spec(CAMERA, *overrides), n=2, seed=0)
    space = core.observation_space
    assert space.shape == shape and space.dtype == np.uint8
    assert is_image_space(space) and is_image_space_channels_first(space)  # no VecTransposeImage needed
    obs = core.reset()
    assert obs.shape == (2, *shape) and obs.dtype == np.uint8
    assert policy_for("MlpPolicy", space) == "CnnPolicy"


def test_stacked_frames_start_full_and_shift_newest_last() -> None:
    core = RaceCore(deepracer_spec(CAMERA, "observation.camera.stack=3"), n=2, seed=0)
    first = core.reset()
    # At a reset every slot holds the first frame (DeepRacer's stacking filter fills its stack so too).
    assert (first[:, 0] == first[:, 1]).all() and (first[:, 1] == first[:, 2]).all()
    moves = np.array([[0.0, 1.0], [0.5, 1.0]])  # DeepRacer's (steering, speed) in [-1, 1]
    second = core.step(moves).obs
    third = core.step(moves).obs
    assert (second[:, :2] == first[:, 1:]).all()
    assert (third[:, :2] == second[:, 1:]).all()
    assert (third[:, 2] != third[:, 1]).any()  # the cars moved: a new frame
    assert second is not third and first is not second  # new arrays: SB3 keeps the previous one
    # A new episode for car 1 fills its stack afresh; car 0 keeps its frames.
    again = core.reset(np.array([1]))
    assert (again[0] == third[0]).all()
    assert (again[1, 0] == again[1, 2]).all()


def test_a_camera_beside_vector_components_is_refused_with_the_keys() -> None:
    spec = deepracer_spec(CAMERA, "+observation.speed.type=speed")
    with pytest.raises(ConfigError, match=r"observation.camera: an image is the whole observation.*observation.speed"):
        RaceCore(spec, n=1)
    with pytest.raises(ConfigError, match=r"algo\.policy=CnnPolicy needs an image observation"):
        policy_for("CnnPolicy", RaceCore(deepracer_spec(), n=1).observation_space)


def test_a_bad_camera_value_exits_2_naming_the_key(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = "observation.camera.stack=5"
    # In this process, through the console script's entry point (a process start added seconds and no check).
    code = main(["train", "experiment=deepracer_ex1", CAMERA, bad, f"hydra.run.dir={tmp_path / 'run'}"])
    err = capsys.readouterr().err
    assert code == 2, err[-2000:]
    assert bad.split("=")[0].split(".")[-1] in err and "Traceback" not in err


@pytest.mark.slow
def test_a_deepracer_preset_trains_a_cnn_policy_on_the_camera(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``racekit train experiment=deepracer_ex1 observation=deepracer_camera``, 128 steps of PPO: SB3's CnnPolicy
    on (1, 120, 160) frames, the lap evaluated, and DeepRacer's model files name its camera and shallow CNN. In this
    process, through the console script's entry point (a process start added seconds and no check)."""
    run = tmp_path / "run"
    code = main(["train", "experiment=deepracer_ex1", CAMERA, "budget.steps=128", "algo.n_steps=64",
                 "algo.batch_size=64", "algo.n_epochs=1", "eval.select_every_steps=null", "log.progress_bar=false",
                 f"hydra.run.dir={run}"])  # fmt: skip
    assert code == 0, capsys.readouterr().err[-3000:]
    with zipfile.ZipFile(run / "models" / "final.zip") as archive:
        data = json.loads(archive.read("data"))
    assert "ActorCriticCnnPolicy" in data["policy_class"]["__init__"]
    assert data["observation_space"]["_shape"] == [1, 120, 160]
    summary = json.loads((run / "eval" / "summary.json").read_text())
    assert summary["train"]["steps"] == 128
    assert summary["episodes"] == 1 and 0.0 < summary["completion"] <= 1.0
    metadata = json.loads((run / "deepracer" / "model" / "model_metadata.json").read_text())
    assert metadata["sensor"] == ["FRONT_FACING_CAMERA"]
    assert metadata["neural_network"] == "DEEP_CONVOLUTIONAL_NETWORK_SHALLOW"


def test_the_camera_sees_the_simulator_s_obstacles() -> None:
    """A box 10 % of the lap ahead in the inner lane (left of the centre line on re:Invent 2018's first straight)
    changes the first frame where a box left of and just past the image's middle would stand; one half a lap away
    is out of sight."""

    def first_frame(progress: float) -> np.ndarray:
        spec = deepracer_spec(
            CAMERA, "objects=deepracer_boxes", f"objects.obstacles.positions=[[{progress},1]]",
            "+termination.collision.type=collision",
        )  # fmt: skip
        core = RaceCore(spec, n=1, seed=0)
        core.set_stage(1.0, random_start=None)  # at the start line, on the centre line
        return core.reset()[0]

    near, far = first_frame(0.1), first_frame(0.5)
    _, rows, cols = np.nonzero(near != far)
    assert rows.size > 200
    width = near.shape[-1]
    # The box's back face, ~1.5 m ahead, spans 0.0-0.4 m left of the car's axis: columns 80 - 126.2 px x (0.4 .. 0)
    # / 1.5 = 46-80 of 160 (the focal length is 126.2 px).
    assert width // 4 < cols.min() and cols.max() <= width // 2
    assert rows.min() < 26  # above the horizon row: the box (0.25 m) is taller than the camera (0.126 m)


@pytest.mark.slow
def test_the_camera_preset_trains_the_compact_cnn_at_three_epochs(tmp_path: Path) -> None:
    """``experiment=deepracer_camera``: PPO's CnnPolicy with racekit's compact extractor and 3 epochs, trained for
    128 real steps, its lap evaluated."""
    from stable_baselines3 import PPO

    from racekit.components.cnn import CompactCNN
    from racekit.core.config import load_spec
    from racekit.run.runner import train

    spec = load_spec(["experiment=deepracer_camera", "budget.steps=128", "algo.n_steps=64", "algo.batch_size=64",
                      "eval.select_every_steps=null", "log.progress_bar=false", "log.tensorboard=false"])  # fmt: skip
    assert spec.algo.params.n_epochs == 3
    summary = train(spec, tmp_path / "run")
    assert summary["train"]["steps"] == 128 and 0.0 < summary["completion"] <= 1.0
    model = PPO.load(tmp_path / "run" / "models" / "final.zip", device="cpu")
    assert isinstance(model.policy.features_extractor, CompactCNN)
    assert model.observation_space.shape == (1, 120, 160)
