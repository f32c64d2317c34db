"""Feature extractors for stable-baselines3 policies: a small 1-D CNN over the lidar scan."""

from __future__ import annotations

import gymnasium as gym
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn


class ScanCNN(BaseFeaturesExtractor):
    """Three strided 1-D convolutions over the scan's ranges (neighbouring beams see neighbouring
    walls, which an MLP over 541 inputs has to learn beam by beam), then a linear layer to
    ``features_dim``; the policy's MLP (``PPOConfig.net_arch``) follows. The last ``state_size``
    values of the observation (``scan_state``: the loader's state and the route command) bypass
    the convolutions and join the features as they are."""

    def __init__(self, observation_space: gym.spaces.Box, features_dim: int = 64, state_size: int = 0) -> None:
        super().__init__(observation_space, features_dim + state_size)
        if len(observation_space.shape) != 1 or observation_space.shape[0] - state_size < 32 or state_size < 0:
            raise ValueError(
                f"ScanCNN needs a scan of at least 32 ranges before {state_size} state values, "
                f"got shape {observation_space.shape}"
            )
        self.n_ranges = observation_space.shape[0] - state_size
        self.cnn = nn.Sequential(
            nn.Conv1d(1, 8, kernel_size=9, stride=4),
            nn.ReLU(),
            nn.Conv1d(8, 16, kernel_size=5, stride=2),
            nn.ReLU(),
            nn.Conv1d(16, 16, kernel_size=5, stride=2),
            nn.ReLU(),
            nn.Flatten(),
        )
        with torch.no_grad():
            n = self.cnn(torch.zeros(1, 1, self.n_ranges)).shape[1]
        self.linear = nn.Sequential(nn.Linear(n, features_dim), nn.ReLU())

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        ranges, state = observations[:, : self.n_ranges], observations[:, self.n_ranges :]
        return torch.cat([self.linear(self.cnn(ranges.unsqueeze(1))), state], dim=1)
