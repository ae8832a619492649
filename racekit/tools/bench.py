"""``racekit bench``: simulator and training throughput, each beside a reference measured in the same run.

The machines racekit runs on are shared and noisy, so every figure comes with a ratio to a reference timed in the
same process, minutes apart at most:

- env steps/s of the full step (dynamics at a 10 ms internal step, 31-ray LiDAR, the thesis's observation,
  reward and terminations) for one env (``RaceEnv``) and summed over N = 16 and 256 cars (one batched call each);
  the same with 1,080 rays; and a reference step written the way the thesis's appendix does it (a shapely
  ``LineString`` intersection per ray against the edge rings, ``LinearRing.project`` for progress,
  ``Polygon.contains`` for the off-road check) on the same track and the same dynamics;
- training: the thesis's SAC preset against stable-baselines3's SAC on a do-nothing env with the same spaces, and
  PPO with 64 cars (``algo=ppo_batched``) end to end;
- a mixed batch: 256 cars on a set of 16 shipped circuits (each car on its own, :class:`~racekit.tracks.atlas
  .TrackAtlas`) against 256 cars on one of them, per car-step, the two timed in alternating rounds
  (:func:`mixed_bench`; ``racekit bench mixed`` runs it alone).

``racekit bench cold_start``: the start-up of fresh processes (the env alone, ``racekit list``) beside
``python -c pass`` timed in the same rounds (:func:`cold_start`).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from racekit.core.config import load_spec
from racekit.core.errors import ConfigError
from racekit.core.spec import ExperimentSpec
from racekit.envs import RaceCore, RaceEnv, RaceVecEnv
from racekit.run.evaluate_args import parse_bool
from racekit.tools.arguments import positive, writable_file
from racekit.tools.camera_bench import main as camera_main
from racekit.tools.learning_bench import main as learning_main
from racekit.tracks.angles import wrap_angle


def _rate(step: Callable[[], Any], steps_per_call: int, seconds: float, warmup: int = 20) -> float:
    """Calls ``step`` for about ``seconds`` (after ``warmup`` calls) and returns steps per second."""
    for _ in range(warmup):
        step()
    calls, start = 0, time.perf_counter()
    while True:
        for _ in range(10):
            step()
        calls += 10
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return calls * steps_per_call / elapsed


def env_step(spec: ExperimentSpec, seed: int = 0) -> Callable[[], Any]:
    """One ``RaceEnv`` stepping random thesis actions, resetting at each episode's end (benchmarks/ab_step.py too)."""
    env = RaceEnv(spec, seed=seed)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-0.2, 1.0, size=(512, 2)).astype(np.float32)
    actions[:, 1] *= 0.2
    i = 0

    def step() -> None:
        nonlocal i
        _, _, terminated, truncated, _ = env.step(actions[i % 512])
        i += 1
        if terminated or truncated:
            env.reset()

    return step


def batch_step(spec: ExperimentSpec, n: int, seed: int = 0) -> Callable[[], Any]:
    """``n`` cars of one ``RaceCore`` stepping random thesis actions, resetting the cars whose episode ended."""
    core = RaceCore(spec, n=n, seed=seed)
    core.reset()
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-0.2, 1.0, size=(64, n, 2))
    actions[..., 1] *= 0.2
    i = 0

    def step() -> None:
        nonlocal i
        result = core.step(actions[i % 64])
        i += 1
        done = result.terminated | result.truncated
        if done.any():
            core.reset(np.flatnonzero(done))

    return step


