"""``racekit bench camera``: the front camera's render rate and one car training on it, beside DeepRacer's 15 Hz.

DeepRacer's simulator steps its car in real time, 15 frames a second; racekit's figure is how many times faster one
car trains on one core: env steps/s of PPO on ``experiment=deepracer_camera`` (the camera, the compact CNN, 3
epochs; the rollouts and the updates together) over 15. Measured in the same run, for scale: the renderer alone, the
env stepping without learning, the same env with the LiDAR observation of ``experiment=deepracer_ex1``, and SB3's
NatureCNN with DeepRacer's 10 epochs (``experiment=deepracer_ex1 observation=deepracer_camera``).
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from racekit.core.config import load_spec
from racekit.core.errors import ConfigError
from racekit.envs import RaceEnv, RaceVecEnv

#: DeepRacer's simulator: one car, real time at its 15 Hz control rate.
DEEPRACER_STEPS_PER_S = 15.0
PRESET = ["experiment=deepracer_camera"]
LIDAR = ["experiment=deepracer_ex1"]
#: The camera under SB3's default CNN and DeepRacer's default epochs, the reference the preset is compared with.
NATURE = [*LIDAR, "observation=deepracer_camera"]


def _per_s(fn: Any, count: int, seconds: float, warmup: int = 5) -> tuple[float, float]:
    """Calls ``fn`` for about ``seconds`` after ``warmup`` calls; ``count`` items per call. Returns items per
    wall-clock second and per second of this process's CPU time (one core's rate on a busy machine)."""
    for _ in range(warmup):
        fn()
    calls, start, cpu = 0, time.perf_counter(), time.process_time()
    while time.perf_counter() - start < seconds:
        fn()
        calls += 1
    return calls * count / (time.perf_counter() - start), calls * count / (time.process_time() - cpu)


def _train_rates(spec: Any, env: Any, steps: int) -> tuple[float, float]:
    """Env steps per wall-clock and per CPU second of SB3 learning ``steps`` steps, the first rollout excluded."""
    # Imported on call: torch and SB3 load for the training measurement only.
    from stable_baselines3.common.callbacks import BaseCallback

    from racekit.components.algos import ALGOS
    from racekit.run.runner import make_model

    entry = ALGOS.get(spec.algo.type).factory(spec.algo.params)
    model = make_model(spec, entry, env, total_steps=10 * steps)
    warm = 4

    class Clock(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.start: tuple[float, float, int] | None = None

        def _on_step(self) -> bool:
            if self.start is None and self.num_timesteps >= warm:
                self.start = (time.perf_counter(), time.process_time(), self.num_timesteps)
            return True

    clock = Clock()
    model.learn(total_timesteps=warm + steps, callback=clock)
    assert clock.start is not None
    wall, cpu, n0 = clock.start
    n = model.num_timesteps - n0
    return n / (time.perf_counter() - wall), n / (time.process_time() - cpu)


def _env_rate(overrides: list[str], seconds: float) -> tuple[float, float]:
    """One car's env steps per wall-clock and per CPU second, random actions, no learning."""
    env = RaceEnv(load_spec(overrides), seed=0)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.0, 1.0, size=(256, *(env.action_space.shape or ()))).astype(np.float32)
    i = 0

    def step() -> None:
        nonlocal i
        _, _, terminated, truncated, _ = env.step(actions[i % 256])
        i += 1
        if terminated or truncated:
            env.reset()

    return _per_s(step, 1, seconds, warmup=20)


