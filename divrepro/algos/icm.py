"""Intrinsic Curiosity Module (Pathak et al. 2017), for Curiosity-DQN and Curiosity-A2C.

phi: 4 conv layers (32 filters, 3x3, stride 2, padding 1, ELU) -> 288 features on 42x42 frames
(ours: the 84x84 frames average-pooled to 42x42); inverse model [phi(s), phi(s')] -> 256 -> |A|;
forward model [phi(s), onehot(a)] -> 256 -> 288. For vector observations phi is a 64-unit MLP.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F

BETA = 0.2  # forward vs inverse loss weight
ETA = 0.01  # intrinsic reward scale (their PREDICTION_BETA)


def forward_loss(phi_next_hat: torch.Tensor, phi_next: torch.Tensor) -> torch.Tensor:
    """L_F = 1/2 ||phi_hat(s') - phi(s')||^2 per sample: (B, F) x2 -> (B,)."""
    return 0.5 * ((phi_next_hat - phi_next) ** 2).sum(dim=-1)


def intrinsic_reward(phi_next_hat: torch.Tensor, phi_next: torch.Tensor,
                     eta: float = ETA) -> torch.Tensor:
    """r^i = eta / 2 ||phi_hat(s') - phi(s')||^2: (B, F) x2 -> (B,)."""
    return eta * forward_loss(phi_next_hat, phi_next)


def inverse_loss(action_logits: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
    """L_I = cross-entropy of the inverse model's action prediction: (B, A), (B,) -> (B,)."""
    return F.cross_entropy(action_logits, actions, reduction="none")


def icm_loss(l_inverse: torch.Tensor, l_forward: torch.Tensor, beta: float = BETA) -> torch.Tensor:
    """(1 - beta) L_I + beta L_F, averaged over the batch."""
    return (1.0 - beta) * l_inverse.mean() + beta * l_forward.mean()


class ICM(nn.Module):
    def __init__(self, obs_shape: tuple[int, ...], n_actions: int) -> None:
        super().__init__()
        self.n_actions = n_actions
        if len(obs_shape) == 3:
            layers: list[nn.Module] = [nn.AvgPool2d(2)]
            channels = obs_shape[0]
            for _ in range(4):
                layers += [nn.Conv2d(channels, 32, 3, 2, 1), nn.ELU()]
                channels = 32
            self.phi = nn.Sequential(*layers, nn.Flatten())
            self.features = 32 * 3 * 3
            self.scale = 255.0
        else:
            self.phi = nn.Sequential(nn.Flatten(), nn.Linear(obs_shape[-1], 64), nn.ELU())
            self.features, self.scale = 64, 1.0
        self.inverse = nn.Sequential(nn.Linear(2 * self.features, 256), nn.ReLU(),
                                     nn.Linear(256, n_actions))
        self.forward_model = nn.Sequential(nn.Linear(self.features + n_actions, 256), nn.ReLU(),
                                           nn.Linear(256, self.features))

    def embed(self, obs: torch.Tensor) -> torch.Tensor:
        return self.phi(obs.float() / self.scale)

    def forward(self, obs: torch.Tensor, next_obs: torch.Tensor, actions: torch.Tensor
                ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(ICM loss, intrinsic reward (B,) detached, per-sample forward loss (B,))."""
        phi, phi_next = self.embed(obs), self.embed(next_obs)
        logits = self.inverse(torch.cat([phi, phi_next], dim=-1))
        onehot = F.one_hot(actions, self.n_actions).float()
        phi_next_hat = self.forward_model(torch.cat([phi, onehot], dim=-1))
        l_fwd = forward_loss(phi_next_hat, phi_next.detach())
        loss = icm_loss(inverse_loss(logits, actions), l_fwd)
        return loss, intrinsic_reward(phi_next_hat, phi_next).detach(), l_fwd
