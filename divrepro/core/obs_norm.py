"""Observation normalisation as OpenAI Baselines' DDPG did it (``normalize_observations``):
per member, a running mean and standard deviation of every observation stored, the network
input clip((x - mean) / std, -5, 5).

Baselines' RunningMeanStd (``baselines/common/mpi_running_mean_std.py``) starts its sums at
sum = 0, sum of squares = count = 1e-2 and floors the variance at 1e-2; so does this one.
Sums are float64 (members may run for millions of steps); the network sees float32.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

EPSILON = 1e-2
CLIP = 5.0


class RunningObsNorm:
    """E members' statistics: update with (E, D) observations, normalise (E, B, D) tensors."""

    def __init__(self, n: int, dim: int, device: torch.device | str = "cpu") -> None:
        self.device = torch.device(device)
        self.sum = np.zeros((n, dim))
        self.sumsq = np.full((n, dim), EPSILON)
        self.count = np.full((n, 1), EPSILON)
        self._refresh()

    def _refresh(self) -> None:
        mean = self.sum / self.count
        std = np.sqrt(np.maximum(self.sumsq / self.count - mean ** 2, EPSILON))
        # (E, 1, D): broadcast over a batch of B observations per member
        self.mean = torch.as_tensor(mean[:, None], dtype=torch.float32, device=self.device)
        self.std = torch.as_tensor(std[:, None], dtype=torch.float32, device=self.device)

    def update(self, obs: np.ndarray) -> None:
        """One observation per member: (E, D)."""
        x = np.asarray(obs, dtype=np.float64)
        self.sum += x
        self.sumsq += x * x
        self.count += 1.0
        self._refresh()

    def __call__(self, x: torch.Tensor) -> torch.Tensor:
        return torch.clamp((x - self.mean) / self.std, -CLIP, CLIP)

    def state(self) -> dict[str, Any]:
        return {"obs_sum": self.sum.copy(), "obs_sumsq": self.sumsq.copy(),
                "obs_count": self.count.copy()}

    def load(self, st: dict[str, Any]) -> None:
        self.sum = np.array(st["obs_sum"], dtype=np.float64)
        self.sumsq = np.array(st["obs_sumsq"], dtype=np.float64)
        self.count = np.array(st["obs_count"], dtype=np.float64)
        self._refresh()
