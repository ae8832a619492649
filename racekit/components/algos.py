"""stable-baselines3 algorithms, their hyperparameters as validated configs.

The parameter models mirror SB3's constructor arguments and defaults (SB3 2.x), so ``algo.batch_size=512`` means
exactly what SB3's documentation says. ``policy_kwargs`` accepts ``net_arch`` and ``activation`` (a name, not an
import path) so a shared config cannot make racekit import arbitrary code.

Validating a config and ``racekit list`` read only the parameter models, so this module imports neither torch nor
SB3: each is imported when a model is built (:meth:`AlgoEntry.kwargs`, the factories), which keeps
``gymnasium.make("racekit/Race-v0")`` free of both (``tests/core/test_light_import.py``).
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated, Any, Literal

import numpy as np
from pydantic import Field

from racekit.core.errors import ConfigError
from racekit.core.registry import Params, Registry

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm

#: activation name -> attribute of ``torch.nn`` (looked up when a policy is built, so validation needs no torch)
ACTIVATIONS = {"relu": "ReLU", "tanh": "Tanh", "elu": "ELU", "leaky_relu": "LeakyReLU"}


class PolicyKwargs(Params):
    """Network shape.

    Args:
        net_arch: hidden layer sizes (shared shape for actor and critic), e.g. ``[256, 256]``; each 1-65536 units
            (``[]``: no hidden layer, a linear policy).
        activation: relu, tanh, elu or leaky_relu.
        cnn: the image feature extractor of ``CnnPolicy`` (a camera's observation): ``nature``, SB3's NatureCNN,
            or ``compact``, ~20x cheaper (:mod:`racekit.components.cnn`); None: SB3's default (NatureCNN).
    """

    # A layer of zero (or fewer) units cuts the network; more than 65536 units (a 16 GiB weight matrix between two
    # such layers) is a typo.
    net_arch: list[Annotated[int, Field(ge=1, le=65536)]] | None = None
    activation: Literal["relu", "tanh", "elu", "leaky_relu"] | None = None
    cnn: Literal["nature", "compact"] | None = None

    def to_sb3(self) -> dict[str, Any]:
        kwargs: dict[str, Any] = {}
        if self.net_arch is not None:
            kwargs["net_arch"] = list(self.net_arch)
        if self.activation is not None:
            import torch  # on call: building a policy is the first thing that needs torch

            kwargs["activation_fn"] = getattr(torch.nn, ACTIVATIONS[self.activation])
        if self.cnn is not None:
            from racekit.components.cnn import EXTRACTORS  # on call: torch and SB3

            kwargs["features_extractor_class"] = EXTRACTORS[self.cnn]
        return kwargs


class CommonParams(Params):
    """Arguments every SB3 algorithm takes.

    Args:
        policy: SB3 policy name: ``MlpPolicy`` (becomes ``CnnPolicy`` where the observation is an image, a
            camera's) or ``CnnPolicy`` (image observations only).
        learning_rate: Adam learning rate.
        gamma: discount factor.
        policy_kwargs: network shape.
        verbose: SB3 verbosity (0 quiet).
    """

    policy: Literal["MlpPolicy", "CnnPolicy"] = "MlpPolicy"
    learning_rate: float = Field(3e-4, gt=0.0)
    gamma: float = Field(0.99, gt=0.0, le=1.0)
    policy_kwargs: PolicyKwargs = PolicyKwargs()
    verbose: int = Field(0, ge=0, le=2)


class OffPolicyParams(CommonParams):
    """Arguments of SB3's off-policy algorithms.

    Args:
        buffer_size: replay buffer capacity, transitions (racekit caps it at the run's total steps, which never
            changes the result and keeps memory and checkpoints small).
        learning_starts: steps of random actions before learning.
        batch_size: minibatch size.
        tau: soft target update coefficient.
        train_freq: update the model every this many steps.
        gradient_steps: gradient steps per update (-1: as many as steps collected).
        n_step: the critic's target sums this many rewards before bootstrapping (SB3's ``NStepReplayBuffer``;
            1 = one-step TD, SB3's default). Longer targets carry a lap's outcome back to the braking point in
            fewer gradient steps.
    """

    buffer_size: int = Field(1_000_000, ge=1)
    learning_starts: int = Field(100, ge=0)
    batch_size: int = Field(256, ge=1)
    tau: float = Field(0.005, gt=0.0, le=1.0)
    train_freq: int = Field(1, ge=1)
    gradient_steps: int = Field(1, ge=-1)
    n_step: int = Field(1, ge=1, le=100)


class SACParams(OffPolicyParams):
    """SAC.

    Args:
        ent_coef: entropy coefficient, a number or ``auto`` / ``auto_<init>`` (learned).
        target_entropy: ``auto`` or a number.
        target_update_interval: target network update interval, gradient steps.
        use_sde: generalised state-dependent exploration.
    """

    ent_coef: float | str = "auto"
    target_entropy: float | Literal["auto"] = "auto"
    target_update_interval: int = Field(1, ge=1)
    use_sde: bool = False


class TD3Params(OffPolicyParams):
    """TD3.

    Args:
        learning_starts: SB3's TD3 default.
        policy_delay: actor update every this many critic updates.
        target_policy_noise: std of the target smoothing noise.
        target_noise_clip: clip of that noise.
        action_noise_std: std of Gaussian exploration noise (0: none).
    """

    learning_starts: int = Field(100, ge=0)
    policy_delay: int = Field(2, ge=1)
    target_policy_noise: float = Field(0.2, ge=0.0)
    target_noise_clip: float = Field(0.5, ge=0.0)
    action_noise_std: float = Field(0.1, ge=0.0)


class PPOParams(CommonParams):
    """PPO.

    Args:
        n_steps: steps per env per rollout.
        batch_size: minibatch size.
        n_epochs: epochs per rollout.
        gae_lambda: GAE lambda.
        clip_range: policy clip range.
        ent_coef: entropy bonus.
        vf_coef: value loss coefficient.
        max_grad_norm: gradient clipping.
        normalize_advantage: normalise advantages per minibatch.
    """

    n_steps: int = Field(2048, ge=1)
    batch_size: int = Field(64, ge=1)
    n_epochs: int = Field(10, ge=1)
    gae_lambda: float = Field(0.95, gt=0.0, le=1.0)
    clip_range: float = Field(0.2, gt=0.0)
    ent_coef: float = Field(0.0, ge=0.0)
    vf_coef: float = Field(0.5, ge=0.0)
    max_grad_norm: float = Field(0.5, gt=0.0)
    normalize_advantage: bool = True


@dataclass(frozen=True)
class AlgoEntry:
    """How to make one SB3 algorithm from validated params.

    Args:
        cls: the SB3 class (also used to load checkpoints).
        off_policy: has a replay buffer to checkpoint.
        kwargs: params -> SB3 constructor keyword arguments (everything but policy and env).
    """

    cls: type[BaseAlgorithm]
    off_policy: bool

    def kwargs(self, params: CommonParams, n_actions: int, total_steps: int) -> dict[str, Any]:
        kw = params.model_dump(exclude={"policy", "policy_kwargs", "action_noise_std", "n_step"})
        kw["policy_kwargs"] = params.policy_kwargs.to_sb3()
        if isinstance(params, OffPolicyParams):
            kw["buffer_size"] = max(1, min(params.buffer_size, total_steps))
            if params.n_step > 1:
                from stable_baselines3.common.buffers import NStepReplayBuffer  # on call, as SB3 itself

                kw["replay_buffer_class"] = NStepReplayBuffer
                kw["replay_buffer_kwargs"] = {"n_steps": params.n_step, "gamma": params.gamma}
        if isinstance(params, TD3Params) and params.action_noise_std > 0:
            from stable_baselines3.common.noise import NormalActionNoise  # on call: SB3 loads with the model

            kw["action_noise"] = NormalActionNoise(
                mean=np.zeros(n_actions), sigma=params.action_noise_std * np.ones(n_actions)
            )
        return kw


ALGOS: Registry[AlgoEntry] = Registry("algorithm")


@ALGOS.register("sac", SACParams)
def sac(params: SACParams) -> AlgoEntry:
    """Soft Actor-Critic (stable-baselines3), the thesis's algorithm; off-policy, replay buffer checkpointed."""
    from stable_baselines3 import SAC  # on call: only building a model loads SB3 and torch

    return AlgoEntry(SAC, off_policy=True)


@ALGOS.register("td3", TD3Params)
def td3(params: TD3Params) -> AlgoEntry:
    """TD3 (stable-baselines3); off-policy, replay buffer checkpointed."""
    from stable_baselines3 import TD3  # on call: only building a model loads SB3 and torch

    return AlgoEntry(TD3, off_policy=True)


@ALGOS.register("ppo", PPOParams)
def ppo(params: PPOParams) -> AlgoEntry:
    """PPO (stable-baselines3); on-policy, best with many envs (n_envs=64)."""
    from stable_baselines3 import PPO  # on call: only building a model loads SB3 and torch

    return AlgoEntry(PPO, off_policy=False)


# -- sbx: the same algorithms in JAX (optional extra `racekit[sbx]`) ------------------------------------------------
# sbx compiles each gradient step into one XLA call, which on a CPU runs SAC's small MLPs about twice as fast as
# torch's op-by-op updates. Its classes are SB3 classes (save, load, replay buffers, callbacks all unchanged).


class SbxSACParams(OffPolicyParams):
    """SAC in sbx (JAX).

    Args:
        ent_coef: entropy coefficient, a number or ``auto`` / ``auto_<init>`` (learned).
        target_entropy: ``auto`` or a number.
        policy_delay: actor update every this many critic updates.
    """

    ent_coef: float | str = "auto"
    target_entropy: float | Literal["auto"] = "auto"
    policy_delay: int = Field(1, ge=1)


class CrossQParams(SbxSACParams):
    """CrossQ (sbx): SAC without target networks, with batch renormalisation in the critic (Bhatt et al., ICLR 2024),
    sample-efficient at one gradient step per env step.

    Args:
        learning_rate: sbx's CrossQ default.
        policy_delay: sbx's CrossQ default.
        tau: unused by CrossQ (no target network); kept for the shared parameter model.
    """

    learning_rate: float = Field(1e-3, gt=0.0)
    policy_delay: int = Field(3, ge=1)


def _sbx_class(name: str) -> type[BaseAlgorithm]:
    """sbx's algorithm ``name``, or a usage error saying which extra to install."""
    try:
        import sbx  # imported on use: JAX costs seconds to import and most runs never need it
    except ImportError:
        raise ConfigError(f"algo=sbx_{name.lower()} needs sbx (JAX): pip install 'racekit[sbx]'") from None
    cls: type[BaseAlgorithm] = getattr(sbx, name)
    return cls


@dataclass(frozen=True)
class SbxEntry(AlgoEntry):
    """An sbx algorithm: as :class:`AlgoEntry`, with only the arguments its class takes."""

    def kwargs(self, params: CommonParams, n_actions: int, total_steps: int) -> dict[str, Any]:
        kw = super().kwargs(params, n_actions, total_steps)
        accepted = inspect.signature(self.cls.__init__).parameters
        kw = {key: value for key, value in kw.items() if key in accepted}
        activation = params.policy_kwargs.activation
        policy_kwargs = {k: v for k, v in kw["policy_kwargs"].items() if k != "activation_fn"}
        if activation is not None:
            import flax.linen  # sbx's networks are flax modules; installed with sbx

            policy_kwargs["activation_fn"] = getattr(flax.linen, activation)
        kw["policy_kwargs"] = policy_kwargs
        return kw


@ALGOS.register("sbx_sac", SbxSACParams)
def sbx_sac(params: SbxSACParams) -> AlgoEntry:
    """SAC in JAX (sbx); off-policy, replay buffer checkpointed."""
    return SbxEntry(_sbx_class("SAC"), off_policy=True)


@ALGOS.register("sbx_crossq", CrossQParams)
def sbx_crossq(params: CrossQParams) -> AlgoEntry:
    """CrossQ in JAX (sbx); off-policy, replay buffer checkpointed."""
    return SbxEntry(_sbx_class("CrossQ"), off_policy=True)