def _reference_step(spec: ExperimentSpec, seed: int = 0) -> Callable[[], Any]:
    """One env step the way the thesis's appendix A.1 computes it, on racekit's dynamics."""
    from shapely.geometry import LinearRing, LineString, Point, Polygon

    core = RaceCore(spec, n=1, seed=seed)
    core.reset()
    track = core.track
    spine = LinearRing(track.centre)
    l_edge, r_edge = LinearRing(track.left_edge), LinearRing(track.right_edge)
    polygon = Polygon(track.polygon.exterior, [i for i in track.polygon.interiors])
    lidar = spec.observation["lidar"].params
    half = math.radians(lidar.fov_deg) / 2
    ray_angles = np.linspace(-half, half, lidar.rays)
    rng = np.random.default_rng(seed)
    state = {"last_proj": 0.0}

    def ray_distance(point: Point, angle: float) -> float:
        end = Point(point.x + lidar.range_m * np.cos(angle), point.y + lidar.range_m * np.sin(angle))
        ray = LineString([point, end])
        closest = lidar.range_m
        for ring in (l_edge, r_edge):
            hit = ring.intersection(ray)
            if not hit.is_empty:
                nearest = min(hit.geoms, key=point.distance) if hit.geom_type == "MultiPoint" else hit
                closest = min(closest, point.distance(nearest))
        return closest

    def step() -> None:
        controls, _ = core.action_map.controls(rng.uniform(-0.2, 1.0, size=(1, 2)) * [1.0, 0.2])
        core.backend.advance(controls, core.dt)
        st = core.backend.state
        pos = Point(float(st.x[0]), float(st.y[0]))
        lidar_values = [ray_distance(pos, float(st.yaw[0]) + a) for a in ray_angles]
        # As _get_obs does: the relative angle projects once (_get_spine_angle), the spine speed again
        # (_get_spine_dist).
        at = spine.project(pos)
        fwd = spine.interpolate((at + 1) % spine.length)
        bwd = spine.interpolate((at - 1) % spine.length)
        spine_angle = math.atan2(fwd.y - bwd.y, fwd.x - bwd.x)
        rel_angle = wrap_angle(float(st.yaw[0]) - spine_angle)
        proj = spine.project(pos)
        dist = proj - state["last_proj"]
        state["last_proj"] = proj
        spine_speed = dist / core.dt
        speed_reward = 0.05 * np.sign(spine_speed) * spine_speed**2
        off = not polygon.contains(pos)
        _ = (lidar_values, rel_angle, speed_reward)
        if off or spine_speed < -5:
            core.reset()
            state["last_proj"] = spine.project(Point(float(core.backend.state.x[0]), float(core.backend.state.y[0])))

    return step


class _NullEnv:
    """A do-nothing env with given spaces (the SB3 baseline: the simulator costs nothing)."""

    def __new__(cls, observation_space: Any, action_space: Any) -> Any:
        import gymnasium as gym

        class Null(gym.Env):  # type: ignore[type-arg]
            def __init__(self) -> None:
                self.observation_space, self.action_space = observation_space, action_space
                self._obs = np.zeros(observation_space.shape, dtype=np.float32)
                self._t = 0

            def reset(self, *, seed: int | None = None, options: Any = None) -> tuple[np.ndarray, dict[str, Any]]:
                super().reset(seed=seed)
                self._t = 0
                return self._obs, {}

            def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
                self._t += 1
                return self._obs, 0.0, False, self._t >= 200, {}

        return Null()


