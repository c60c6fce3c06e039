"""A DQN replay that stores each 84x84 frame once (Dopamine-style), not two stacks per transition.

Slot t holds the newest frame of the state s_t, the action, clipped reward and done flag taken
from it, Div-DQN's prior Q-values Q'(s_t, .) and a flag for an episode's first state. A state
is rebuilt from the last ``stack`` frames, zeroing those before its episode's first frame (as
the env does); s_{t+1} is slot t + 1's state. One million transitions of 84x84 uint8 take
7.06 GB for frames plus 18 floats of Q' each (72 MB).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch


class FrameReplay:
    def __init__(self, capacity: int, frame_shape: tuple[int, ...], stack: int, n_actions: int,
                 frame_dtype: Any = np.uint8) -> None:
        self.capacity, self.stack = capacity, stack
        self.frames = np.zeros((capacity, *frame_shape), dtype=frame_dtype)
        self.actions = np.zeros(capacity, dtype=np.int64)
        self.rewards = np.zeros(capacity, dtype=np.float32)
        self.dones = np.zeros(capacity, dtype=np.float32)
        self.first = np.zeros(capacity, dtype=bool)
        self.q_prior = np.zeros((capacity, n_actions), dtype=np.float32)
        self.ptr, self.size = 0, 0
        self._pending = False  # slot ptr - 1 awaits its action (the newest state)

    def add_state(self, obs: np.ndarray, first: bool) -> None:
        """Store the newest frame of s_t ((stack, *frame) obs); its action comes with record()."""
        self.frames[self.ptr] = obs[-1]
        self.first[self.ptr] = first
        self._pending = True

    def record(self, action: int, reward: float, done: bool, q_prior: np.ndarray) -> None:
        """What happened from the state added last: a_t, r_t, done_t, Q'(s_t, .)."""
        assert self._pending
        p = self.ptr
        self.actions[p], self.rewards[p], self.dones[p] = action, reward, float(done)
        self.q_prior[p] = q_prior
        self.ptr = (p + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)
        self._pending = False

    def _states(self, idx: np.ndarray) -> np.ndarray:
        """(B,) slots -> (B, stack, *frame): frames idx-stack+1..idx, zeroed before the episode."""
        offsets = np.arange(-self.stack + 1, 1)
        slots = (idx[:, None] + offsets[None, :]) % self.capacity
        out = self.frames[slots]
        # a frame is valid if no episode start lies after it, up to and including idx
        starts = self.first[slots]
        after = np.flip(np.cumsum(np.flip(starts[:, 1:], axis=1), axis=1), axis=1)
        invalid = np.concatenate([after > 0, np.zeros((len(idx), 1), dtype=bool)], axis=1)
        out[invalid] = 0
        return out

    def valid_indices(self) -> int:
        """How many transitions can be sampled (each needs its successor's frame stored)."""
        return max(self.size - 1, 0)

    def sample(self, rng: np.random.Generator, batch: int) -> dict[str, torch.Tensor]:
        """Uniform transitions, never the newest slot, as a one-seed batch with
        :class:`EnsembleReplay`'s keys: (1, B, ...) obs, actions, rewards, next_obs,
        terminated, q_prior."""
        n = self.valid_indices()
        newest = (self.ptr - 1) % self.capacity  # no successor stored yet
        oldest = (self.ptr - self.size) % self.capacity
        if self.size == self.capacity:  # the oldest slots' earlier frames are overwritten
            oldest, n = (oldest + self.stack - 1) % self.capacity, n - (self.stack - 1)
        idx = (oldest + rng.integers(0, n, size=batch)) % self.capacity
        assert not np.any(idx == newest)
        nxt = (idx + 1) % self.capacity
        out = {"obs": self._states(idx), "actions": self.actions[idx],
               "rewards": self.rewards[idx], "next_obs": self._states(nxt),
               "terminated": self.dones[idx], "q_prior": self.q_prior[idx]}
        return {k: torch.from_numpy(v).unsqueeze(0) for k, v in out.items()}

    _ARRAYS = ("frames", "actions", "rewards", "dones", "first", "q_prior")

    def state(self) -> dict[str, Any]:
        """Views of the slots written so far (the pending one included: add_state fills it
        before ``size`` counts it), the pointer, the fill level and the pending flag: an
        early checkpoint of a 1M-slot replay (7 GB of frames) holds what was stored."""
        written = self.capacity if self.size == self.capacity else self.size + self._pending
        return {**{k: getattr(self, k)[:written] for k in self._ARRAYS},
                "ptr": self.ptr, "size": self.size, "_pending": self._pending}

    def load_state(self, st: dict[str, Any]) -> None:
        for k in self._ARRAYS:
            if len(st[k]) == self.capacity:
                setattr(self, k, st[k])  # a full replay: keep the loaded arrays, no copy
            else:
                getattr(self, k)[: len(st[k])] = st[k]
        self.ptr, self.size, self._pending = int(st["ptr"]), int(st["size"]), bool(st["_pending"])
