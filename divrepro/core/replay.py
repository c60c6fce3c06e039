"""Experience replay Z for E seeds stepped in lockstep, with the past Q-values Q'(s, .) (Sec. 3.1).

All seeds add one transition per step, so they share the write pointer and the fill level; each
seed samples its own indices from its own random stream.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch


def replay_bytes(capacity: int, obs_dim: int, n_actions: int = 0, action_dim: int = 0) -> int:
    """The bytes one member's :class:`EnsembleReplay` holds (its arrays, full or not)."""
    action = 4 * action_dim if action_dim else 8
    return capacity * (4 * 2 * obs_dim + action + 4 + 4 + 4 * n_actions)


class EnsembleReplay:
    """Ring buffers of shape (E, capacity, ...) in numpy; samples come back as torch tensors."""

    FIELDS = ("obs", "actions", "rewards", "next_obs", "terminated", "q_prior")

    def __init__(
        self, n: int, capacity: int, obs_dim: int, n_actions: int = 0, action_dim: int = 0
    ) -> None:
        """Discrete actions with Q' of ``n_actions`` values, or continuous ``action_dim`` ones.

        For continuous actions the stored action is itself the prior a' of Eq. (6).
        """
        self.n, self.capacity = n, capacity
        self.obs = np.zeros((n, capacity, obs_dim), dtype=np.float32)
        self.next_obs = np.zeros((n, capacity, obs_dim), dtype=np.float32)
        if action_dim:
            self.actions = np.zeros((n, capacity, action_dim), dtype=np.float32)
        else:
            self.actions = np.zeros((n, capacity), dtype=np.int64)
        self.rewards = np.zeros((n, capacity), dtype=np.float32)
        self.terminated = np.zeros((n, capacity), dtype=np.float32)
        self.q_prior = np.zeros((n, capacity, n_actions), dtype=np.float32)
        self.ptr = 0
        self.size = 0
        self._rows = np.arange(n)[:, None]

    def add(
        self,
        obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        next_obs: np.ndarray,
        terminated: np.ndarray,
        q_prior: np.ndarray | None = None,
    ) -> None:
        """Store one transition per seed; ``q_prior`` (E, A) is Q(s, .) at storing time (Q')."""
        i = self.ptr
        self.obs[:, i] = obs
        self.actions[:, i] = action
        self.rewards[:, i] = reward
        self.next_obs[:, i] = next_obs
        self.terminated[:, i] = terminated
        if q_prior is not None:
            self.q_prior[:, i] = q_prior
        self.ptr = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, uniforms: np.ndarray) -> dict[str, torch.Tensor]:
        """Uniform sampling U(Z): ``uniforms`` (E, B) in [0, 1) become indices (E, B)."""
        idx = np.minimum((uniforms * self.size).astype(np.int64), self.size - 1)
        # one flat index into (E * capacity, ...) views and np.take: the same rows as
        # arr[rows, idx], about 5x faster than six two-axis fancy indexings at 64 members
        flat = (self._rows * self.capacity + idx).ravel()
        out = {}
        for name in self.FIELDS:
            arr = getattr(self, name)
            rest = arr.shape[2:]
            got = arr.reshape(self.n * self.capacity, *rest).take(flat, axis=0)
            out[name] = torch.from_numpy(got.reshape(*idx.shape, *rest))
        return out

    def state(self) -> dict[str, Any]:
        """The pointer, the fill level and views of the filled rows, (E, size, ...): rows past
        ``size`` have never been written, and a checkpoint of a 1M-row replay early in a run
        would otherwise hold every row."""
        return {"ptr": self.ptr, "size": self.size,
                **{k: getattr(self, k)[:, : self.size] for k in self.FIELDS}}

    def load_state(self, state: dict[str, Any]) -> None:
        for key, value in state.items():
            if isinstance(value, np.ndarray):
                getattr(self, key)[:, : value.shape[1]] = value
        self.ptr, self.size = int(state["ptr"]), int(state["size"])