def _train_rate(spec: ExperimentSpec, env: Any, steps: int) -> float:
    """Env steps/s of SB3 learning ``steps`` steps after its learning_starts (the steady state)."""
    # Imported on call: torch and SB3 load for the training measurement only (the simulator's, and the helpers
    # benchmarks/ab_step.py borrows, run without them).
    from stable_baselines3.common.callbacks import BaseCallback

    from racekit.components.algos import ALGOS
    from racekit.run.runner import make_model

    entry = ALGOS.get(spec.algo.type).factory(spec.algo.params)
    model = make_model(spec, entry, env, total_steps=10 * steps)
    warm = int(getattr(spec.algo.params, "learning_starts", 0)) + env.num_envs * 4

    class Clock(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.t0: float | None = None
            self.n0 = 0

        def _on_step(self) -> bool:
            if self.t0 is None and self.num_timesteps >= warm:
                self.t0, self.n0 = time.perf_counter(), self.num_timesteps
            return True

    clock = Clock()
    model.learn(total_timesteps=warm + steps, callback=clock)
    assert clock.t0 is not None
    return (model.num_timesteps - clock.n0) / (time.perf_counter() - clock.t0)


#: The mixed batch's circuits: 16 shipped TUM circuits of 2.3-5.8 km (the first is the one-track reference).
MIXED_TRACKS = (
    "spielberg", "budapest", "catalunya", "hockenheim", "melbourne", "mexicocity", "montreal", "monaco",
    "nuerburgring", "saopaulo", "sepang", "shanghai", "sochi", "yasmarina", "austin", "zandvoort",
)  # fmt: skip


def mixed_bench(
    seconds: float, n: int = 256, rounds: int = 3, tracks: tuple[str, ...] = MIXED_TRACKS
) -> dict[str, Any]:
    """Per car-step cost of ``n`` cars on the set ``tracks`` (each car drawing its track at each episode start)
    against ``n`` cars on ``tracks[0]`` alone, the thesis's step: the two alternate for ``rounds`` rounds of
    ``seconds / rounds`` each and keep their best rate, so a busy spell on a shared machine hits both alike.
    The thesis's starts lie on the centre line (no lap-time solve for a plan)."""
    base = ["experiment=thesis"]
    steps = {
        "one_track": batch_step(load_spec([f"track={tracks[0]}", *base]), n),
        "mixed": batch_step(load_spec([f"track=[{','.join(tracks)}]", *base]), n),
    }
    best = dict.fromkeys(steps, 0.0)
    for _ in range(rounds):
        for key, step in steps.items():
            best[key] = max(best[key], _rate(step, n, seconds / rounds, warmup=5))
    one, mixed = best["one_track"], best["mixed"]
    return {
        "tracks": list(tracks),
        "cars": n,
        "one_track_steps_per_s": one,
        "mixed_steps_per_s": mixed,
        "one_track_us_per_car_step": 1e6 / one,
        "mixed_us_per_car_step": 1e6 / mixed,
        "per_car_step_ratio": one / mixed,
    }


def format_mixed(m: dict[str, Any]) -> list[str]:
    """The mixed-batch rows of :func:`format_results`."""
    label = f"{m['cars']} cars on {len(m['tracks'])} circuits (a track set)"
    alone = f"{m['cars']} cars on {m['tracks'][0]} alone (same run)"
    return [
        "",
        f"| {'mixed batch, 31 rays, per car-step':<62} | {'us':>10} | {'x one track':>11} |",
        f"|{'-' * 64}|{'-' * 12}|{'-' * 13}|",
        f"| {alone:<62} | {m['one_track_us_per_car_step']:>10.2f} | {'1.00':>11} |",
        f"| {label:<62} | {m['mixed_us_per_car_step']:>10.2f} | {m['per_car_step_ratio']:>11.2f} |",
    ]


def run(track: str = "spielberg", seconds: float = 3.0, train_steps: int = 1500, quick: bool = False) -> dict[str, Any]:
    """Run every measurement; return the results (also what ``racekit bench`` prints)."""
    # Imported on call, as in _train_rate: torch and SB3 only when the measurements run.
    import torch
    from stable_baselines3.common.vec_env import DummyVecEnv

    torch.set_num_threads(1)
    base = [f"track={track}", "experiment=thesis"]
    spec = load_spec(base)
    many = load_spec([*base, "observation.lidar.rays=1080"])
    results: dict[str, Any] = {"track": track, "vehicle": spec.vehicle.name, "action_hz": spec.env.action_hz}
    env: dict[str, float] = {}
    env["reference_1"] = _rate(_reference_step(spec), 1, seconds, warmup=5)
    env["racekit_1"] = _rate(env_step(spec), 1, seconds)
    env["racekit_16"] = _rate(batch_step(spec, 16), 16, seconds)
    env["racekit_256"] = _rate(batch_step(spec, 256), 256, seconds)
    env["racekit_1_1080rays"] = _rate(env_step(many), 1, seconds)
    env["racekit_256_1080rays"] = _rate(batch_step(many, 256), 256, seconds)
    results["env_steps_per_s"] = env
    results["ratio_to_reference"] = {k: v / env["reference_1"] for k, v in env.items() if k != "reference_1"}
    results["pybullet"] = pybullet_bench(track, seconds)
    results["mixed_tracks"] = mixed_bench(2.0 * seconds)
    if not quick:
        train: dict[str, float] = {}
        vec = RaceVecEnv(spec, 1, seed=0)
        null = DummyVecEnv([lambda: _NullEnv(vec.observation_space, vec.action_space)])
        train["sb3_sac_null_env"] = _train_rate(spec, null, train_steps)
        train["racekit_sac_thesis"] = _train_rate(spec, vec, train_steps)
        ppo = load_spec([*base, "algo=ppo_batched", "n_envs=64"])
        ppo_steps = 64 * ppo.algo.params.n_steps * 4
        train["racekit_ppo_64_envs"] = _train_rate(ppo, RaceVecEnv(ppo, 64, seed=0), ppo_steps)
        ppo_null = DummyVecEnv([lambda: _NullEnv(vec.observation_space, vec.action_space)] * 64)
        train["sb3_ppo_64_null_envs"] = _train_rate(ppo, ppo_null, ppo_steps)
        results["train_steps_per_s"] = train
        results["sac_vs_null"] = train["racekit_sac_thesis"] / train["sb3_sac_null_env"]
        results["ppo_vs_null"] = train["racekit_ppo_64_envs"] / train["sb3_ppo_64_null_envs"]
    return results


def pybullet_bench(track: str, seconds: float) -> dict[str, float]:
    """The pybullet backend beside the built-in one, same run: one env (``RaceEnv``), 31 rays, the thesis's
    observation and reward at its 5 Hz actions; and its cold start, building the env from a loaded spec to the
    first step (pybullet's import, the client, the URDF, the ground)."""
    base = [f"track={track}", "experiment=thesis"]
    start = time.perf_counter()
    spec = load_spec([*base, "backend=pybullet"])
    env = RaceEnv(spec, seed=0)
    env.reset(seed=0)
    env.step(env.action_space.sample())
    cold = time.perf_counter() - start
    del env
    return {
        "cold_start_s": cold,
        "pybullet_1": _rate(env_step(spec), 1, seconds),
        "simple2d_1": _rate(env_step(load_spec(base)), 1, seconds),
    }


def format_pybullet(r: dict[str, Any]) -> list[str]:
    """The pybullet rows of :func:`format_results`."""
    if "pybullet" not in r:
        return []
    b = r["pybullet"]
    label = f"pybullet, 1 env, 31 rays ({b['cold_start_s']:.2f} s cold start)"
    return [
        "",
        f"| {'backend=pybullet (20 ms physics)':<62} | {'steps/s':>10} | {'x simple2d':>11} |",
        f"|{'-' * 64}|{'-' * 12}|{'-' * 13}|",
        f"| {'simple2d, 1 env, 31 rays (same run)':<62} | {b['simple2d_1']:>10,.0f} | {'1.00':>11} |",
        f"| {label:<62} | {b['pybullet_1']:>10,.0f} | {b['pybullet_1'] / b['simple2d_1']:>11.2f} |",
    ]


def format_results(r: dict[str, Any]) -> str:
    env, ratio = r["env_steps_per_s"], r["ratio_to_reference"]
    names = {
        "reference_1": "reference (thesis appendix: shapely per ray), 1 env, 31 rays",
        "racekit_1": "racekit, 1 env, 31 rays",
        "racekit_16": "racekit, 16 envs summed, 31 rays",
        "racekit_256": "racekit, 256 envs summed, 31 rays",
        "racekit_1_1080rays": "racekit, 1 env, 1080 rays",
        "racekit_256_1080rays": "racekit, 256 envs summed, 1080 rays",
    }
    lines = [
        f"racekit bench: {r['track']}, {r['vehicle']}, {r['action_hz']:g} Hz actions, 10 ms physics, thesis obs/reward",
        "",
        f"| {'full env step':<62} | {'steps/s':>10} | {'x reference':>11} |",
        f"|{'-' * 64}|{'-' * 12}|{'-' * 13}|",
    ]
    for key, label in names.items():
        x = "1.0" if key == "reference_1" else f"{ratio[key]:.1f}"
        lines.append(f"| {label:<62} | {env[key]:>10,.0f} | {x:>11} |")
    lines += format_pybullet(r)
    if "mixed_tracks" in r:
        lines += format_mixed(r["mixed_tracks"])
    if "train_steps_per_s" in r:
        t = r["train_steps_per_s"]
        lines += [
            "",
            f"| {'training, end to end':<62} | {'steps/s':>10} | {'x null env':>11} |",
            f"|{'-' * 64}|{'-' * 12}|{'-' * 13}|",
            f"| {'SB3 SAC on a do-nothing env, same spaces':<62} | {t['sb3_sac_null_env']:>10,.0f} | {'1.00':>11} |",
            f"| {'racekit SAC, thesis preset':<62} | {t['racekit_sac_thesis']:>10,.0f} | {r['sac_vs_null']:>11.2f} |",
            f"| {'SB3 PPO on 64 do-nothing envs (algo=ppo_batched)':<62} | {t['sb3_ppo_64_null_envs']:>10,.0f} | "
            f"{'1.00':>11} |",
            f"| {'racekit PPO, 64 cars (algo=ppo_batched)':<62} | {t['racekit_ppo_64_envs']:>10,.0f} | "
            f"{r['ppo_vs_null']:>11.2f} |",
        ]
    return "\n".join(lines)


# --------------------------------------------------------------------------------------------------------------
# bench cold_start: what a fresh process pays before it can step the env, or list the options.
# --------------------------------------------------------------------------------------------------------------

_ENV_MAKE = (
    "import json, sys, gymnasium, racekit\n"
    "gymnasium.make('racekit/Race-v0')\n"
    "print(json.dumps(sorted(m for m in ('torch', 'stable_baselines3') if m in sys.modules)))"
)


def _fresh(argv: list[str]) -> tuple[float, str]:
    """Wall seconds of one fresh ``python`` process running ``argv`` to its end, and its stdout."""
    start = time.perf_counter()
    done = subprocess.run([sys.executable, *argv], capture_output=True, text=True, check=False)
    elapsed = time.perf_counter() - start
    if done.returncode != 0:
        raise RuntimeError(f"bench cold_start: {' '.join(argv)} failed:\n{done.stderr[-2000:]}")
    return elapsed, done.stdout


def cold_start(repeats: int = 3, warmup: bool = True) -> dict[str, Any]:
    """Start-up of fresh processes, best of ``repeats`` each, beside ``python -c pass`` timed in the same rounds.

    ``env_make``: ``import gymnasium, racekit; gymnasium.make("racekit/Race-v0")`` (it also reports whether torch or
    SB3 got loaded, which it must not); ``list``: ``racekit list``; ``sb3_import``: ``import stable_baselines3``, the
    cost the env no longer pays, for scale. One untimed round first (``warmup``) fills the OS file cache and
    numba's cache.
    """
    items = {
        "reference": ["-c", "pass"],
        "env_make": ["-c", _ENV_MAKE],
        "list": ["-m", "racekit.tools.cli", "list"],
        "sb3_import": ["-c", "import stable_baselines3"],
    }
    best = {name: math.inf for name in items}
    heavy = ""
    first = 0 if warmup else 1
    for round_ in range(first, repeats + 1):
        for name, argv in items.items():  # interleaved, so a busy spell on a shared machine hits every item alike
            elapsed, out = _fresh(argv)
            if name == "env_make":
                heavy = out.strip().splitlines()[-1]
            if round_ > 0:
                best[name] = min(best[name], elapsed)
    ref = best["reference"]
    return {
        "seconds": best,
        "ratio_to_reference": {name: t / ref for name, t in best.items() if name != "reference"},
        "env_make_loads": json.loads(heavy),
        "repeats": repeats,
    }


def format_cold_start(r: dict[str, Any]) -> str:
    """The table of :func:`cold_start`."""
    t, x = r["seconds"], r["ratio_to_reference"]
    loads = ", ".join(r["env_make_loads"]) or "neither torch nor SB3"
    rows = [
        ("import racekit + gymnasium.make (fresh process)", "env_make"),
        ("racekit list", "list"),
        ("import stable_baselines3 (for scale: what the env skips)", "sb3_import"),
    ]
    lines = [
        f"cold start, best of {r['repeats']} fresh processes; reference: python -c pass, {t['reference']:.3f} s",
        f"| {'start-up':<58} | {'seconds':>8} | {'x reference':>11} |",
        f"|{'-' * 60}|{'-' * 10}|{'-' * 13}|",
        *(f"| {label:<58} | {t[key]:>8.2f} | {x[key]:>11.1f} |" for label, key in rows),
        f"gymnasium.make loaded: {loads}",
    ]
    return "\n".join(lines)


def main(args: list[str]) -> int:
    """``racekit bench [track=NAME] [seconds=S] [quick=true] [out=FILE]``; ``racekit bench cold_start [repeats=N]``;
    ``racekit bench mixed [seconds=S] [cars=N]`` (:func:`mixed_bench`);
    ``racekit bench learning ...`` (:mod:`racekit.tools.learning_bench`); ``racekit bench camera ...``
    (:mod:`racekit.tools.camera_bench`)."""
    if args[:1] == ["cold_start"]:
        return _cold_start_main(args[1:])
    if args[:1] == ["learning"]:
        return learning_main(args[1:])
    if args[:1] == ["camera"]:
        return camera_main(args[1:])
    if args[:1] == ["mixed"]:
        return _mixed_main(args[1:])
    options: dict[str, str] = {}
    for arg in args:
        key, sep, value = arg.partition("=")
        if not sep or key not in ("track", "seconds", "quick", "out", "train_steps"):
            raise ConfigError(
                f"racekit bench: unknown argument '{arg}'. Use track=, seconds=, train_steps=, quick=, out="
            )
        options[key] = value
    # Every argument checked before the benchmark's minutes start (quick=maybe used to run the whole of it).
    seconds = positive("seconds", options.get("seconds", "3.0"), float)
    train_steps = int(positive("train_steps", options.get("train_steps", "1500"), int))
    quick = parse_bool("quick", options.get("quick", "false"))
    out = writable_file("out", options["out"]) if "out" in options else None
    results = run(track=options.get("track", "spielberg"), seconds=seconds, train_steps=train_steps, quick=quick)
    print(format_results(results))
    if out is not None:
        out.write_text(json.dumps(results, indent=2))
    return 0


def _mixed_main(args: list[str]) -> int:
    """``racekit bench mixed [seconds=S] [cars=N] [out=FILE]``: the mixed batch alone (:func:`mixed_bench`)."""
    options = dict(a.partition("=")[::2] for a in args)
    unknown = [a for a in args if a.partition("=")[0] not in ("seconds", "cars", "out") or "=" not in a]
    if unknown:
        raise ConfigError(f"racekit bench mixed: unknown argument '{unknown[0]}'. Use seconds=S, cars=N, out=FILE")
    try:
        seconds, cars = float(options.get("seconds", "6")), int(options.get("cars", "256"))
    except ValueError:
        raise ConfigError("racekit bench mixed: seconds= takes a number and cars= a whole number") from None
    out = writable_file("out", options["out"]) if "out" in options else None
    result = mixed_bench(seconds, n=cars)
    print("\n".join(format_mixed(result)[1:]))
    if out is not None:
        out.write_text(json.dumps(result, indent=2))
    return 0


def _cold_start_main(args: list[str]) -> int:
    """``racekit bench cold_start [repeats=N] [out=FILE]``."""
    options = dict(a.partition("=")[::2] for a in args)
    unknown = [a for a in args if a.partition("=")[0] not in ("repeats", "out") or "=" not in a]
    if unknown:
        raise ConfigError(f"racekit bench cold_start: unknown argument '{unknown[0]}'. Use repeats=N, out=FILE")
    try:
        repeats = int(options.get("repeats", "3"))
    except ValueError:
        raise ConfigError(f"repeats={options['repeats']}: not a whole number") from None
    if repeats < 1:
        raise ConfigError(f"repeats={repeats}: must be >= 1")
    out = writable_file("out", options["out"]) if "out" in options else None
    results = cold_start(repeats)
    print(format_cold_start(results))
    if out is not None:
        out.write_text(json.dumps(results, indent=2))
    return 0
