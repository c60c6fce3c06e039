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

from typing import Any

import gymnasium as gym
import numpy as np

REWARD_SETTINGS = ("sparse", "deceptive")
GOAL_REWARD = 1.0
DECEPTIVE_REWARD = 0.01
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


def reward_map(size: int, reward: str, goal: tuple[int, int] | None = None) -> np.ndarray:
    """The (size, size) float64 reward of entering each cell; nonzero cells end the episode.

    ``goal`` (row, col) moves the goal off its bottom-right corner (the baseline-gap study)."""
    if reward not in REWARD_SETTINGS:
        raise ValueError(f"reward must be one of {REWARD_SETTINGS}, got {reward!r}")
    if size < 2:
        raise ValueError(f"size must be at least 2, got {size}")
    grid = np.zeros((size, size), dtype=np.float64)
    if reward == "deceptive":
        lo, hi = deceptive_bounds(size)
        grid[lo:hi, lo:hi] = DECEPTIVE_REWARD
    row, col = goal if goal is not None else (size - 1, size - 1)
    if not (0 <= row < size and 0 <= col < size) or (row, col) == (0, 0):
        raise ValueError(f"goal must be a cell of the grid other than the start, got {goal}")
    grid[row, col] = GOAL_REWARD
    return grid


class VecGridworld:
    """``n`` independent gridworlds stepped at once in numpy; done envs reset automatically.

    It also keeps ``visits`` (n, size, size): how often each env entered each cell (the start
    counts at every reset), the data of Fig. 2. ``timeout_terminal`` reports the time limit as
    termination rather than truncation, as OpenAI Baselines (2018) saw time-outs, so a learner
    does not bootstrap past it.
    """

    def __init__(self, n: int, size: int, reward: str, max_steps: int | None = None,
                 goal: tuple[int, int] | None = None, timeout_terminal: bool = False) -> None:
        self.n, self.size, self.reward = n, size, reward
        self.max_steps = max_steps if max_steps is not None else default_max_steps(size)
        if self.max_steps < 1:
            raise ValueError(f"max_steps must be at least 1, got {self.max_steps}")
        self.rewards = reward_map(size, reward, goal)
        self.timeout_terminal = timeout_terminal
        self.pos = np.zeros((n, 2), dtype=np.int64)
        self.t = np.zeros(n, dtype=np.int64)
        self.visits = np.zeros((n, size, size), dtype=np.int64)
        self._rows = np.arange(n)

    def state(self) -> dict[str, np.ndarray]:
        """Per-env arrays (env on the first axis) to continue exactly where it stands."""
        return {"pos": self.pos.copy(), "t": self.t.copy(), "visits": self.visits.copy()}

    def load_state(self, state: dict[str, np.ndarray]) -> None:
        self.pos = np.array(state["pos"], dtype=np.int64)
        self.t = np.array(state["t"], dtype=np.int64)
        self.visits = np.array(state["visits"], dtype=np.int64)

    def reset(self) -> np.ndarray:
        self.pos[:] = 0
        self.t[:] = 0
        self.visits[:, 0, 0] += 1
        return self.pos.copy()

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Advance every env by one action.

        Returns (next_obs, reward, terminated, truncated, obs): ``next_obs`` is the true next
        state (for the replay), ``obs`` the state the agent acts from next (reset where done).
        """
        nxt = np.clip(self.pos + MOVES[actions], 0, self.size - 1)
        reward = self.rewards[nxt[:, 0], nxt[:, 1]]
        self.t += 1
        terminated = reward != 0.0
        truncated = ~terminated & (self.t >= self.max_steps)
        if self.timeout_terminal:
            terminated, truncated = terminated | truncated, np.zeros_like(truncated)
        self.visits[self._rows, nxt[:, 0], nxt[:, 1]] += 1
        done = terminated | truncated
        self.pos = nxt.copy()
        if done.any():
            self.pos[done] = 0
            self.t[done] = 0
            self.visits[self._rows[done], 0, 0] += 1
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
        img[self._vec.rewards == DECEPTIVE_REWARD] = (255, 200, 120)
        img[self.size - 1, self.size - 1] = (40, 160, 40)
        r, c = self._vec.pos[0]
        img[r, c] = (200, 30, 30)
        return img
