"""What two policies that learn nothing score: the yardstick for a learner's return.

``zero`` sends every action 0 (the arm holds still, the half-cheetah lies where it lands);
``uniform`` draws each action uniformly within the env's bounds. On our Thrower and Striker
no DDPG method ends above the do-nothing policy (REPRODUCE.md), which a learning curve alone
does not show. ``scripts/reference_returns.py`` writes them for the report's readers.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from divrepro.core.errors import UserError

DO_NOTHING = "zero"
POLICIES = (DO_NOTHING, "uniform")


def episode_return(env: gym.Env, seed: int, policy: str, rng: np.random.Generator | None
                   ) -> float:
    """One episode's undiscounted return from ``env.reset(seed=seed)`` under ``policy``
    (one of POLICIES); ``rng`` draws the uniform policy's actions (unused, may be None, for
    the do-nothing policy)."""
    if policy not in POLICIES:
        raise ValueError(f"policy is one of {POLICIES}, not {policy!r}")
    env.reset(seed=seed)
    space = env.action_space
    ret, done = 0.0, False
    while not done:
        if policy == DO_NOTHING:
            action = np.zeros(space.shape, dtype=space.dtype)
        else:
            assert rng is not None, "the uniform policy draws from rng"
            action = rng.uniform(space.low, space.high).astype(space.dtype)
        _, reward, terminated, truncated, _ = env.step(action)
        ret, done = ret + float(reward), terminated or truncated
    return ret


def reference_returns(env: gym.Env, policy: str, episodes: int) -> np.ndarray:
    """(episodes,) returns of ``policy`` over reset seeds 0..episodes-1; the uniform policy's
    actions come from one generator seeded 0, so the figures are reproducible."""
    rng = np.random.default_rng(0)
    return np.array([episode_return(env, seed, policy, rng) for seed in range(episodes)])


def write_references(path: Path, table: dict[str, dict[str, dict[str, float]]],
                     numerics: dict[str, Any]) -> None:
    """Write ``table`` (task -> policy -> {"mean", "median", "min", "max", "episodes"}) and
    the CPU's numerics record as the JSON that :func:`do_nothing_returns` reads."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"returns": table, "numerics": numerics}, indent=1) + "\n")


def do_nothing_returns(path: Path) -> dict[str, float]:
    """task -> the do-nothing policy's mean episode return, from :func:`write_references`'
    JSON; a file that is not one is a one-line UserError."""
    try:
        table = json.loads(Path(path).read_text())["returns"]
        out = {task: float(row[DO_NOTHING]["mean"]) for task, row in table.items()}
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as e:
        raise UserError(f"--references {path}: not a reference_returns.py file ({e!r})") from e
    if not out:
        raise UserError(f"--references {path}: it holds no task")
    return out
