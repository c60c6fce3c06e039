"""Ensemble MLPs: E independent networks (one per seed) held as stacked weights, run with bmm.

Member k of an ensemble is initialised from seed k's own generator, so it is the same network
whether seed k trains alone (E = 1) or batched with others.
"""

from __future__ import annotations

import math

import torch
from torch import nn


def _uniform(shape: tuple[int, ...], bound: float, gens: list[torch.Generator]) -> torch.Tensor:
    """Stack of U(-bound, bound) tensors, member k drawn from ``gens[k]``; shape (E, *shape)."""
    return torch.stack([(torch.rand(shape, generator=g) * 2 - 1) * bound for g in gens])


class EnsembleLinear(nn.Module):
    """E linear layers: x (E, B, in) -> (E, B, out). Init as torch's nn.Linear (U(+-1/sqrt(in)))."""

    def __init__(self, in_features: int, out_features: int, gens: list[torch.Generator]) -> None:
        super().__init__()
        bound = 1.0 / math.sqrt(in_features)
        self.weight = nn.Parameter(_uniform((in_features, out_features), bound, gens))
        self.bias = nn.Parameter(_uniform((1, out_features), bound, gens))

    @property
    def noise_dim(self) -> int:
        return 0

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.baddbmm(self.bias, x, self.weight)


def factorised_noise(x: torch.Tensor) -> torch.Tensor:
    """f(x) = sign(x) sqrt(|x|), the factorised-Gaussian noise transform (Fortunato et al. 2018)."""
    return x.sign() * x.abs().sqrt()


class EnsembleNoisyLinear(nn.Module):
    """E factorised-Gaussian NoisyLinear layers (Fortunato et al. 2018, Sec. 3.2).

    w = mu_w + sigma_w * (f(eps_in) outer f(eps_out)), b = mu_b + sigma_b * f(eps_out), with
    mu ~ U(+-1/sqrt(in)) and sigma = sigma0 / sqrt(in). The noise is set from outside with
    :meth:`set_noise` (each seed draws its own); until then it is zero (the mean network).
    """

    def __init__(
        self, in_features: int, out_features: int, gens: list[torch.Generator], sigma0: float
    ) -> None:
        super().__init__()
        e = len(gens)
        bound = 1.0 / math.sqrt(in_features)
        sigma = sigma0 / math.sqrt(in_features)
        self.in_features, self.out_features = in_features, out_features
        self.weight_mu = nn.Parameter(_uniform((in_features, out_features), bound, gens))
        self.weight_sigma = nn.Parameter(torch.full((e, in_features, out_features), sigma))
        self.bias_mu = nn.Parameter(_uniform((1, out_features), bound, gens))
        self.bias_sigma = nn.Parameter(torch.full((e, 1, out_features), sigma))
        self.register_buffer("eps_in", torch.zeros(e, in_features))
        self.register_buffer("eps_out", torch.zeros(e, out_features))

    @property
    def noise_dim(self) -> int:
        return self.in_features + self.out_features

    def set_noise(self, raw: torch.Tensor) -> None:
        """Set noise from standard normals ``raw`` of shape (E, in + out)."""
        self.eps_in = factorised_noise(raw[:, : self.in_features])
        self.eps_out = factorised_noise(raw[:, self.in_features :])

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        eps_w = self.eps_in.unsqueeze(2) * self.eps_out.unsqueeze(1)
        weight = self.weight_mu + self.weight_sigma * eps_w
        bias = self.bias_mu + self.bias_sigma * self.eps_out.unsqueeze(1)
        return torch.baddbmm(bias, x, weight)


class EnsembleMLP(nn.Module):
    """E MLPs with ReLU between layers: x (E, B, sizes[0]) -> (E, B, sizes[-1]).

    ``layer_norm`` normalises each hidden layer before its ReLU (used with parameter noise).
    """

    def __init__(
        self,
        sizes: list[int],
        gens: list[torch.Generator],
        noisy: bool = False,
        sigma0: float = 0.5,
        layer_norm: bool = False,
    ) -> None:
        super().__init__()
        self.layer_norm = layer_norm
        layers: list[nn.Module] = []
        for fan_in, fan_out in zip(sizes[:-1], sizes[1:]):
            if noisy:
                layers.append(EnsembleNoisyLinear(fan_in, fan_out, gens, sigma0))
            else:
                layers.append(EnsembleLinear(fan_in, fan_out, gens))
        self.layers = nn.ModuleList(layers)
        self.n_members = len(gens)

    @property
    def noise_dim(self) -> int:
        """Standard normals per member needed by :meth:`set_noise` (0 for a plain MLP)."""
        return sum(layer.noise_dim for layer in self.layers)

    def set_noise(self, raw: torch.Tensor) -> None:
        """Split (E, noise_dim) standard normals over the noisy layers."""
        start = 0
        for layer in self.layers:
            if isinstance(layer, EnsembleNoisyLinear):
                layer.set_noise(raw[:, start : start + layer.noise_dim])
                start += layer.noise_dim

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        last = len(self.layers) - 1
        for i, layer in enumerate(self.layers):
            x = layer(x)
            if i < last:
                if self.layer_norm:  # parameter-free, as noise must not be absorbed by gains
                    x = torch.nn.functional.layer_norm(x, x.shape[-1:])
                x = torch.relu(x)
        return x


def seed_generators(seeds: list[int], stream: int) -> list[torch.Generator]:
    """One torch generator per seed for a named ``stream`` (so streams never share draws)."""
    return [torch.Generator().manual_seed(seed * 1_000_003 + stream) for seed in seeds]
