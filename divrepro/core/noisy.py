"""The NoisyLinear family (Fortunato et al. 2018): one noise transform, two layouts.

- :class:`NoisyLinear`: one layer, noise drawn from a torch generator (the Atari networks);
  factorised (their DQN variant) or independent Gaussian (their A3C variant).
- :class:`EnsembleNoisyLinear`: E factorised layers as stacked weights (the gridworld's
  ensembles), noise set from outside from each seed's own stream.
"""

from __future__ import annotations

import math

import torch
from torch import nn
from torch.nn import functional as F


def uniform_stack(shape: tuple[int, ...], bound: float, gens: list[torch.Generator]
                  ) -> torch.Tensor:
    """Stack of U(-bound, bound) tensors, member k drawn from ``gens[k]``; shape (E, *shape)."""
    return torch.stack([(torch.rand(shape, generator=g) * 2 - 1) * bound for g in gens])


def factorised_noise(x: torch.Tensor) -> torch.Tensor:
    """f(x) = sign(x) sqrt(|x|), the factorised-Gaussian noise transform (Fortunato et al. 2018)."""
    return x.sign() * x.abs().sqrt()


class EnsembleNoisyLinear(nn.Module):
    """E factorised-Gaussian NoisyLinear layers (Fortunato et al. 2018, Sec. 3.2).

    w = mu_w + sigma_w * (f(eps_in) outer f(eps_out)), b = mu_b + sigma_b * f(eps_out), with
    mu ~ U(+-1/sqrt(in)) and sigma = sigma0 / sqrt(in). The noise is set from outside with
    :meth:`set_noise` (each seed draws its own); until then it is zero (the mean network).
    ``sigma0`` is one value, or one per member (a tuning grid over sigma_0).
    """

    def __init__(
        self, in_features: int, out_features: int, gens: list[torch.Generator],
        sigma0: float | list[float],
    ) -> None:
        super().__init__()
        e = len(gens)
        bound = 1.0 / math.sqrt(in_features)
        sigma0s = [sigma0] * e if isinstance(sigma0, (int, float)) else list(sigma0)
        sigma = torch.tensor([s / math.sqrt(in_features) for s in sigma0s]).view(e, 1, 1)
        self.in_features, self.out_features = in_features, out_features
        self.weight_mu = nn.Parameter(uniform_stack((in_features, out_features), bound, gens))
        self.weight_sigma = nn.Parameter(sigma.expand(e, in_features, out_features).clone())
        self.bias_mu = nn.Parameter(uniform_stack((1, out_features), bound, gens))
        self.bias_sigma = nn.Parameter(sigma.expand(e, 1, out_features).clone())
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

    @torch.no_grad()
    def reset_noise(self, generator: torch.Generator | None = None) -> None:
        dev = self.weight_mu.device
        if self.factorised:
            e_in = factorised_noise(torch.randn(self.in_features, generator=generator).to(dev))
            e_out = factorised_noise(torch.randn(self.out_features, generator=generator).to(dev))
            self.weight_eps.copy_(torch.outer(e_out, e_in))
            self.bias_eps.copy_(e_out)
        else:
            self.weight_eps.copy_(torch.randn(self.weight_eps.shape, generator=generator))
            self.bias_eps.copy_(torch.randn(self.bias_eps.shape, generator=generator))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        w = self.weight_mu + self.weight_sigma * self.weight_eps
        b = self.bias_mu + self.bias_sigma * self.bias_eps
        return F.linear(x, w, b)


def reset_noise(module: nn.Module, generator: torch.Generator | None = None) -> None:
    for m in module.modules():
        if isinstance(m, NoisyLinear):
            m.reset_noise(generator)
