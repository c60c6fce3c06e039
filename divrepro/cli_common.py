"""Pieces the ``divrepro`` commands share: the stderr console, progress bars, seed lists."""

from __future__ import annotations

from pathlib import Path

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    ProgressColumn,
    Task,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.text import Text

from divrepro.errors import UserError

console = Console(stderr=True)


class RateColumn(ProgressColumn):
    """Env steps per second (summed over the seeds trained together)."""

    def render(self, task: Task) -> Text:
        speed = task.finished_speed or task.speed
        return Text("-- steps/s" if speed is None else f"{speed:,.0f} steps/s", style="cyan")


def make_progress() -> Progress:
    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        RateColumn(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=console,
        disable=not console.is_terminal,
    )


def resolve_seeds(seeds: int | None, seed: list[int] | None, default: int) -> list[int]:
    if seeds is not None and seed:
        raise UserError("give either --seeds N or --seed K (repeatable), not both")
    if seed:
        if any(s < 0 for s in seed):
            raise UserError("--seed values must be non-negative integers")
        return sorted(set(seed))
    n = default if seeds is None else seeds
    if n < 1:
        raise UserError(f"--seeds must be at least 1, got {n}")
    return list(range(n))


def gridworld_selection(
    size: list[int] | None, reward: str, method: list[str] | None, seeds: int | None,
    seed: list[int] | None, budget: str, steps: int | None, runs_dir: Path,
    obs: str = "scaled",
) -> tuple[list[int], list[str], list[str], list[int]]:
    """Validate the gridworld filters; refuse conflicting run directories before any training.

    Returns (sizes, rewards, methods, seeds).
    """
    from divrepro import gridworld as gw
    from divrepro import runs
    from divrepro.dqn import METHODS
    from divrepro.envs.gridworld import REWARD_SETTINGS
    from divrepro.presets import (
        BUDGETS,
        GRIDWORLD_DEFAULT_SEEDS,
        GRIDWORLD_METHODS,
        GRIDWORLD_SIZES,
    )

    sizes = size or list(GRIDWORLD_SIZES)
    for s in sizes:
        if s < 2:
            raise UserError(f"--size must be an integer of at least 2, got {s}")
    if reward != "both" and reward not in REWARD_SETTINGS:
        raise UserError(f"unknown --reward {reward!r}; choose sparse, deceptive or both")
    rewards = list(REWARD_SETTINGS) if reward == "both" else [reward]
    methods = method or list(GRIDWORLD_METHODS)
    for m in methods:
        if m not in METHODS:
            raise UserError(f"unknown --method {m!r}; choose from {', '.join(METHODS)}")
    if budget not in BUDGETS:
        raise UserError(f"unknown --budget {budget!r}; choose from {', '.join(BUDGETS)}")
    if steps is not None and steps < 1:
        raise UserError(f"--steps must be at least 1, got {steps}")
    if obs not in ("scaled", "raw"):
        raise UserError(f"unknown --obs {obs!r}; choose scaled or raw")
    seed_list = resolve_seeds(seeds, seed, GRIDWORLD_DEFAULT_SEEDS)
    runs.check_writable(runs_dir)
    for r in rewards:
        for s in sizes:
            for m in methods:
                cfg = gw.gridworld_config(m, budget, s, steps)
                for k in seed_list:
                    path = runs.seed_dir(runs_dir, gw.SECTION, gw.cell_name(r, s), m, k)
                    runs.run_status(path, gw.run_spec(r, s, m, k, budget, cfg, obs))
    return sizes, rewards, methods, seed_list
