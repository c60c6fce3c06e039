"""Atari environments: ale-py's C++ ``AtariVectorEnv`` does the standard DQN preprocessing.

84x84 greyscale, frame skip 4 with a max over the last two frames, 4 stacked frames (zeros
before an episode's first frame), up to 30 no-op starts, FIRE on reset where the game needs it,
no sticky actions (repeat_action_probability 0: the paper's Baselines used the NoFrameskip-v4
games), full games (no episode end on a life loss: the learners treat a life loss as terminal
themselves), rewards unclipped here (the learners clip them for training and log the raw
returns). Autoreset is SAME_STEP: when an episode ends the observation returned is the next
episode's first. The same interface wraps CartPole-v1 for the learning checks.
"""

from __future__ import annotations

import os
from typing import Any

import gymnasium as gym
import numpy as np

from divrepro.core.errors import UserError

GAMES = {
    "Freeway": "freeway", "Venture": "venture", "MontezumaRevenge": "montezuma_revenge",
    "Alien": "alien", "Qbert": "qbert", "Frostbite": "frostbite", "Enduro": "enduro",
    "BankHeist": "bank_heist",
}
FRAME_SKIP = 4
STACK = 4
STICKY_ACTIONS = 0.0  # repeat_action_probability: the NoFrameskip-v4 games of 2018
CARTPOLE = "CartPole-v1"
# everything AtariVectorEnv is given besides the game and the number of envs: the one home
# of the frame conventions (sections/atari.env_spec records the ones a run's config names)
ALE_SETTINGS: dict[str, Any] = {
    "repeat_action_probability": STICKY_ACTIONS, "frameskip": FRAME_SKIP, "stack_num": STACK,
    "img_height": 84, "img_width": 84, "grayscale": True, "maxpool": True, "noop_max": 30,
    "episodic_life": False, "reward_clipping": False, "use_fire_reset": True,
    "autoreset_mode": "SameStep"}


def make_env(game: str, num_envs: int) -> gym.vector.VectorEnv:
    """``num_envs`` copies of ``game`` (a key of GAMES, or CartPole-v1), not yet reset: the
    caller resets it with its seed (the trainers do, with theirs). One reset, not two: a reset
    of 16 ALE games costs about 6 s on a 2-core AVX2 EPYC, and a seeded reset leaves every game
    as that seed makes it whatever came before."""
    if game == CARTPOLE:
        env: gym.vector.VectorEnv = gym.vector.SyncVectorEnv(
            [lambda: gym.make(CARTPOLE) for _ in range(num_envs)],
            autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
    elif game in GAMES:
        from ale_py.vector_env import AtariVectorEnv

        env = AtariVectorEnv(GAMES[game], num_envs,
                             num_threads=min(num_envs, os.cpu_count() or 1), **ALE_SETTINGS)
    else:
        raise UserError(f"unknown game {game!r}; choose from {', '.join(GAMES)}")
    return env


def obs_shape(env: gym.vector.VectorEnv) -> tuple[int, ...]:
    """(stack, 84, 84) frames, or (1, D) for vector observations."""
    shape = env.single_observation_space.shape
    return tuple(shape) if len(shape) == 3 else (1, *shape)


def as_batch(obs: np.ndarray) -> np.ndarray:
    """Observations as (N, *obs_shape): vector ones gain a stack axis of 1."""
    return obs if obs.ndim == 4 else obs[:, None, :]


class EpisodeTracker:
    """Unclipped episode returns and lengths across lives, and life losses, per env."""

    def __init__(self, num_envs: int) -> None:
        self.ret, self.len = np.zeros(num_envs), np.zeros(num_envs, dtype=np.int64)
        self.lives: np.ndarray | None = None

    def step(self, reward: np.ndarray, done: np.ndarray, info: dict[str, Any]
             ) -> tuple[np.ndarray, list[tuple[int, float, int]]]:
        """(life_lost (N,) bool, [(env, return, length)] of the episodes that ended)."""
        self.ret += reward
        self.len += 1
        lives = np.asarray(info.get("lives", np.zeros(len(reward))))
        lost = (np.zeros(len(reward), dtype=bool) if self.lives is None
                else (lives < self.lives) & ~done)
        self.lives = lives
        ended = [(int(k), float(self.ret[k]), int(self.len[k])) for k in np.flatnonzero(done)]
        self.ret[done], self.len[done] = 0.0, 0
        return lost, ended