def run(seconds: float = 3.0, train_steps: int = 1024, extra: tuple[str, ...] = ()) -> dict[str, Any]:
    """Every measurement; the results ``racekit bench camera`` prints."""
    import numba
    import torch  # on call: torch loads for the training measurement only

    torch.set_num_threads(1)
    numba.set_num_threads(1)  # one core, the measure
    camera = [*PRESET, *extra]
    try:
        spec = load_spec(camera)
    except ConfigError as exc:
        raise ConfigError(f"racekit bench camera needs the racekit-deepracer plugin's options ({exc})") from None
    core = RaceVecEnv(spec, 1, seed=0).core
    core.reset()
    assert core._image is not None
    results: dict[str, Any] = {"overrides": camera, "frame": list(core.observation_space.shape or ())}
    render = core._image.fn
    ctx = core._subset_context(np.arange(1))
    results["render_frames_per_s_1"] = _per_s(lambda: render(ctx), 1, seconds)
    many = RaceVecEnv(spec, 16, seed=0).core
    many.reset()
    many_ctx = many._subset_context(np.arange(16))
    results["render_frames_per_s_16"] = _per_s(lambda: many._image.fn(many_ctx), 16, seconds)  # type: ignore[union-attr]
    results["env_steps_per_s_camera"] = _env_rate(camera, seconds)
    results["env_steps_per_s_lidar"] = _env_rate([*LIDAR, *extra], seconds)
    # Whole PPO iterations at the preset's epochs and minibatch: the learning cost per env step does not depend on
    # the rollout length, so a shorter rollout measures the same rate sooner.
    n_steps = max(train_steps // 2, spec.algo.params.batch_size)  # type: ignore[union-attr]
    ppo = load_spec([*camera, f"algo.n_steps={n_steps}"])
    results["train"] = {
        "algo": ppo.algo.type, "n_steps": n_steps, "batch_size": ppo.algo.params.batch_size,  # type: ignore[union-attr]
        "n_epochs": ppo.algo.params.n_epochs,  # type: ignore[union-attr]
    }  # fmt: skip
    results["train_steps_per_s"] = _train_rates(ppo, RaceVecEnv(ppo, 1, seed=0), train_steps)
    nature = load_spec([*NATURE, *extra, f"algo.n_steps={n_steps}"])
    results["train_nature"] = {"n_epochs": nature.algo.params.n_epochs}  # type: ignore[union-attr]
    results["train_steps_per_s_nature"] = _train_rates(nature, RaceVecEnv(nature, 1, seed=0), train_steps // 2)
    results["x_deepracer_real_time"] = results["train_steps_per_s"][1] / DEEPRACER_STEPS_PER_S
    results["load_average"] = list(os.getloadavg())
    results["cores"] = os.cpu_count()
    return results


def format_results(r: dict[str, Any]) -> str:
    """The table of :func:`run`."""
    t = r["train"]
    rows = [
        ("render, 1 car (frames/s)", r["render_frames_per_s_1"]),
        ("render, 16 cars in one call (frames/s)", r["render_frames_per_s_16"]),
        ("env steps/s, 1 car, camera (no learning)", r["env_steps_per_s_camera"]),
        ("env steps/s, 1 car, the preset's LiDAR (no learning)", r["env_steps_per_s_lidar"]),
        (f"training steps/s, 1 car, {t['algo']}, compact CNN, {t['n_epochs']} epochs", r["train_steps_per_s"]),
        (
            f"training steps/s, 1 car, {t['algo']}, NatureCNN, {r['train_nature']['n_epochs']} epochs",
            r["train_steps_per_s_nature"],
        ),
    ]
    lines = [
        f"camera {' x '.join(map(str, r['frame']))} ({' '.join(r['overrides'])}), torch and numba 1 thread",
        f"| {'measurement':<58} | {'per s':>9} | {'per CPU s':>9} | {'x 15 Hz':>8} |",
        f"|{'-' * 60}|{'-' * 11}|{'-' * 11}|{'-' * 10}|",
        *(
            f"| {label:<58} | {wall:>9.1f} | {cpu:>9.1f} | {cpu / DEEPRACER_STEPS_PER_S:>8.1f} |"
            for label, (wall, cpu) in rows
        ),
        f"one car trains at {r['x_deepracer_real_time']:.1f}x DeepRacer's real time (15 steps/s) per CPU second of "
        "one core; load average " + ", ".join(f"{v:.2f}" for v in r["load_average"]) + f" on {r['cores']} cores",
    ]
    return "\n".join(lines)


def main(args: list[str]) -> int:
    """``racekit bench camera [seconds=S] [train_steps=N] [out=FILE] [OVERRIDES...]`` (overrides: ``key=value``
    with a dot, e.g. ``observation.camera.channels=3`` or ``algo.n_epochs=3``)."""
    options: dict[str, str] = {}
    extra: list[str] = []
    for arg in args:
        key, sep, value = arg.partition("=")
        if sep and "." in key:
            extra.append(arg)
            continue
        if not sep or key not in ("seconds", "train_steps", "out"):
            raise ConfigError(
                f"racekit bench camera: unknown argument '{arg}'. Use seconds=, train_steps=, out= or a config "
                "override such as observation.camera.channels=3"
            )
        options[key] = value
    results = run(float(options.get("seconds", 3.0)), int(options.get("train_steps", 1024)), tuple(extra))
    print(format_results(results))
    if "out" in options:
        Path(options["out"]).write_text(json.dumps(results, indent=2))
    return 0
