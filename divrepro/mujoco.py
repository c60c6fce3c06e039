"""Sec. 4.4, MuJoCo: run one (task, method) cell of the DDPG family for a set of seeds."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import torch

import divrepro.envs  # noqa: F401  (registers the sparse tasks)
from divrepro import runs
from divrepro.ddpg import DDPGConfig, DDPGTrainer
from divrepro.device import resolve_device
from divrepro.errors import UserError
from divrepro.presets import learning_starts_for
from divrepro.resumable import (
    DEFAULT_CHECKPOINT_EVERY,
    finish_runs,
    run_seeds,
    train_resumable,
)
from divrepro.runs import SeedOutcome

SECTION = "mujoco"
# Thrower and Striker: gymnasium dropped them; ours are in divrepro/envs/arm_tasks.py.
TASKS = {
    "HalfCheetah": "HalfCheetah-v5",
    "Humanoid": "Humanoid-v5",
    "Pusher": "Pusher-v5",
    "Thrower": "divrepro/Thrower-v0",
    "Striker": "divrepro/Striker-v0",
    "SparseReacher": "divrepro/SparseReacher-v0",
    "SparseHalfCheetah": "divrepro/SparseHalfCheetah-v0",
}
PAPER_STEPS = {"SparseHalfCheetah": 200_000, "SparseReacher": 100_000}


def mujoco_steps(budget: str, task: str) -> int:
    """``paper``: 1M steps for the dense tasks, 200K SparseHalfCheetah, 100K SparseReacher.

    ``smoke`` (1,000 steps, one Thrower/Striker episode ten times over) only shows it runs."""
    if budget == "smoke":
        return 1_000
    if budget == "paper":
        return PAPER_STEPS.get(task, 1_000_000)
    raise UserError(f"unknown budget {budget!r}; choose smoke or paper")


def mujoco_config(method: str, budget: str, task: str, steps: int | None) -> DDPGConfig:
    total = steps if steps is not None else mujoco_steps(budget, task)
    return DDPGConfig(method=method, total_steps=total, learning_starts=learning_starts_for(total))


def run_spec(task: str, method: str, seed: int, budget: str, cfg: DDPGConfig) -> dict[str, Any]:
    return {"section": SECTION, "env": {"id": TASKS[task], "task": task}, "method": method,
            "seed": seed, "budget": budget, "agent": cfg.to_dict()}


def run_cell(
    runs_dir: Path, task: str, method: str, seeds: list[int], budget: str,
    steps: int | None = None, on_steps: Callable[[int], None] | None = None,
    checkpoint_every: int = DEFAULT_CHECKPOINT_EVERY, wait_for_lock: bool = True,
    log: Callable[[str], None] = lambda msg: None, device: str = "cpu",
) -> list[SeedOutcome]:
    """Train the unfinished seeds of one cell together, resumably (as gridworld.run_cell)."""
    if task not in TASKS:
        raise UserError(f"unknown task {task!r}; choose from {', '.join(TASKS)}")
    dev = resolve_device(device)
    cfg = mujoco_config(method, budget, task, steps)
    paths = {s: runs.seed_dir(runs_dir, SECTION, task, method, s) for s in seeds}
    specs = {s: run_spec(task, method, s, budget, cfg) for s in seeds}

    def train(mine: list[int]) -> list[SeedOutcome]:
        torch.set_num_threads(1)
        trainer = DDPGTrainer(cfg, lambda: gym.make(TASKS[task]), mine, device=dev)
        group = [paths[s] for s in mine]
        train_resumable(trainer, group, [specs[s] for s in mine],
                        f"{task} {method} seeds {mine}", checkpoint_every, on_steps, log)
        finish_runs(trainer, group, cfg.total_steps, len(mine))
        trainer.close()
        return [SeedOutcome(s, "trained", runs.last_ten_average(trainer.rows[k]), paths[s])
                for k, s in enumerate(mine)]

    return run_seeds(seeds, paths, specs, train, wait_for_lock=wait_for_lock)
