"""Networks of the Atari section: the Nature CNN torso (or an MLP for vector observations such as
CartPole's), and the Q and actor-critic heads (NoisyLinear ones from core/noisy.py)."""

from __future__ import annotations

import math

import torch
from torch import nn
from torch.nn import functional as F

from divrepro.core.noisy import NoisyLinear
from divrepro.core.precision import float32_head


def linear(noisy: bool, factorised: bool, n_in: int, n_out: int) -> nn.Module:
    return NoisyLinear(n_in, n_out, factorised) if noisy else nn.Linear(n_in, n_out)


class NatureCNN(nn.Module):
    """Mnih et al. (2015): 32 8x8/4, 64 4x4/2, 64 3x3/1 convolutions, ReLU; uint8 frames / 255.

    Weights and activations are channels-last: oneDNN's convolutions run a training update
    about 20% faster that way on the CPU (divrepro/bench/atari.py, REPRODUCE.md)."""

    def __init__(self, in_channels: int = 4) -> None:
        super().__init__()
        self.convs = nn.Sequential(
            nn.Conv2d(in_channels, 32, 8, 4), nn.ReLU(), nn.Conv2d(32, 64, 4, 2), nn.ReLU(),
            nn.Conv2d(64, 64, 3, 1), nn.ReLU())
        self.convs.to(memory_format=torch.channels_last)
        self.out_features = 64 * 7 * 7

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        # reorder the uint8 frames (a quarter of the bytes), then scale: the same values
        x = x.contiguous(memory_format=torch.channels_last).float() / 255.0
        return self.convs(x).flatten(1)


class MLPTorso(nn.Module):
    """For vector observations (the CartPole checks): obs (B, 1, D) -> (B, hidden)."""

    def __init__(self, obs_dim: int, hidden: int = 64) -> None:
        super().__init__()
        self.body = nn.Sequential(nn.Flatten(), nn.Linear(obs_dim, hidden), nn.Tanh())
        self.out_features = hidden

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.body(x.float())


def make_torso(obs_shape: tuple[int, ...]) -> nn.Module:
    """Frames (stack, 84, 84) get the Nature CNN; (1, D) vectors an MLP."""
    if len(obs_shape) == 3:
        return NatureCNN(obs_shape[0])
    return MLPTorso(int(math.prod(obs_shape)))


class QNetwork(nn.Module):
    """Torso, then a 512-unit hidden layer and one Q-value per action (NoisyLinear if noisy)."""

    def __init__(self, obs_shape: tuple[int, ...], n_actions: int, noisy: bool = False,
                 hidden: int = 512) -> None:
        super().__init__()
        self.torso = make_torso(obs_shape)
        self.fc = linear(noisy, True, self.torso.out_features, hidden)
        self.out = linear(noisy, True, hidden, n_actions)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return float32_head(self.out, F.relu(self.fc(self.torso(obs))))


class ActorCritic(nn.Module):
    """Shared torso + 512 fc, then policy logits and V(s) heads (as Baselines' A2C CNN policy)."""

    def __init__(self, obs_shape: tuple[int, ...], n_actions: int, noisy: bool = False,
                 hidden: int = 512) -> None:
        super().__init__()
        self.torso = make_torso(obs_shape)
        self.fc = nn.Linear(self.torso.out_features, hidden)
        self.pi = linear(noisy, False, hidden, n_actions)
        self.v = linear(noisy, False, hidden, 1)

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        h = F.relu(self.fc(self.torso(obs)))
        return float32_head(self.pi, h), float32_head(self.v, h).squeeze(-1)
