"""Behaviour cloning before reinforcement learning (``demo.bc_steps``): the policy starts as the demonstrator.

A learner started from a random policy spends its first minutes finding out that the car should stay on the road;
one started from a clone of the baseline meets near-limit driving from its first rollout and improves on it. The
policy's deterministic action is fitted to the demonstrations' actions by mean squared error, the objective of
plain behaviour cloning (Pomerleau 1991); an actor-critic's value is fitted to the demonstrations' discounted
returns as well, so PPO's first advantages are measured against a critic that knows what driving well is worth
instead of one that would spend the first updates pulling the cloned policy apart. Off-policy critics learn from
the demonstrations in the replay buffer (``demo.share``) instead.

A clone of a few laps drifts off the states it was shown and has never seen the way back. With
``demo.dagger_rounds`` the clone then drives the demonstrations' episodes itself while the demonstrator labels every
state it meets with its own action, and the policy is fitted again to all the labels so far (DAgger, Ross, Gordon
and Bagnell, AISTATS 2011): the classical baseline can label any state, which is what DAgger needs of an expert.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.policies import ActorCriticPolicy

from racekit.run.demo_hook import Demonstrations
from racekit.run.evaluation import Policy, model_policy

# The minibatch of a cloning step: all of the demonstrations when they are fewer.
BATCH = 2048


@dataclass(frozen=True)
class CloneReport:
    """How well the cloned policy reproduces the demonstrations.

    Args:
        action_mse_before: mean squared action error of the new policy on the first demonstrations, per action
            component.
        action_mse_after: the same after cloning, on every label (the DAgger rounds' too).
        value_r2: the share of the returns' variance the fitted value explains (None: no value was fitted).
        transitions: the labels fitted, in all.
        clone_laps: per DAgger round, the clone's lap times from rest in it (s; an empty tuple: no lap completed).
    """

    action_mse_before: float
    action_mse_after: float
    value_r2: float | None
    transitions: int
    clone_laps: tuple[tuple[float, ...], ...] = ()

    def line(self) -> str:
        value = f", value R² {self.value_r2:.2f}" if self.value_r2 is not None else ""
        rounds = ""
        if self.clone_laps:
            laps = ", ".join(f"{min(laps):.2f} s" if laps else "no lap" for laps in self.clone_laps)
            rounds = f"; {len(self.clone_laps)} DAgger round(s), the clone's lap from rest in each: {laps}"
        return (
            f"racekit: behaviour cloning on {self.transitions} labels: action error (MSE) "
            f"{self.action_mse_before:.4f} -> {self.action_mse_after:.4f}{value}{rounds}"
        )


def _actions_of(model: BaseAlgorithm, obs: torch.Tensor) -> torch.Tensor:
    """The policy's deterministic action for ``obs``, in the space its demonstrations' targets are given in: the
    env's action space for an actor-critic (its Gaussian's mean, clipped by the env), [-1, 1] for a squashed actor."""
    policy = model.policy
    if isinstance(policy, ActorCriticPolicy):
        return policy.get_distribution(obs).distribution.mean  # type: ignore[union-attr,no-any-return]
    return model.actor(obs, deterministic=True)  # type: ignore[attr-defined,no-any-return]


def _targets(model: BaseAlgorithm, actions: np.ndarray) -> np.ndarray:
    """The demonstrations' actions as :func:`_actions_of` gives them."""
    if isinstance(model.policy, ActorCriticPolicy):
        return actions
    # A tanh-squashed actor reaches ±1 only at infinite pre-activations: aim just inside.
    return np.clip(model.policy.scale_action(actions), -0.995, 0.995)


class _Fit:
    """Adam steps on one set of labels: the action error, plus an actor-critic's value error scaled by the returns'
    variance (so neither term's units decide the step)."""

    def __init__(self, model: BaseAlgorithm, demos: Demonstrations, seed: int) -> None:
        policy = model.policy
        self.model = model
        self.actor_critic = isinstance(policy, ActorCriticPolicy)
        device = policy.device
        self.obs = torch.as_tensor(demos.observations, device=device)
        self.target = torch.as_tensor(_targets(model, demos.actions), dtype=torch.float32, device=device)
        gamma = float(model.gamma)  # type: ignore[attr-defined]
        self.returns = torch.as_tensor(demos.returns(gamma), dtype=torch.float32, device=device)
        self.returns_var = max(float(self.returns.var()), 1e-8) if len(demos) > 1 else 1.0
        self.optimizer = policy.optimizer if self.actor_critic else model.actor.optimizer  # type: ignore[attr-defined]
        self.generator = torch.Generator().manual_seed(seed)

    def action_error(self) -> float:
        with torch.no_grad():
            return float(torch.mean((_actions_of(self.model, self.obs) - self.target) ** 2))

    def value_r2(self) -> float | None:
        if not self.actor_critic:
            return None
        with torch.no_grad():
            residual = self.model.policy.predict_values(self.obs).flatten() - self.returns  # type: ignore[operator]
        return 1.0 - float(residual.var()) / self.returns_var

    def steps(self, n: int) -> None:
        policy = self.model.policy
        policy.set_training_mode(True)
        for _ in range(n):
            batch = torch.randperm(len(self.obs), generator=self.generator)[:BATCH].to(self.obs.device)
            loss = torch.mean((_actions_of(self.model, self.obs[batch]) - self.target[batch]) ** 2)
            if self.actor_critic:
                values = policy.predict_values(self.obs[batch]).flatten()  # type: ignore[operator]
                loss = loss + torch.mean((values - self.returns[batch]) ** 2) / self.returns_var
            self.optimizer.zero_grad()
            loss.backward()
            self.optimizer.step()
        policy.set_training_mode(False)


def clone_behaviour(
    model: BaseAlgorithm,
    demos: Demonstrations,
    steps: int,
    seed: int,
    relabel: Callable[[Policy, int], Demonstrations] | None = None,
    rounds: int = 0,
) -> CloneReport:
    """Fit ``model``'s policy to ``demos`` by ``steps`` Adam steps at the policy's own learning rate, then, for each
    of ``rounds`` DAgger rounds, to those and ``relabel``'s labels of the clone's own episodes by ``steps`` more.

    Args:
        model: a new SB3 model (PPO's or A2C's actor-critic, or an off-policy actor: SAC, TD3).
        demos: the demonstrations, in the model's env (its observation and action spaces).
        steps: gradient steps per fit.
        seed: seeds the minibatches.
        relabel: ``(policy, round) -> demonstrations`` of episodes that ``policy`` drives and the demonstrator
            labels (:func:`racekit.run.demo_hook.demonstrations_for` with a driver); needed for ``rounds``.
        rounds: DAgger rounds after the first fit.
    """
    fit = _Fit(model, demos, seed)
    before = fit.action_error()
    fit.steps(steps)
    labels, clone_laps = demos, []
    for r in range(rounds):
        assert relabel is not None, "DAgger rounds need a relabel function"
        more = relabel(model_policy(model, deterministic=True), r)
        clone_laps.append(more.laps)
        labels = labels.joined(more)
        fit = _Fit(model, labels, seed + r + 1)
        fit.steps(steps)
    return CloneReport(before, fit.action_error(), fit.value_r2(), len(labels), tuple(clone_laps))
