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
        if self.weight.shape[-1] == 1:
            return width_one(x, self.weight, self.bias)
        return torch.baddbmm(self.bias, x, self.weight)


def width_one(x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor) -> torch.Tensor:
    """A width-1 layer (DDPG's Q head) as a product and a sum over the last axis:
    x (E, B, in), weight (E, in, 1), bias (E, 1, 1) -> (E, B, 1).

    Why not baddbmm: for a lone member torch picks a matrix-vector kernel that rounds
    otherwise than the batched one of an ensemble. The sum over the last axis reduces each
    row alone, forward and backward, so member k rounds the same for any E (and it is faster
    than baddbmm at E > 1, and than the two-member batch this replaced at E = 1).
    """
    return (x * weight.transpose(1, 2)).sum(dim=-1, keepdim=True) + bias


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
        # a plain MLP's (weight, bias) pairs, listed once: its forward pass then makes no
        # module calls and no attribute lookups, which cost about as much as the kernels of a
        # 64-64 net (the same kernels as EnsembleLinear.forward, so the same bits)
        self._plain = None if noisy else [(layer.weight, layer.bias) for layer in layers]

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
        if self._plain is not None:
            return self._plain_forward(x, self._plain)
        last = len(self.layers) - 1
        for i, layer in enumerate(self.layers):
            x = layer(x)
            if i < last:
                if self.layer_norm:  # parameter-free, as noise must not be absorbed by gains
                    x = torch.nn.functional.layer_norm(x, x.shape[-1:])
                x = torch.relu_(x)  # in place: the layer output is not kept for backward
        return x


    def _plain_forward(self, x: torch.Tensor,
                       layers: list[tuple[torch.Tensor, torch.Tensor]]) -> torch.Tensor:
        last, layer_norm = len(layers) - 1, self.layer_norm
        for i, (weight, bias) in enumerate(layers):
            if weight.shape[-1] == 1:
                x = width_one(x, weight, bias)
            else:
                x = torch.baddbmm(bias, x, weight)
            if i < last:
                if layer_norm:
                    x = torch.nn.functional.layer_norm(x, x.shape[-1:])
                x = torch.relu_(x)
        return x


def seed_generators(seeds: list[int], stream: int) -> list[torch.Generator]:
    """One torch generator per seed for a named ``stream`` (so streams never share draws)."""
    return [rng.torch_stream(seed, stream) for seed in seeds]
