"""A replay buffer that mixes demonstrations into every batch (RLPD's symmetric sampling, Ball et al., ICML 2023).

A share of each minibatch is drawn from a fixed buffer of demonstrations, the rest from the agent's own replay
buffer, so the critic sees how a lap near the limit is driven from the first gradient step on while the agent's
own data grows around it. With ``algo.n_step > 1`` the agent's own rows carry n-step targets
(:class:`NStepDemoReplayBuffer`); the demonstrations stay one-step transitions, bootstrapped with one gamma.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.buffers import NStepReplayBuffer, ReplayBuffer
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from stable_baselines3.common.vec_env import VecNormalize

from racekit.run.demo_hook import Demonstrations


class DemoReplayBuffer(ReplayBuffer):
    """SB3's replay buffer with ``share`` of every sampled batch taken from ``demonstrations``.

    Args:
        args, kwargs: as :class:`stable_baselines3.common.buffers.ReplayBuffer`.
        demonstrations: the fixed transitions.
        share: the share of each batch drawn from them (RLPD: 0.5).
    """

    def __init__(self, *args: Any, demonstrations: Demonstrations | None = None, share: float = 0.5, **kwargs: Any):
        super().__init__(*args, **kwargs)
        self.demonstrations = demonstrations
        self.share = share

    def sample(self, batch_size: int, env: VecNormalize | None = None) -> ReplayBufferSamples:
        return _mixed(self, super().sample, batch_size, env)


class NStepDemoReplayBuffer(NStepReplayBuffer):
    """:class:`DemoReplayBuffer` over SB3's n-step buffer: the agent's rows with n-step returns, the
    demonstrations' one-step rows with the discount ``gamma``.

    Args:
        args, kwargs: as :class:`stable_baselines3.common.buffers.NStepReplayBuffer` (``n_steps``, ``gamma``).
        demonstrations: the fixed transitions.
        share: the share of each batch drawn from them.
    """

    def __init__(self, *args: Any, demonstrations: Demonstrations | None = None, share: float = 0.5, **kwargs: Any):
        super().__init__(*args, **kwargs)
        self.demonstrations = demonstrations
        self.share = share

    def sample(self, batch_size: int, env: VecNormalize | None = None) -> ReplayBufferSamples:
        return _mixed(self, super().sample, batch_size, env, one_step_discount=self.gamma)


def _mixed(
    buffer: DemoReplayBuffer | NStepDemoReplayBuffer,
    sample_online: Callable[[int, VecNormalize | None], ReplayBufferSamples],
    batch_size: int,
    env: VecNormalize | None,
    one_step_discount: float | None = None,
) -> ReplayBufferSamples:
    """``buffer.share`` of a batch from the demonstrations, the rest from ``sample_online``."""
    demo = buffer.demonstrations
    n_demo = round(batch_size * buffer.share) if demo is not None and len(demo) else 0
    online = sample_online(batch_size - n_demo, env)
    if demo is None or n_demo == 0:
        return online
    idx = np.random.randint(0, len(demo), size=n_demo)  # SB3's own sampling draws from numpy's global stream
    theirs: dict[str, np.ndarray] = {
        "observations": np.asarray(buffer._normalize_obs(demo.observations[idx], env)),
        "actions": demo.actions[idx],
        "next_observations": np.asarray(buffer._normalize_obs(demo.next_observations[idx], env)),
        "dones": demo.dones[idx].reshape(-1, 1).astype(np.float32),
        "rewards": buffer._normalize_reward(demo.rewards[idx].reshape(-1, 1).astype(np.float32), env),
    }
    mixed = {key: torch.cat([getattr(online, key), buffer.to_torch(value)]) for key, value in theirs.items()}
    if online.discounts is not None:
        assert one_step_discount is not None
        ones = buffer.to_torch(np.full((n_demo, 1), one_step_discount, dtype=np.float32))
        mixed["discounts"] = torch.cat([online.discounts, ones])
    return ReplayBufferSamples(**mixed)
