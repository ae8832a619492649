"""RaceVecEnv: N cars as one stable-baselines3 VecEnv, stepped by the batched backend in one call."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvStepReturn

from racekit.core.spec import ExperimentSpec
from racekit.envs.core import RaceCore


class RaceVecEnv(VecEnv):
    """``n_envs`` cars stepped at once; finished episodes reset automatically, as SB3 expects.

    Args:
        spec: the validated experiment.
        n_envs: number of cars.
        seed: seed of start randomisation and sensor noise.
    """

    def __init__(self, spec: ExperimentSpec, n_envs: int, seed: int | None = None) -> None:
        self.core = RaceCore(spec, n=n_envs, seed=seed)
        super().__init__(n_envs, self.core.observation_space, self.core.action_space)
        self._actions: np.ndarray | None = None
        self._obs: np.ndarray | None = None

    def set_stage(
        self, fraction: float, increment: float = 0.0, final_fraction: float = 1.0, random_start: Any = None
    ) -> None:
        self.core.set_stage(fraction, increment, final_fraction, random_start)

    def reset(self) -> np.ndarray:
        seed = self._seeds[0] if self._seeds and self._seeds[0] is not None else None
        self._reset_seeds()
        self._obs = self.core.reset(seed=seed)
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return self._obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        """Step every car; a NaN or infinite action raises :class:`~racekit.core.errors.ActionError` naming the car,
        before any car moves (:meth:`RaceCore.step`: one check of the whole batch)."""
        assert self._actions is not None
        result = self.core.step(self._actions)
        done = result.terminated | result.truncated
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        obs = result.obs
        if done.any():
            idx = np.flatnonzero(done)
            tracks = result.track if result.track is not None else self.core.track_index
            names = self.core.track_names
            for i in idx:
                k = int(tracks[i])
                infos[i] = {
                    "terminal_observation": obs[i].copy(),
                    "TimeLimit.truncated": bool(result.truncated[i]),
                    "termination": result.reason[i],
                    "completion": float(result.completion[i]),
                    "track": names[k],  # the episode's track (the car draws its next one at the reset below)
                    "track_index": k,
                }
                if not np.isnan(result.lap_time[i]):
                    infos[i]["lap_time"] = float(result.lap_time[i])
            obs = self.core.reset(idx)
        self._obs = obs
        return obs, result.reward.astype(np.float32), done, infos

    def close(self) -> None:
        pass

    # The batch is one simulator, not N sub-envs: attribute access reads the shared core.
    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return [getattr(self.core, attr_name)] * len(self._indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        setattr(self.core, attr_name, value)

    def env_method(self, method_name: str, *args: Any, indices: Any = None, **kwargs: Any) -> list[Any]:
        return [getattr(self.core, method_name)(*args, **kwargs) for _ in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False] * len(self._indices(indices))

    def _indices(self, indices: int | Iterable[int] | None) -> Sequence[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return list(indices)
