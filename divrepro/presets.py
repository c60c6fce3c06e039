"""Named budgets and per-section defaults (the paper's where it gives them; see REPRODUCE.md)."""

from __future__ import annotations

from divrepro.dqn import DQNConfig
from divrepro.errors import UserError

BUDGETS = ("smoke", "paper")
GRIDWORLD_SIZES = (50, 100, 200)
GRIDWORLD_METHODS = ("dqn", "noisy-dqn", "div-dqn")
GRIDWORLD_DEFAULT_SEEDS = 5


def gridworld_steps(budget: str, size: int) -> int:
    """Training env steps per seed: ``paper`` is 2,000 x size (the paper gives no budget)."""
    if budget == "smoke":
        return 2_000
    if budget == "paper":
        return 2_000 * size
    raise UserError(f"unknown budget {budget!r}; choose from {', '.join(BUDGETS)}")


def gridworld_config(method: str, budget: str, size: int, steps: int | None = None) -> DQNConfig:
    """The DQN configuration of one gridworld cell."""
    total = steps if steps is not None else gridworld_steps(budget, size)
    return DQNConfig(method=method, total_steps=total, learning_starts=learning_starts_for(total))


def learning_starts_for(total_steps: int) -> int:
    """Updates start after 1,000 steps (Baselines), or a quarter of a budget under 10,000."""
    return 1_000 if total_steps >= 10_000 else max(1, total_steps // 4)
