"""The huge gridworld of Sec. 4.1 (Fig. 1), as a gymnasium env and as a numpy vector env.

Layout: the agent starts at the top-left cell (0, 0); the goal (reward 1) is the bottom-right cell.
In the deceptive setting the central block (rows and columns in [0.2 size, 0.8 size), the middle
60% of each side, as in the paper's 10x10 schematic) holds small rewards of 0.01, not the 0.001 of
the main text: Table 1's entries are ten-episode means, and 0.604 = (6 x 1 + 4 x 0.01) / 10 and
0.208 = (2 x 1 + 8 x 0.01) / 10 only add up with 0.01, as Fig. 1's legend says (REPRODUCE.md).
Every reward ends the episode. The observation is the agent's absolute coordinate (row, col).
Actions: 0 north, 1 south, 2 west, 3 east; moving into a wall leaves the agent in place.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np

REWARD_SETTINGS = ("sparse", "deceptive")
GOAL_REWARD = 1.0
DECEPTIVE_REWARD = 0.01
EMPTY, DECEPTIVE, GOAL = 0, 1, 2  # the kinds of cell (cell_kinds)
KIND_REWARD = np.array([0.0, DECEPTIVE_REWARD, GOAL_REWARD])  # reward of entering each kind
# (d_row, d_col) for north, south, west, east.
MOVES = np.array([[-1, 0], [1, 0], [0, -1], [0, 1]], dtype=np.int64)


def default_max_steps(size: int) -> int:
    """Episode time limit: 4 * size, about twice the shortest path to the goal (2 size - 2)."""
    return 4 * size


def deceptive_bounds(size: int) -> tuple[int, int]:
    """Half-open [lo, hi) row/column range of the deceptive block: the middle 60% of each side."""
    lo = int(np.floor(0.2 * size))
    hi = int(np.ceil(0.8 * size))
    return lo, hi


def cell_kinds(size: int, reward: str, goal: tuple[int, int] | None = None) -> np.ndarray:
    """The (size, size) uint8 kind of each cell: EMPTY, DECEPTIVE or GOAL (one byte a cell).

    ``goal`` (row, col) moves the goal off its bottom-right corner (the baseline-gap study)."""
    if reward not in REWARD_SETTINGS:
        raise ValueError(f"reward must be one of {REWARD_SETTINGS}, got {reward!r}")
    check_size(size)
    grid = np.zeros((size, size), dtype=np.uint8)
    if reward == "deceptive":
        lo, hi = deceptive_bounds(size)
        grid[lo:hi, lo:hi] = DECEPTIVE
    row, col = goal if goal is not None else (size - 1, size - 1)
    if not (0 <= row < size and 0 <= col < size) or (row, col) == (0, 0):
        raise ValueError(f"goal must be a cell of the grid other than the start, got {goal}")
    grid[row, col] = GOAL
    return grid


def reward_map(size: int, reward: str, goal: tuple[int, int] | None = None) -> np.ndarray:
    """The (size, size) float64 reward of entering each cell; nonzero cells end the episode."""
    return KIND_REWARD[cell_kinds(size, reward, goal)]


def grid_bytes(size: int) -> int:
    """Memory a run holds per grid that grows with size: one byte per cell (cell_kinds)."""
    return size * size


def physical_memory() -> int:
    """This machine's memory in bytes."""
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def check_size(size: int, memory: int | None = None) -> None:
    """Raise ValueError, with the memory it would need, for a side length whose grid would
    take more than a quarter of the machine's memory (the rest is for the replay, the networks
    and whatever else runs)."""
    if size < 2:
        raise ValueError(f"size must be at least 2, got {size}")
    memory = physical_memory() if memory is None else memory
    if grid_bytes(size) > memory // 4:
        largest = math.isqrt(memory // 4)
        raise ValueError(
            f"size {size:,} needs {_gib(grid_bytes(size))} for the grid (one byte per cell); "
            f"this machine has {_gib(memory)} of memory, so sizes up to {largest:,} fit")


def _gib(n: int) -> str:
    return f"{n / 2**30:,.1f} GiB"


class VisitCounts:
    """How often each of ``n`` envs entered each cell, stored by the cells visited (not N^2):
    a step records each env's flat cell id in a buffer, folded every ``chunk`` steps into
    sorted (cells, counts) arrays per env. The start cell of every episode counts once."""

    def __init__(self, n: int, size: int, chunk: int = 4096) -> None:
        self.n, self.size, self.chunk = n, size, chunk
        self.cells = [np.zeros(0, dtype=np.int64) for _ in range(n)]
        self.counts = [np.zeros(0, dtype=np.int64) for _ in range(n)]
        self.starts = np.zeros(n, dtype=np.int64)  # visits of the start cell (0, 0) by resets
        self._buf = np.empty((chunk, n), dtype=np.int64)
        self._pos = 0

    def add(self, cells: np.ndarray) -> None:
        """One step: the (n, 2) cells the envs entered."""
        self._buf[self._pos] = cells[:, 0] * self.size + cells[:, 1]
        self._pos += 1
        if self._pos == self.chunk:
            self.fold()

    def fold(self) -> None:
        """Merge the buffered steps and the reset counts into each env's (cells, counts)."""
        if self._pos == 0 and not self.starts.any():
            return  # nothing new since the last fold
        for k in range(self.n):
            ids = np.concatenate([self.cells[k], self._buf[: self._pos, k], [0]])
            weights = np.concatenate([self.counts[k], np.ones(self._pos, dtype=np.int64),
                                      [self.starts[k]]])
            cells, inverse = np.unique(ids, return_inverse=True)
            counts = np.bincount(inverse, weights=weights).astype(np.int64)
            keep = counts > 0
            self.cells[k], self.counts[k] = cells[keep], counts[keep]
        self.starts[:] = 0
        self._pos = 0

    def sparse(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Env ``k``'s visited cells (flat ids row * size + col, sorted) and their counts."""
        self.fold()
        return self.cells[k].copy(), self.counts[k].copy()

    def dense(self, k: int) -> np.ndarray:
        """Env ``k``'s counts as a (size, size) int64 array (small grids: tests, figures)."""
        cells, counts = self.sparse(k)
        out = np.zeros(self.size * self.size, dtype=np.int64)
        out[cells] = counts
        return out.reshape(self.size, self.size)

    def state(self) -> dict[str, list[np.ndarray]]:
        self.fold()
        return {"cells": [c.copy() for c in self.cells], "counts": [c.copy() for c in self.counts]}

    def load_state(self, state: dict[str, Any]) -> None:
        if "visits" in state:  # a checkpoint from before sparse counts: dense (n, size, size)
            dense = np.asarray(state["visits"], dtype=np.int64).reshape(self.n, -1)
            self.cells = [np.flatnonzero(d).astype(np.int64) for d in dense]
            self.counts = [d[c] for d, c in zip(dense, self.cells)]
        else:
            self.cells = [np.asarray(c, dtype=np.int64) for c in state["cells"]]
            self.counts = [np.asarray(c, dtype=np.int64) for c in state["counts"]]
        self.starts[:] = 0
        self._pos = 0


class VecGridworld:
    """``n`` independent gridworlds stepped at once in numpy; done envs reset automatically.

    It also keeps ``visits`` (:class:`VisitCounts`): how often each env entered each cell (the
    start counts at every reset), the data of Fig. 2. The grid itself is one byte per cell
    (:func:`grid_bytes`). ``timeout_terminal`` reports the time limit as termination rather than
    truncation, as OpenAI Baselines (2018) saw time-outs, so a learner does not bootstrap past
    it.

    ``reward``: one layout (sparse or deceptive) for every env, or one per env, so that the
    sparse and deceptive cells of one size train as members of one ensemble; an env steps the
    same either way (its reward is read from its own layout).
    """

    def __init__(self, n: int, size: int, reward: str | Sequence[str],
                 max_steps: int | None = None, goal: tuple[int, int] | None = None,
                 timeout_terminal: bool = False) -> None:
        self.n, self.size, self.reward = n, size, reward
        self.max_steps = max_steps if max_steps is not None else default_max_steps(size)
        if self.max_steps < 1:
            raise ValueError(f"max_steps must be at least 1, got {self.max_steps}")
        if isinstance(reward, str):
            self.cell_kind = cell_kinds(size, reward, goal)
            self._layout = None
        else:
            if len(reward) != n:
                raise ValueError(f"{len(reward)} reward layouts for {n} envs")
            names = sorted(set(reward))
            self._kinds = np.stack([cell_kinds(size, r, goal) for r in names])  # (L, S, S)
            self._layout = np.array([names.index(r) for r in reward])  # (n,)
            self.cell_kind = self._kinds[0] if len(names) == 1 else None
        self.timeout_terminal = timeout_terminal
        self.pos = np.zeros((n, 2), dtype=np.int64)
        self.t = np.zeros(n, dtype=np.int64)
        self.visits = VisitCounts(n, size)
        self._rows = np.arange(n)

    @property
    def rewards(self) -> np.ndarray:
        """The (size, size) float64 reward of entering each cell (one layout for all envs)."""
        if self.cell_kind is None:
            raise ValueError("the envs have layouts of their own")
        return KIND_REWARD[self.cell_kind]

    def state(self) -> dict[str, Any]:
        """Per-env arrays (env on the first axis) to continue exactly where it stands."""
        return {"pos": self.pos.copy(), "t": self.t.copy(), **self.visits.state()}

    def load_state(self, state: dict[str, Any]) -> None:
        self.pos = np.array(state["pos"], dtype=np.int64)
        self.t = np.array(state["t"], dtype=np.int64)
        self.visits.load_state(state)

    def reset(self) -> np.ndarray:
        self.pos[:] = 0
        self.t[:] = 0
        self.visits.starts += 1
        return self.pos.copy()

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Advance every env by one action.

        Returns (next_obs, reward, terminated, truncated, obs): ``next_obs`` is the true next
        state (for the replay), ``obs`` the state the agent acts from next (reset where done).
        """
        nxt = np.clip(self.pos + MOVES[actions], 0, self.size - 1)
        if self._layout is None:
            reward = KIND_REWARD[self.cell_kind[nxt[:, 0], nxt[:, 1]]]
        else:
            reward = KIND_REWARD[self._kinds[self._layout, nxt[:, 0], nxt[:, 1]]]
        self.t += 1
        terminated = reward != 0.0
        truncated = ~terminated & (self.t >= self.max_steps)
        if self.timeout_terminal:
            terminated, truncated = terminated | truncated, np.zeros_like(truncated)
        self.visits.add(nxt)
        done = terminated | truncated
        self.pos = nxt.copy()
        if done.any():
            self.pos[done] = 0
            self.t[done] = 0
            self.visits.starts[done] += 1
        return nxt, reward, terminated, truncated, self.pos.copy()


class GridworldEnv(gym.Env):
    """Single gridworld with the gymnasium API (registered as ``divrepro/Gridworld-v0``)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(
        self,
        size: int = 50,
        reward: str = "sparse",
        max_steps: int | None = None,
        render_mode: str | None = None,
        goal: tuple[int, int] | None = None,
        timeout_terminal: bool = False,
    ) -> None:
        self._vec = VecGridworld(1, size, reward, max_steps, goal, timeout_terminal)
        self.size, self.reward_setting = size, reward
        self.max_steps = self._vec.max_steps
        self.observation_space = gym.spaces.Box(0, size - 1, shape=(2,), dtype=np.int64)
        self.action_space = gym.spaces.Discrete(4)
        self.render_mode = render_mode

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        return self._vec.reset()[0], {}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        nxt, reward, terminated, truncated, _ = self._vec.step(np.array([int(action)]))
        if terminated[0] or truncated[0]:
            # keep the terminal position observable until the caller resets
            self._vec.pos[0] = nxt[0]
        return nxt[0].copy(), float(reward[0]), bool(terminated[0]), bool(truncated[0]), {}

    def render(self) -> np.ndarray:
        img = np.full((self.size, self.size, 3), 255, dtype=np.uint8)
        img[self._vec.cell_kind == DECEPTIVE] = (255, 200, 120)
        img[self._vec.cell_kind == GOAL] = (40, 160, 40)
        r, c = self._vec.pos[0]
        img[r, c] = (200, 30, 30)
        return img
