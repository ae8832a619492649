"""``model_metadata.json`` and ``hyperparameters.json`` -> racekit overrides (docs/deepracer.md s3).

:func:`overrides_from_files` maps a DeepRacer model's files onto racekit's options and SB3's PPO or SAC, and lists
every key that has no exact SB3 equivalent together with what racekit does instead. ``racekit-deepracer train``
prints that list once, writes it to ``deepracer_import.json`` in the run directory, and trains.
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from racekit.api import ConfigError

#: DeepRacer's defaults (sagemaker_graph_manager.get_updated_hyper_parameters).
HYPER_DEFAULTS: dict[str, Any] = {
    "batch_size": 64,
    "num_epochs": 10,
    "lr": 0.0003,
    "beta_entropy": 0.01,
    "sac_alpha": 0.2,
    "discount_factor": 0.999,
    "loss_type": "mean squared error",
    "num_episodes_between_training": 20,
    "exploration_type": "categorical",
    "e_greedy_value": 0.05,
    "epsilon_steps": 10000,
    "stack_size": 1,
    "term_cond_max_episodes": 100000,
    "term_cond_avg_score": 100000,
}
CONTROL_HZ = 15.0
#: DRfC caps an iteration's experience at about this many steps (docs/deepracer.md s3.3).
MAX_ROLLOUT_STEPS = 10_000
#: What the simulator sends the car at most / least (rollout_agent_ctrl.py): speeds outside are clipped to these.
SPEED_RANGE = (0.1, 4.0)
STEER_LIMIT_DEG = 30.0


class DeepRacerImportWarning(UserWarning):
    """A DeepRacer file was imported with a default or a clip DeepRacer applied (the message names the key)."""


def lenient_metadata(metadata: dict[str, Any], path: Path) -> tuple[dict[str, Any], list[str]]:
    """``model_metadata.json`` as DeepRacer's ``parse_model_metadata`` and simulator take it, and what changed.

    Missing keys get DeepRacer's defaults (``action_space_type`` discrete, ``training_algorithm`` clipped_ppo,
    ``sensor`` the legacy camera, ``neural_network`` the shallow CNN, ``version`` 2 with a sensor list else 1); the
    two type names are lower-cased and stripped as DeepRacer does; action speeds above 4 m/s or below 0.1 m/s
    (2019 consoles allowed up to 8 m/s) and steering beyond +-30 degrees are clipped, as the simulator clips what it
    sends the car. ``action_space`` stays required (DeepRacer refuses a file without one too).

    Args:
        metadata: the parsed file.
        path: its path (for the messages).

    Returns:
        The metadata to import and one line per change, naming the key.
    """
    data = json.loads(json.dumps(metadata))  # a deep copy: the caller's dict stays as read
    changes: list[str] = []
    defaults = (
        ("action_space_type", "discrete"),
        ("training_algorithm", "clipped_ppo"),
        ("neural_network", "DEEP_CONVOLUTIONAL_NETWORK_SHALLOW"),
    )
    version_default = "2" if "sensor" in data else "1"
    if "sensor" not in data:
        data["sensor"] = ["observation"]
        changes.append("sensor: missing; DeepRacer's default ['observation'] (the legacy front camera)")
    if "version" not in data:
        data["version"] = version_default
        changes.append(f"version: missing; DeepRacer's default '{version_default}' (2 with a sensor list, else 1)")
    for key, default in defaults:
        if key not in data:
            data[key] = default
            changes.append(f"{key}: missing; DeepRacer's default '{default}'")
        elif key != "neural_network" and isinstance(data[key], str) and data[key] != data[key].lower().strip():
            changes.append(f"{key}: '{data[key]}' read as '{data[key].lower().strip()}', as DeepRacer reads it")
            data[key] = data[key].lower().strip()
    space = data.get("action_space")
    if data["action_space_type"] == "discrete" and isinstance(space, list):
        for i, action in enumerate(space):
            if not isinstance(action, dict):
                continue
            changes += _clip(action, "speed", *SPEED_RANGE, f"action_space[{i}].speed")
            changes += _clip(
                action, "steering_angle", -STEER_LIMIT_DEG, STEER_LIMIT_DEG, f"action_space[{i}].steering_angle"
            )
    elif data["action_space_type"] == "continuous" and isinstance(space, dict):
        for name, (lo, hi) in (("speed", SPEED_RANGE), ("steering_angle", (-STEER_LIMIT_DEG, STEER_LIMIT_DEG))):
            bounds = space.get(name)
            if isinstance(bounds, dict):
                for end in ("low", "high"):
                    changes += _clip(bounds, end, lo, hi, f"action_space.{name}.{end}")
    return data, changes


def _clip(holder: dict[str, Any], key: str, low: float, high: float, label: str) -> list[str]:
    """Clip ``holder[key]`` to [low, high] in place; the change as a line (none when inside or not a number)."""
    try:
        value = float(holder[key])
    except (KeyError, TypeError, ValueError):
        return []
    clipped = min(max(value, low), high)
    if clipped == value:
        return []
    holder[key] = clipped
    return [f"{label}: {value:g} clipped to {clipped:g} (DeepRacer's simulator sends the car at most {low:g}-{high:g})"]


@dataclass
class Imported:
    """The result of an import.

    Args:
        overrides: racekit Hydra overrides.
        notes: one line per DeepRacer key without an exact SB3/racekit equivalent: what racekit did instead.
        episodes_per_iteration: ``num_episodes_between_training`` (the sim trace's iterations).
    """

    overrides: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    episodes_per_iteration: int = 20


def _read(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{path}: file not found") from None
    except IsADirectoryError:
        raise ConfigError(f"{path}: is a folder; give the JSON file itself") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read it ({type(exc).__name__})") from None
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{path}, line {exc.lineno}: not valid JSON ({exc.msg})") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a JSON object")
    return data


# hyperparameters.json's numbers: (whole number, lowest value); DeepRacer's exports write some as strings ("64").
_HYPER_NUMBERS: dict[str, tuple[bool, float]] = {
    "batch_size": (True, 1), "num_epochs": (True, 1), "lr": (False, 0), "beta_entropy": (False, 0),
    "sac_alpha": (False, 0), "discount_factor": (False, 0), "num_episodes_between_training": (True, 1),
    "e_greedy_value": (False, 0), "epsilon_steps": (True, 0), "stack_size": (True, 1),
    "term_cond_max_episodes": (True, 1), "term_cond_avg_score": (False, -math.inf),
}  # fmt: skip


def _typed(hyper: dict[str, Any], path: Path | None) -> dict[str, Any]:
    """``hyper`` with its numbers as numbers (a number written as a string is taken), or a ConfigError naming the
    file, the key and the value."""
    typed = dict(hyper)
    for key, (whole, low) in _HYPER_NUMBERS.items():
        value = hyper[key]
        try:
            if isinstance(value, bool) or not isinstance(value, (int, float, str)):
                raise ValueError
            number = float(value)
        except ValueError:
            raise ConfigError(f"{path}: {key}: expected a number, got {value!r}") from None
        if not math.isfinite(number) or number < low or (whole and not number.is_integer()):
            kind = "a whole number" if whole else "a finite number"
            raise ConfigError(f"{path}: {key}: expected {kind} >= {low:g}, got {value!r}")
        typed[key] = int(number) if whole else number
    for key in ("loss_type", "exploration_type"):
        if not isinstance(hyper[key], str):
            raise ConfigError(f"{path}: {key}: expected a string, got {hyper[key]!r}")
    return typed


def episode_steps(track_length_m: float, speed_low: float, speed_high: float) -> int:
    """Steps of one lap at the middle of the speed range at 15 Hz: the episode length used to turn DeepRacer's
    episodes per iteration into SB3's steps per rollout."""
    return max(1, math.ceil(track_length_m / (0.5 * (speed_low + speed_high)) * CONTROL_HZ))


def rollout_and_batch(episodes: int, lap_steps: int, batch_size: int) -> tuple[int, int]:
    """``(n_steps, batch_size)``: K episodes of ``lap_steps`` (capped at 10,000 steps), and DeepRacer's rule that the
    minibatch shrinks to the largest power of 2 not above the iteration's steps."""
    n_steps = max(1, min(episodes * lap_steps, MAX_ROLLOUT_STEPS))
    if batch_size > n_steps:
        batch_size = 2 ** int(math.log2(n_steps))
    return n_steps, batch_size


def action_overrides(metadata: dict[str, Any], path: Path) -> tuple[list[str], float, float]:
    """``action=`` overrides from ``action_space``; also the speed range (for the episode length)."""
    space = metadata.get("action_space")
    kind = metadata.get("action_space_type", "discrete")
    if space is None:
        raise ConfigError(f"{path}: action_space: missing (required)")
    if kind == "continuous":
        try:
            steer, speed = space["steering_angle"], space["speed"]
            lo_s, hi_s, lo_v, hi_v = (
                float(steer["low"]),
                float(steer["high"]),
                float(speed["low"]),
                float(speed["high"]),
            )
        except (KeyError, TypeError, ValueError):
            raise ConfigError(
                f"{path}: action_space: a continuous space needs steering_angle and speed, each {{low, high}}"
            ) from None
        out = ["action=deepracer_continuous", f"action.steering_low={lo_s}", f"action.steering_high={hi_s}"]
        return [*out, f"action.speed_low={lo_v}", f"action.speed_high={hi_v}"], lo_v, hi_v
    if kind != "discrete":
        raise ConfigError(f"{path}: action_space_type: expected 'discrete' or 'continuous', got {kind!r}")
    try:
        pairs = [(float(a["steering_angle"]), float(a["speed"])) for a in space]
    except (KeyError, TypeError, ValueError):
        raise ConfigError(f"{path}: action_space: a discrete space is a list of {{steering_angle, speed}}") from None
    listed = ",".join(f"{{steering_angle:{s},speed:{v}}}" for s, v in pairs)
    speeds = [v for _, v in pairs]
    return ["action=deepracer_discrete", f"action.actions=[{listed}]"], min(speeds), max(speeds)


#: DeepRacer's sensor names for its cameras ("observation" is the 2019 console's name for the front camera).
CAMERAS = ("FRONT_FACING_CAMERA", "STEREO_CAMERAS", "observation")
LIDARS = ("LIDAR", "SECTOR_LIDAR", "DISCRETIZED_SECTOR_LIDAR")


def sensor_overrides(metadata: dict[str, Any]) -> tuple[list[str], list[str]]:
    """The observation for a model's ``sensor`` list and ``neural_network``, and what differs from DeepRacer.

    A camera in the list gives DeepRacer's front camera (``observation=deepracer_camera``) under SB3's CnnPolicy,
    whose NatureCNN has the three convolutions of DeepRacer's shallow CNN; LiDAR alone gives racekit's LiDAR
    observation (``observation=deepracer``, the base's). An ``observation=`` on the command line overrides both.

    Args:
        metadata: ``model_metadata.json`` after :func:`lenient_metadata` (it has a ``sensor`` list).
    """
    sensors = [str(s) for s in metadata.get("sensor", [])]
    network = str(metadata.get("neural_network", "DEEP_CONVOLUTIONAL_NETWORK_SHALLOW"))
    if not any(s in CAMERAS for s in sensors):
        return [], [
            f"sensor {sensors}: racekit's LiDAR and car state (observation=deepracer; DeepRacer's {network} has no "
            "counterpart: SB3's MlpPolicy on the vector)"
        ]
    notes = [
        f"sensor {sensors}: DeepRacer's front camera (observation=deepracer_camera, 160 x 120 grayscale, "
        "docs/camera.md) rendered from the track's geometry: no Gazebo scenery"
    ]
    if "STEREO_CAMERAS" in sensors:
        notes.append("STEREO_CAMERAS: one front camera (racekit renders no stereo pair)")
    if any(s in LIDARS for s in sensors):
        notes.append("LIDAR beside a camera: the camera alone (racekit's camera is the whole observation)")
    if network == "DEEP_CONVOLUTIONAL_NETWORK_SHALLOW":
        notes.append(f"neural_network {network}: SB3's NatureCNN, the same three convolutions")
    else:
        notes.append(f"neural_network {network}: SB3's NatureCNN (three convolutions; DeepRacer's has more layers)")
    notes.append(
        "training on the camera with NatureCNN runs at ~2.5x DeepRacer's real time on one core; "
        "algo.policy_kwargs.cnn=compact algo.n_epochs=3 (experiment=deepracer_camera) at ~15-20x"
    )
    return ["observation=deepracer_camera"], notes


def overrides_from_files(
    metadata_path: Path | None, hyper_path: Path | None, track_length_m: float = 17.709
) -> Imported:
    """Map the two DeepRacer files onto racekit overrides.

    Args:
        metadata_path: ``model_metadata.json`` (None: keep the run's action space and PPO).
        hyper_path: ``hyperparameters.json`` (None: DeepRacer's defaults).
        track_length_m: the track's length, for the episode length behind ``num_episodes_between_training``.
    """
    result = Imported()
    notes = result.notes
    metadata = _read(metadata_path) if metadata_path is not None else {}
    if metadata:
        assert metadata_path is not None
        metadata, changes = lenient_metadata(metadata, metadata_path)
        for change in changes:
            warnings.warn(f"{metadata_path.name}: {change}", DeepRacerImportWarning, stacklevel=2)
        notes += [f"model_metadata {change}" for change in changes]
    hyper = {**HYPER_DEFAULTS, **(_read(hyper_path) if hyper_path is not None else {})}
    unknown = sorted(set(hyper) - set(HYPER_DEFAULTS))
    if unknown:
        raise ConfigError(f"{hyper_path}: unknown key(s) {', '.join(unknown)}. Known: {', '.join(HYPER_DEFAULTS)}")
    hyper = _typed(hyper, hyper_path)

    speed_low, speed_high = 0.5, 1.0
    if metadata:
        assert metadata_path is not None
        actions, speed_low, speed_high = action_overrides(metadata, metadata_path)
        result.overrides += actions
        observation, sensor_notes = sensor_overrides(metadata)
        result.overrides += observation
        notes += sensor_notes
        if str(metadata.get("version", "5")) < "3":
            notes.append(f"version {metadata['version']}: racekit's car has the version >= 3 wheel radius (0.035 m)")
    algorithm = metadata.get("training_algorithm", "clipped_ppo")
    if algorithm not in ("clipped_ppo", "sac"):
        raise ConfigError(f"{metadata_path}: training_algorithm: expected 'clipped_ppo' or 'sac', got {algorithm!r}")

    lap = episode_steps(track_length_m, speed_low, speed_high)
    episodes = result.episodes_per_iteration = int(hyper["num_episodes_between_training"])
    n_steps, batch = rollout_and_batch(episodes, lap, int(hyper["batch_size"]))
    common = [f"algo.learning_rate={hyper['lr']}", f"algo.gamma={hyper['discount_factor']}"]
    if algorithm == "clipped_ppo":
        result.overrides += [
            "algo=ppo", *common, f"algo.batch_size={batch}", f"algo.n_epochs={hyper['num_epochs']}",
            f"algo.ent_coef={hyper['beta_entropy']}", f"algo.n_steps={n_steps}", "algo.clip_range=0.2",
            "algo.gae_lambda=0.95", "algo.max_grad_norm=1e9",
        ]  # fmt: skip
        notes.append(
            f"num_episodes_between_training {episodes}: SB3's PPO collects a fixed number of steps; n_steps = "
            f"{episodes} episodes x {lap} steps (one lap at the middle of the speed range at 15 Hz) = {n_steps}"
        )
        notes.append("max_grad_norm: DeepRacer does not clip gradients; racekit sets 1e9 (SB3's default is 0.5)")
        notes.append("advantages: DeepRacer normalises them over the whole iteration, SB3 per minibatch (kept: SB3's)")
    else:
        result.overrides += [
            "algo=sac", *common, f"algo.batch_size={hyper['batch_size']}", f"algo.ent_coef={hyper['sac_alpha']}",
            f"algo.train_freq={n_steps}", "algo.gradient_steps=-1", "algo.buffer_size=1000000",
        ]  # fmt: skip
        notes.append(
            f"num_episodes_between_training {episodes}: racekit's SAC trains every fixed number of steps: "
            f"train_freq = {n_steps} steps ({episodes} laps of {lap} steps), one gradient step per step collected"
        )
        notes.append(
            "target network: DeepRacer copies it once per iteration (tau = 1); SB3 soft-updates it (tau = 0.005), "
            "and uses twin Q networks where DeepRacer used Q + V"
        )
    if hyper["batch_size"] != batch and algorithm == "clipped_ppo":
        notes.append(f"batch_size {hyper['batch_size']} > steps per iteration: shrunk to {batch}, as DeepRacer does")
    if str(hyper["loss_type"]).lower() == "huber":
        notes.append("loss_type huber: SB3 fits the value function with mean squared error; racekit keeps MSE")
    if hyper["exploration_type"] != "categorical":
        notes.append(
            f"exploration_type {hyper['exploration_type']}: not available; racekit samples from the policy "
            "(DeepRacer's 'categorical')"
        )
    if int(hyper["stack_size"]) != 1:
        notes.append(f"stack_size {hyper['stack_size']}: ignored, as DeepRacer ignores it (no frame stacking)")
    total = int(hyper["term_cond_max_episodes"]) * n_steps
    notes.append(
        f"term_cond_max_episodes {hyper['term_cond_max_episodes']}: DeepRacer's number of training iterations; "
        f"racekit budget = iterations x n_steps = {total} steps, capped by the curriculum unless budget.steps is set"
    )
    if "term_cond_avg_score" in hyper:
        notes.append("term_cond_avg_score: parsed but never used by DeepRacer; ignored")
    return result


def write_notes(run_dir: Path, metadata: Path | None, hyper: Path | None, imported: Imported) -> Path:
    """Record the import in ``run_dir/deepracer_import.json``."""
    run_dir.mkdir(parents=True, exist_ok=True)
    out = run_dir / "deepracer_import.json"
    record = {
        "model_metadata": None if metadata is None else str(metadata),
        "hyperparameters": None if hyper is None else str(hyper),
        "overrides": imported.overrides,
        "no_exact_equivalent": imported.notes,
    }
    out.write_text(json.dumps(record, indent=2))
    return out
