"""What two policies that learn nothing score: the yardstick for a learner's return.

``zero`` sends every action 0 (the arm holds still, the half-cheetah lies where it lands);
``uniform`` draws each action uniformly within the env's bounds. On our Thrower and Striker
no DDPG method ends above the do-nothing policy (REPRODUCE.md), which a learning curve alone
does not show. ``scripts/reference_returns.py`` writes them for the report's readers.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

POLICIES = ("zero", "uniform")


def episode_return(env: gym.Env, seed: int, policy: str, rng: np.random.Generator) -> float:
    """One episode's undiscounted return from ``env.reset(seed=seed)`` under ``policy``
    (one of POLICIES); ``rng`` draws the uniform policy's actions."""
    if policy not in POLICIES:
        raise ValueError(f"policy is one of {POLICIES}, not {policy!r}")
    env.reset(seed=seed)
    space = env.action_space
    ret, done = 0.0, False
    while not done:
        if policy == "zero":
            action = np.zeros(space.shape, dtype=space.dtype)
        else:
            action = rng.uniform(space.low, space.high).astype(space.dtype)
        _, reward, terminated, truncated, _ = env.step(action)
        ret, done = ret + float(reward), terminated or truncated
    return ret


def reference_returns(env: gym.Env, policy: str, episodes: int) -> np.ndarray:
    """(episodes,) returns of ``policy`` over reset seeds 0..episodes-1; the uniform policy's
    actions come from one generator seeded 0, so the figures are reproducible."""
    rng = np.random.default_rng(0)
    return np.array([episode_return(env, seed, policy, rng) for seed in range(episodes)])
