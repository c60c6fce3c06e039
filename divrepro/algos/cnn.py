"""Networks of the Atari section: the Nature CNN torso (or an MLP for vector observations such as
CartPole's), and the Q and actor-critic heads (NoisyLinear ones from core/noisy.py)."""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable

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

    @staticmethod
    def preprocess(obs: torch.Tensor) -> torch.Tensor:
        """uint8 frames (B, stack, 84, 84) -> float32 in [0, 1], channels-last."""
        # reorder the uint8 frames (a quarter of the bytes), then scale: the same values;
        # in place when .float() made a copy (a third faster than a new tensor)
        x = obs.contiguous(memory_format=torch.channels_last)
        return x.float().div_(255.0) if x.dtype != torch.float32 else x / 255.0

    def features(self, x: torch.Tensor) -> torch.Tensor:
        """Preprocessed frames -> (B, 3136)."""
        return self.convs(x).flatten(1)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.features(self.preprocess(obs))


class MLPTorso(nn.Module):
    """For vector observations (the CartPole checks): obs (B, 1, D) -> (B, hidden)."""

    def __init__(self, obs_dim: int, hidden: int = 64) -> None:
        super().__init__()
        self.body = nn.Sequential(nn.Flatten(), nn.Linear(obs_dim, hidden), nn.Tanh())
        self.out_features = hidden

    @staticmethod
    def preprocess(obs: torch.Tensor) -> torch.Tensor:
        return obs.float()

    def features(self, x: torch.Tensor) -> torch.Tensor:
        return self.body(x)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.features(self.preprocess(obs))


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

    def policy_logits(self, x: torch.Tensor) -> torch.Tensor:
        """The policy's logits from preprocessed observations (``torso.preprocess``), without
        the value head: what a prior policy pi' of Eq. (7) is asked for."""
        return float32_head(self.pi, F.relu(self.fc(self.torso.features(x))))


class _PolicyLogits(nn.Module):
    def __init__(self, model: ActorCritic) -> None:
        super().__init__()
        self.model = model

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.model.policy_logits(x)


def frozen_policy(model: ActorCritic, example: torch.Tensor
                  ) -> Callable[[torch.Tensor], torch.Tensor]:
    """``model.policy_logits`` as a frozen TorchScript graph, for a policy that no longer
    trains (Div-A2C's priors): weights become constants, the kernels stay the eager ones
    (the same logits, bit for bit), at about four fifths of the eager pass's time on the CPU.
    ``example``: preprocessed observations of the shape it will see (any batch size).

    TorchScript is deprecated but whole in torch 2.13 (the pinned version); where tracing
    fails the eager method is returned, which gives the same logits more slowly."""
    try:
        with torch.no_grad(), warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            traced = torch.jit.trace(_PolicyLogits(model).eval(), example, check_trace=False)
            return torch.jit.freeze(traced)
    except (RuntimeError, AttributeError):
        return model.policy_logits
