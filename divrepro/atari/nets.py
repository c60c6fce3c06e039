"""Networks of the Atari section: the Nature CNN torso (or an MLP for vector observations such as
CartPole's), NoisyLinear (Fortunato et al. 2018), Q and actor-critic heads, and the ICM of
Pathak et al. (2017)."""

from __future__ import annotations

import math

import torch
from torch import nn
from torch.nn import functional as F


class NoisyLinear(nn.Module):
    """y = (mu_w + sigma_w * eps_w) x + mu_b + sigma_b * eps_b (Fortunato et al. 2018).

    ``factorised`` (their DQN variant): eps_w = f(eps_out) f(eps_in)^T with f(x) = sgn(x)
    sqrt(|x|), sigma initialised to sigma0 / sqrt(p); otherwise (their A3C variant) independent
    Gaussian eps per weight, sigma initialised to 0.017. ``reset_noise`` draws new eps.
    """

    def __init__(self, in_features: int, out_features: int, factorised: bool = True,
                 sigma0: float = 0.5) -> None:
        super().__init__()
        self.in_features, self.out_features, self.factorised = in_features, out_features, factorised
        bound = 1.0 / math.sqrt(in_features) if factorised else math.sqrt(3.0 / in_features)
        sigma = sigma0 / math.sqrt(in_features) if factorised else 0.017
        weight = torch.empty(out_features, in_features).uniform_(-bound, bound)
        self.weight_mu = nn.Parameter(weight)
        self.bias_mu = nn.Parameter(torch.empty(out_features).uniform_(-bound, bound))
        self.weight_sigma = nn.Parameter(torch.full((out_features, in_features), sigma))
        self.bias_sigma = nn.Parameter(torch.full((out_features,), sigma))
        self.register_buffer("weight_eps", torch.zeros(out_features, in_features))
        self.register_buffer("bias_eps", torch.zeros(out_features))

    @staticmethod
    def scale(x: torch.Tensor) -> torch.Tensor:
        """f(x) = sgn(x) sqrt(|x|), the factorised noise transform."""
        return x.sign() * x.abs().sqrt()

    @torch.no_grad()
    def reset_noise(self, generator: torch.Generator | None = None) -> None:
        dev = self.weight_mu.device
        if self.factorised:
            e_in = self.scale(torch.randn(self.in_features, generator=generator).to(dev))
            e_out = self.scale(torch.randn(self.out_features, generator=generator).to(dev))
            self.weight_eps.copy_(torch.outer(e_out, e_in))
            self.bias_eps.copy_(e_out)
        else:
            self.weight_eps.copy_(torch.randn(self.weight_eps.shape, generator=generator))
            self.bias_eps.copy_(torch.randn(self.bias_eps.shape, generator=generator))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        w = self.weight_mu + self.weight_sigma * self.weight_eps
        b = self.bias_mu + self.bias_sigma * self.bias_eps
        return F.linear(x, w, b)


def linear(noisy: bool, factorised: bool, n_in: int, n_out: int) -> nn.Module:
    return NoisyLinear(n_in, n_out, factorised) if noisy else nn.Linear(n_in, n_out)


class NatureCNN(nn.Module):
    """Mnih et al. (2015): 32 8x8/4, 64 4x4/2, 64 3x3/1 convolutions, ReLU; uint8 frames / 255.

    Weights and activations are channels-last: oneDNN's convolutions run a training update
    about 20% faster that way on the CPU (benchmarks/, REPRODUCE.md)."""

    def __init__(self, in_channels: int = 4) -> None:
        super().__init__()
        self.convs = nn.Sequential(
            nn.Conv2d(in_channels, 32, 8, 4), nn.ReLU(), nn.Conv2d(32, 64, 4, 2), nn.ReLU(),
            nn.Conv2d(64, 64, 3, 1), nn.ReLU())
        self.convs.to(memory_format=torch.channels_last)
        self.out_features = 64 * 7 * 7

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = (x.float() / 255.0).contiguous(memory_format=torch.channels_last)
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
        return self.out(F.relu(self.fc(self.torso(obs))))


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
        return self.pi(h), self.v(h).squeeze(-1)


def reset_noise(module: nn.Module, generator: torch.Generator | None = None) -> None:
    for m in module.modules():
        if isinstance(m, NoisyLinear):
            m.reset_noise(generator)
