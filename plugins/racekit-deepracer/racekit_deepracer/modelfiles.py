"""A DeepRacer model's own files, written from what a racekit run used (docs/deepracer.md, "Logs").

Every run under ``racekit train`` that builds the plugin's reward term or one of its action spaces writes, in
``RUN_DIR/deepracer/`` (the model folder deepracer-utils reads):

- ``model/model_metadata.json``: the action space (DeepRacer's discrete list or continuous ranges), the training
  algorithm, the sensor, the network and the version, in DeepRacer's keys;
- ``ip/hyperparameters.json``: DeepRacer's 14 hyperparameter keys, each from the racekit setting that played its
  part (PPO's ``n_epochs`` is ``num_epochs``, ``ent_coef`` is ``beta_entropy`` ...), or DeepRacer's default where
  racekit has no counterpart;
- ``racekit_mapping.json``: for every key of both files, the racekit setting it came from, or why it has none.

The files describe the run, not an import: ``racekit-deepracer train`` maps a model's files onto racekit, and what
is written here is what racekit then used (a minibatch shrunk, a speed clipped).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from racekit.api import ExperimentSpec, RunDir, validate_config
from racekit_deepracer.importer import HYPER_DEFAULTS

#: The version racekit's DeepRacer car matches: the >= 3 wheel radius (0.035 m), synchronous (paused) stepping.
VERSION = "5"
#: DeepRacer names only CNNs; racekit's policies are multilayer perceptrons on a vector observation.
NETWORK = "MULTILAYER_PERCEPTRON"
PPO_LIKE = ("ppo", "ppo_batched")
SAC_LIKE = ("sac", "sbx_sac")
#: SB3's initial entropy coefficient for ent_coef="auto" (it is then learned).
SB3_AUTO_ALPHA = 1.0


@dataclass(frozen=True)
class ModelFiles:
    """What was written for one model folder.

    Args:
        metadata: ``model_metadata.json``.
        hyperparameters: ``hyperparameters.json``.
        log_header: the first lines of the training log (:func:`log_header`).
    """

    metadata: dict[str, Any]
    hyperparameters: dict[str, Any]
    log_header: str


_written: dict[Path, ModelFiles] = {}


def run_spec(run: RunDir) -> ExperimentSpec:
    """The validated experiment of a run directory, from its composed ``.hydra/config.yaml``."""
    from omegaconf import OmegaConf  # Hydra's config library: only needed once per run

    raw = OmegaConf.to_container(OmegaConf.load(run.config), resolve=True)
    assert isinstance(raw, dict)
    return validate_config({str(key): value for key, value in raw.items()})


def model_metadata(spec: ExperimentSpec) -> tuple[dict[str, Any], dict[str, str]]:
    """``model_metadata.json`` of a run, and where each key came from.

    Args:
        spec: the run's experiment.
    """
    source: dict[str, str] = {}
    action = spec.action
    p = action.params
    if action.type == "deepracer_discrete":
        space: Any = [
            {"steering_angle": a.steering_angle, "speed": a.speed, "index": i} for i, a in enumerate(p.actions)
        ]
        kind = "discrete"
        source["action_space"] = "action.actions (action=deepracer_discrete)"
    elif action.type == "deepracer_continuous":
        space = {
            "steering_angle": {"low": p.steering_low, "high": p.steering_high},
            "speed": {"low": p.speed_low, "high": p.speed_high},
        }
        kind = "continuous"
        source["action_space"] = "action.steering_low/high, action.speed_low/high (action=deepracer_continuous)"
    else:
        space, kind = None, "continuous"
        source["action_space"] = (
            f"no counterpart: action={action.type} commands the car's pedals and steering, not DeepRacer's "
            "(steering angle, speed) pairs; null"
        )
    source["action_space_type"] = f"from action={action.type}"
    algo = spec.algo.type
    if algo in PPO_LIKE:
        trainer, source["training_algorithm"] = "clipped_ppo", f"algo={algo} (SB3's clipped PPO)"
    elif algo in SAC_LIKE:
        trainer, source["training_algorithm"] = "sac", f"algo={algo}"
    else:
        trainer = algo
        source["training_algorithm"] = f"no counterpart: algo={algo} is neither clipped_ppo nor sac; its racekit name"
    lidar = any(c.type == "lidar" for c in spec.observation.values())
    cameras = [c for c in spec.observation.values() if c.type == "camera"]
    names = ", ".join(sorted({c.type for c in spec.observation.values()}))
    network = NETWORK
    if cameras:
        sensor = ["FRONT_FACING_CAMERA"]
        source["sensor"] = "observation: a camera (racekit renders DeepRacer's front camera, docs/camera.md)"
        network = "DEEP_CONVOLUTIONAL_NETWORK_SHALLOW"
        source["neural_network"] = (
            "SB3's CnnPolicy (NatureCNN): the same three convolutions as DeepRacer's shallow CNN ([32, 8, 4], "
            "[64, 4, 2], [64, 3, 1]), then a 512-unit layer"
        )
    else:
        sensor = ["LIDAR"] if lidar else []
        source["sensor"] = (
            f"nearest name for racekit's observation ({names}); DeepRacer's camera is observation=deepracer_camera"
            + ("" if lidar else ": no LiDAR either, so an empty list")
        )
        source["neural_network"] = (
            f"no counterpart: DeepRacer names only CNNs; racekit's {spec.algo.params.policy} on the vector observation"
        )
    source["version"] = "racekit's car has the version >= 3 wheel radius and version >= 4 synchronous stepping"
    data = {
        "action_space": space,
        "sensor": sensor,
        "neural_network": network,
        "training_algorithm": trainer,
        "action_space_type": kind,
        "version": VERSION,
    }
    return data, source


def episodes_per_iteration(spec: ExperimentSpec) -> int | None:
    """The sim trace's episodes per iteration (the ``deepracer`` reward term's), None without that term."""
    for component in spec.reward.values():
        if component.type == "deepracer":
            return int(component.params.episodes_per_iteration)
    return None


def hyperparameters(spec: ExperimentSpec) -> tuple[dict[str, Any], dict[str, str]]:
    """``hyperparameters.json`` of a run (DeepRacer's keys, in its order), and where each value came from.

    Args:
        spec: the run's experiment.
    """
    algo, p = spec.algo.type, spec.algo.params
    values: dict[str, Any] = dict(HYPER_DEFAULTS)
    src: dict[str, str] = {}

    def default(key: str, why: str) -> None:
        src[key] = f"no counterpart: {why}; DeepRacer's default {HYPER_DEFAULTS[key]!r}"

    values["batch_size"], src["batch_size"] = int(p.batch_size), "algo.batch_size"
    values["lr"], src["lr"] = float(p.learning_rate), "algo.learning_rate"
    values["discount_factor"], src["discount_factor"] = float(p.gamma), "algo.gamma"
    if algo in PPO_LIKE:
        values["num_epochs"], src["num_epochs"] = int(p.n_epochs), "algo.n_epochs"
        values["beta_entropy"], src["beta_entropy"] = float(p.ent_coef), "algo.ent_coef"
        default("sac_alpha", f"algo={algo} is PPO")
        per_update, update_src = int(p.n_steps) * spec.n_envs, "algo.n_steps x n_envs"
    else:
        default("num_epochs", f"algo={algo} takes gradient steps per env step, not epochs")
        default("beta_entropy", f"algo={algo} is not PPO")
        per_update, update_src = int(getattr(p, "train_freq", 1)) * spec.n_envs, "algo.train_freq x n_envs"
        alpha = getattr(p, "ent_coef", None)
        if isinstance(alpha, float | int):
            values["sac_alpha"], src["sac_alpha"] = float(alpha), "algo.ent_coef (a fixed temperature)"
        elif isinstance(alpha, str) and alpha.startswith("auto"):
            start = float(alpha.split("_", 1)[1]) if "_" in alpha else SB3_AUTO_ALPHA
            values["sac_alpha"] = start
            src["sac_alpha"] = f"algo.ent_coef={alpha}: SB3 learns the temperature; this is its starting value"
        else:
            default("sac_alpha", f"algo={algo} has no entropy temperature")
    values["loss_type"] = "mean squared error"
    src["loss_type"] = "SB3 fits the value function (critics) with mean squared error"
    values["exploration_type"] = "categorical"
    src["exploration_type"] = "racekit samples actions from the policy, DeepRacer's 'categorical'"
    default("e_greedy_value", "no e-greedy exploration in racekit")
    default("epsilon_steps", "no e-greedy exploration in racekit")
    values["stack_size"], src["stack_size"] = 1, "racekit stacks no observations (DeepRacer ignores the key too)"
    k = episodes_per_iteration(spec)
    if k is None:
        default("num_episodes_between_training", "no deepracer reward term, so no sim-trace iterations")
    else:
        values["num_episodes_between_training"] = k
        src["num_episodes_between_training"] = (
            f"reward.episodes_per_iteration (the sim trace's iterations); racekit updates every {update_src} = "
            f"{per_update} steps, not every {k} episodes"
        )
    total = sum(spec.curriculum.scaled(spec.budget.steps))
    values["term_cond_max_episodes"] = max(1, math.ceil(total / max(per_update, 1)))
    src["term_cond_max_episodes"] = (
        f"DeepRacer's training iterations: the run's {total} steps (budget.steps or the curriculum) / {update_src} "
        f"({per_update}), rounded up"
    )
    default("term_cond_avg_score", "DeepRacer parses it and never uses it")
    return values, src


def log_header(spec: ExperimentSpec, metadata: dict[str, Any], hyper: dict[str, Any]) -> str:
    """The lines DeepRacer's training log starts with, in the form deepracer-utils parses them: the world, the
    hyperparameters, the action space, the sensors and network."""
    world = getattr(spec.track.params, "route", None) or spec.track.type
    sensors = "[" + ", ".join(f"'{s}'" for s in metadata["sensor"]) + "]"
    return (
        f"racekit-deepracer: training log of a racekit run ({spec.name})\n"
        f" * /WORLD_NAME: {world}\n"
        "Using the following hyper-parameters\n"
        f"{json.dumps(hyper, indent=2)}\n"
        f"Loaded action space from file: {json.dumps(metadata['action_space'])}\n"
        f"Sensor list {sensors}, network {metadata['neural_network']}, simapp_version {float(VERSION):.1f}\n"
    )


def _write_json(path: Path, data: Any) -> None:
    """Write ``data`` to ``path`` through a temporary file, so a reader never sees half a file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2) + "\n")
    os.replace(tmp, path)


def write_model_files(run: RunDir) -> ModelFiles | None:
    """Write ``model_metadata.json``, ``hyperparameters.json`` and ``racekit_mapping.json`` for ``run`` from its
    composed config, once per process; None when the run has no config (not a ``racekit train`` job).

    Args:
        run: the run directory of the Hydra job.
    """
    root = run.deepracer
    if root in _written:
        return _written[root]
    if not run.config.is_file():
        return None
    spec = run_spec(run)
    metadata, meta_src = model_metadata(spec)
    hyper, hyper_src = hyperparameters(spec)
    _write_json(root / "model" / "model_metadata.json", metadata)
    _write_json(root / "ip" / "hyperparameters.json", hyper)
    _write_json(root / "racekit_mapping.json", {"model_metadata": meta_src, "hyperparameters": hyper_src})
    files = _written[root] = ModelFiles(metadata, hyper, log_header(spec, metadata, hyper))
    return files
