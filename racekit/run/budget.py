"""Train exactly a stage's env steps: SB3's ``learn`` collects whole rollouts, so it overshoots a budget.

PPO collects ``n_steps x n_envs`` steps per rollout and ``learn(total_timesteps=T)`` finishes the rollout that
crosses ``T``: a DeepRacer preset with ``budget.steps=3000`` trained up to 21,248 steps. Off-policy algorithms
collect ``train_freq`` steps between updates and overshoot the same way when ``train_freq`` is more than one step.
:func:`learn_exactly` splits the stage into the whole rollouts that fit and one shortened last rollout, so the stage
trains ``steps`` env steps (rounded up to a multiple of ``n_envs``: every car steps together), and the last rollout
is trained on like the others.
"""

from __future__ import annotations

import math
from typing import Any

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.type_aliases import TrainFreq, TrainFrequencyUnit


def _rollout_buffer(model: OnPolicyAlgorithm, n_steps: int) -> Any:
    """A rollout buffer like the model's, ``n_steps`` long."""
    old = model.rollout_buffer
    return type(old)(
        n_steps, model.observation_space, model.action_space, device=model.device, gamma=model.gamma,
        gae_lambda=model.gae_lambda, n_envs=model.n_envs,
    )  # fmt: skip


def learn_exactly(model: BaseAlgorithm, steps: int, **learn_kwargs: Any) -> None:
    """``model.learn`` for exactly ``steps`` env steps (``reset_num_timesteps=False`` is expected in the kwargs).

    Args:
        model: the SB3 model.
        steps: env steps to train (all cars together).
        learn_kwargs: passed to every ``learn`` call (callback, reset_num_timesteps, progress_bar).
    """
    n_envs = model.n_envs
    per_env = math.ceil(steps / n_envs)
    if isinstance(model, OnPolicyAlgorithm):
        chunk = model.n_steps
        whole, rest = divmod(per_env, chunk)
        if whole:
            model.learn(total_timesteps=whole * chunk * n_envs, **learn_kwargs)
        if rest:
            full_buffer = model.rollout_buffer
            model.n_steps, model.rollout_buffer = rest, _rollout_buffer(model, rest)
            try:
                model.learn(total_timesteps=rest * n_envs, **learn_kwargs)
            finally:  # the saved model keeps its own rollout length
                model.n_steps, model.rollout_buffer = chunk, full_buffer
        return
    freq = model.train_freq if isinstance(model, OffPolicyAlgorithm) else None
    if (
        isinstance(model, OffPolicyAlgorithm)
        and isinstance(freq, TrainFreq)
        and freq.unit == TrainFrequencyUnit.STEP
        and freq.frequency > 1
    ):
        whole, rest = divmod(per_env, freq.frequency)
        if whole:
            model.learn(total_timesteps=whole * freq.frequency * n_envs, **learn_kwargs)
        if rest:
            model.train_freq = TrainFreq(rest, TrainFrequencyUnit.STEP)
            try:
                model.learn(total_timesteps=rest * n_envs, **learn_kwargs)
            finally:
                model.train_freq = freq
        return
    # One step per update (SAC's and TD3's default) ends exactly; train_freq in episodes cannot be split ahead.
    model.learn(total_timesteps=per_env * n_envs, **learn_kwargs)
