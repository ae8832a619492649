"""RaceEnv: one car as a gymnasium environment."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from racekit.core.config import load_spec
from racekit.core.errors import ConfigError
from racekit.core.spec import ExperimentSpec
from racekit.envs.core import RaceCore
from racekit.tracks import Track


class RaceEnv(gym.Env[np.ndarray, np.ndarray]):
    """A car racing on a track, composed from racekit's config groups.

    ## Description
    One car (a batch of one of :class:`~racekit.envs.core.RaceCore`) on the configured track, simulated by the
    configured backend (the built-in 2D dynamic single-track model by default). The episode's task is to drive a
    share of a lap (the curriculum's fraction) as fast as the reward makes worthwhile.

    ## Action Space
    Set by the ``action`` group. ``throttle_steer_rate`` (the thesis): ``Box(-1, 1, (2,))``, throttle (negative =
    brake) and steering rate (x ``steer_rate_per_step`` per step). ``throttle_steer``: throttle and steering angle.

    ## Observation Space
    A ``Box`` concatenating the ``observation`` group's components in config order; ``racekit list observation``
    shows them. The thesis's: heading error, elevation angle, speed, electrics (RPM, gear, throttle, brake,
    steering, wheel speed), 31 LiDAR rays over 270 degrees, speed along the centre line.
    A camera (``observation=deepracer_camera``) is the whole observation: a ``uint8`` ``Box`` of shape
    ``(channels * stack, height, width)`` (``docs/camera.md``).

    ## Rewards
    The weighted sum of the ``reward`` group's terms plus the penalty of the termination that ended the episode.

    ## Starting State
    Training: anywhere on the centre line with lateral and heading offsets (``curriculum.random_start``).
    :meth:`set_stage` with ``random_start=None``: at the start line, centred, heading along the track.

    ## Episode End
    The ``termination`` group: off road, wrong way, damage (terminated, failure), the lap fraction driven
    (terminated, success), out of time (truncated).

    ## Arguments
    - ``spec``: a validated :class:`~racekit.core.spec.ExperimentSpec`; or
    - ``overrides``: Hydra overrides, composed from the same config groups as ``racekit train``
      (``gymnasium.make("racekit/Race-v0", overrides=["track=oval"])``).
    - ``seed``: seed for start randomisation and sensor noise (also settable through ``reset(seed=...)``).
    - ``render_mode``: None, or ``"rgb_array"``: :meth:`render` returns a top-down ``(H, W, 3)`` uint8 image of the
      whole track with the car, its trail coloured by speed, and the time, speed and lap share
      (:class:`racekit.envs.render.Renderer`).
    - ``render_size``: the image's longer side, pixels (default 480).
    - ``track``: a prebuilt track of ``spec`` (saves rebuilding it, e.g. for an evaluation); default: built from
      the spec.

    ## Version History
    - v0: first version.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 5}  # noqa: RUF012  # gymnasium: a plain attribute

    def __init__(
        self,
        spec: ExperimentSpec | None = None,
        overrides: list[str] | None = None,
        seed: int | None = None,
        render_mode: str | None = None,
        render_size: int = 480,
        track: Track | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"render_mode: {render_mode!r} is not supported; use None or 'rgb_array'")
        if spec is None:
            spec = load_spec(overrides or [])
        self.experiment = spec
        self.core = RaceCore(spec, n=1, seed=seed if seed is not None else spec.seed, track=track)
        self.observation_space = self.core.observation_space
        self.action_space = self.core.action_space
        self.render_mode = render_mode
        self.render_size = render_size
        self.metadata = {**self.metadata, "render_fps": spec.env.action_hz}  # frames come one per action
        self._renderer: Any = None
        self._render_track = 0  # the track of the set the renderer draws

    @property
    def track(self) -> Any:
        return self.core.track

    def set_stage(
        self, fraction: float, increment: float = 0.0, final_fraction: float = 1.0, random_start: Any = None
    ) -> None:
        """See :meth:`RaceCore.set_stage`; takes effect at the next reset."""
        self.core.set_stage(fraction, increment, final_fraction, random_start)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        obs = self.core.reset(seed=seed)
        if self._renderer is not None:
            self._renderer.clear()
        return obs[0], self._info()

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """A top-down image of the track and the car (``render_mode="rgb_array"``); None without a render mode."""
        if self.render_mode is None:
            return None
        k = int(self.core.track_index[0])
        if self._renderer is None or self._render_track != k:
            # matplotlib and Pillow only when frames are asked for: an env that is never rendered starts without them.
            from racekit.envs.render import Renderer

            vehicle = self.experiment.vehicle
            # The car's track where it lies in the set's plane (one track: the track itself).
            self._renderer = Renderer(
                self.core.atlas.members[k], vehicle.length_m, vehicle.width_m, size=self.render_size,
                max_speed_mps=min(float(vehicle.gearing_top_speed_mps), 60.0),
            )  # fmt: skip
            self._render_track = k
        snap = self.core.snap
        assert snap is not None
        elapsed, speed = float(self.core.elapsed[0]), float(snap.speed[0])
        share = float(snap.distance[0] / self.core.atlas.lengths[self.core.track_index[0]])
        text = f"t {elapsed:6.1f} s   {speed * 3.6:5.1f} km/h   lap {share:6.1%}"
        return self._renderer.frame(float(snap.x[0]), float(snap.y[0]), float(snap.yaw[0]), speed, text)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One action period. Raises :class:`~racekit.core.errors.ActionError` (car 0) for a NaN or infinite
        action, before the car moves (:meth:`RaceCore.step`)."""
        result = self.core.step(np.asarray(action)[None])
        info = self._info()
        if result.reason[0]:
            info["termination"] = result.reason[0]
        lap_time = float(result.lap_time[0])
        if lap_time == lap_time:  # not NaN (np.isnan costs more than the rest of this method)
            info["lap_time"] = lap_time
        return result.obs[0], float(result.reward[0]), bool(result.terminated[0]), bool(result.truncated[0]), info

    def _info(self) -> dict[str, Any]:
        """Where the car is: arc position ``s``, ``distance`` driven and lap ``completion``, ``elapsed`` seconds, and
        the ``track`` it drives (its name in ``track_set.tracks``, the track's type for a one-track run) with its
        ``track_index`` in the set. Everything else (pose, speed, electrics) is in ``env.unwrapped.core``."""
        core = self.core
        snap = core.snap
        assert snap is not None
        s, distance, k = snap.s[0], snap.distance[0], int(core.track_index[0])
        return {
            "s": float(s),
            "distance": float(distance),
            "completion": float(distance / core.atlas.lengths[k]),
            "elapsed": float(core.elapsed[0]),
            "track": core.track_names[k],
            "track_index": k,
        }
