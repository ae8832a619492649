"""Image feature extractors for SB3's ``CnnPolicy``, by name (``algo.policy_kwargs.cnn``).

SB3's default, ``NatureCNN`` (Mnih et al. 2015), costs ~22 M multiply-adds per 160 x 120 frame; PPO's ten epochs
then spend ~25 ms of a core per env step on it, so one car trains at ~2.5x DeepRacer's real time. A camera that
sees a road, its border lines and a few boxes needs far less: :class:`CompactCNN` pools the frame 2x first (the
renderer keeps DeepRacer's 160 x 120, supersampled, as DeepRacer downsizes its 640 x 480) and has half the
channels and one hidden layer of 256, ~1 M multiply-adds a frame.

Imports torch: :meth:`racekit.components.algos.PolicyKwargs.to_sb3` loads it when a policy is built.
"""

from __future__ import annotations

import gymnasium as gym
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, NatureCNN
from torch import nn


class CompactCNN(BaseFeaturesExtractor):
    """A 2x average pool, two strided convolutions (16 8x8/4, 32 4x4/2) and a linear layer, with ReLUs.

    Args:
        observation_space: a channel-first image box (SB3 scales uint8 to [0, 1] before the extractor).
        features_dim: units of the last layer.
    """

    def __init__(self, observation_space: gym.spaces.Box, features_dim: int = 256) -> None:
        super().__init__(observation_space, features_dim)
        channels = observation_space.shape[0]
        self.cnn = nn.Sequential(
            nn.AvgPool2d(2),
            nn.Conv2d(channels, 16, kernel_size=8, stride=4),
            nn.ReLU(),
            nn.Conv2d(16, 32, kernel_size=4, stride=2),
            nn.ReLU(),
            nn.Flatten(),
        )
        with torch.no_grad():
            flat = self.cnn(torch.as_tensor(observation_space.sample()[None]).float()).shape[1]
        self.linear = nn.Sequential(nn.Linear(flat, features_dim), nn.ReLU())

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return self.linear(self.cnn(observations))


#: ``algo.policy_kwargs.cnn`` -> the extractor class.
EXTRACTORS: dict[str, type[BaseFeaturesExtractor]] = {"nature": NatureCNN, "compact": CompactCNN}
