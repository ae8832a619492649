"""algo.policy_kwargs.cnn: the compact extractor's cost against NatureCNN's, and where a CNN is refused."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from torch import nn

from racekit.components.cnn import EXTRACTORS, CompactCNN
from racekit.core.config import load_spec
from racekit.core.errors import ConfigError
from racekit.envs import RaceVecEnv
from racekit.run.runner import make_model

FRAME = gym.spaces.Box(0, 255, (1, 120, 160), np.uint8)  # DeepRacer's grayscale frame


def multiply_adds(extractor: nn.Module, space: gym.spaces.Box) -> int:
    """Multiply-adds of one frame through ``extractor``'s convolutions and linear layers, from their output shapes."""
    total = 0

    def count(module: nn.Module, _: object, out: torch.Tensor) -> None:
        nonlocal total
        if isinstance(module, nn.Conv2d):
            per_output = module.in_channels * module.kernel_size[0] * module.kernel_size[1]
            total += out[0].numel() * per_output
        elif isinstance(module, nn.Linear):
            total += module.in_features * module.out_features

    hooks = [m.register_forward_hook(count) for m in extractor.modules()]
    with torch.no_grad():
        extractor(torch.zeros((1, *space.shape)))
    for hook in hooks:
        hook.remove()
    return total


def test_the_compact_cnn_costs_a_twentieth_of_nature_s() -> None:
    nature, compact = EXTRACTORS["nature"](FRAME), CompactCNN(FRAME)
    # NatureCNN on 160 x 120: 29x39x32 outputs of 8x8, 13x18x64 of 4x4x32, 11x16x64 of 3x3x64, 11264 -> 512.
    assert multiply_adds(nature, FRAME) == 29 * 39 * 32 * 64 + 13 * 18 * 64 * 512 + 11 * 16 * 64 * 576 + 11264 * 512
    # The compact one on the 2x-pooled 80 x 60: 14x19x16 outputs of 8x8, 6x8x32 of 4x4x16, 1536 -> 256.
    assert multiply_adds(compact, FRAME) == 14 * 19 * 16 * 64 + 6 * 8 * 32 * 256 + 1536 * 256
    assert multiply_adds(compact, FRAME) * 20 < multiply_adds(nature, FRAME)
    assert compact(torch.zeros((3, *FRAME.shape))).shape == (3, 256)


def test_a_cnn_on_a_vector_observation_is_refused_naming_the_key() -> None:
    spec = load_spec(["experiment=thesis_formulation", "algo=ppo", "algo.policy_kwargs.cnn=compact"])
    from racekit.components.algos import ALGOS

    with pytest.raises(ConfigError, match=r"algo\.policy_kwargs\.cnn=compact: a CNN reads a camera's image"):
        make_model(spec, ALGOS.get("ppo").factory(spec.algo.params), RaceVecEnv(spec, 1, seed=0), total_steps=64)
