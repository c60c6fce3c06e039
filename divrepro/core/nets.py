"""Ensemble MLPs: E independent networks (one per seed) held as stacked weights, run with bmm.

Member k of an ensemble is initialised from seed k's own generator, so it is the same network
whether seed k trains alone (E = 1) or batched with others.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from divrepro.core import rng
from divrepro.core.noisy import EnsembleNoisyLinear, uniform_stack


class EnsembleLinear(nn.Module):
    """E linear layers: x (E, B, in) -> (E, B, out). Init as torch's nn.Linear (U(+-1/sqrt(in)))."""

    def __init__(self, in_features: int, out_features: int, gens: list[torch.Generator]) -> None:
        super().__init__()
        bound = 1.0 / math.sqrt(in_features)
        self.weight = nn.Parameter(uniform_stack((in_features, out_features), bound, gens))
        self.bias = nn.Parameter(uniform_stack((1, out_features), bound, gens))

    @property
    def noise_dim(self) -> int:
        return 0

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if x.shape[0] == 1 and self.weight.shape[-1] == 1 and x.shape[1] > 1:
            # A lone member's width-1 layer (DDPG's Q head) on a batch: torch gives it a
            # matrix-vector kernel that rounds otherwise than the batched one of every
            # ensemble, so it goes through a two-member batch whose second copy is dropped:
            # a lone seed then trains exactly as its row of an ensemble.
            two = (t.expand(2, -1, -1) for t in (self.bias, x, self.weight))
            return torch.baddbmm(*two)[:1]
        return torch.baddbmm(self.bias, x, self.weight)


class EnsembleMLP(nn.Module):
    """E MLPs with ReLU between layers: x (E, B, sizes[0]) -> (E, B, sizes[-1]).

    ``layer_norm`` normalises each hidden layer before its ReLU (used with parameter noise).
    """

    def __init__(
        self,
        sizes: list[int],
        gens: list[torch.Generator],
        noisy: bool = False,
        sigma0: float | list[float] = 0.5,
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
                x = torch.relu_(x)  # in place: the layer output is not kept for backward
        return x


def seed_generators(seeds: list[int], stream: int) -> list[torch.Generator]:
    """One torch generator per seed for a named ``stream`` (so streams never share draws)."""
    return [rng.torch_stream(seed, stream) for seed in seeds]
