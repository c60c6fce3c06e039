"""Sec. 4.4, MuJoCo: run one (task, method) cell of the DDPG family for a set of seeds."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import torch

import divrepro.envs  # noqa: F401  (registers the sparse tasks)
from divrepro import locks, runs
from divrepro.ddpg import DDPGConfig, train_ddpg
from divrepro.errors import UserError

SECTION = "mujoco"
# Thrower and Striker (gymnasium dropped them) need MJCF models of their own: not built yet.
TASKS = {
    "HalfCheetah": "HalfCheetah-v5",
    "Humanoid": "Humanoid-v5",
    "Pusher": "Pusher-v5",
    "SparseReacher": "divrepro/SparseReacher-v0",
    "SparseHalfCheetah": "divrepro/SparseHalfCheetah-v0",
}
PAPER_STEPS = {"SparseHalfCheetah": 200_000, "SparseReacher": 100_000}


def mujoco_steps(budget: str, task: str) -> int:
    """``paper``: 1M steps for the dense tasks, 200K SparseHalfCheetah, 100K SparseReacher."""
    if budget == "smoke":
        return 2_000
    if budget == "paper":
        return PAPER_STEPS.get(task, 1_000_000)
    raise UserError(f"unknown budget {budget!r}; choose smoke or paper")


def mujoco_config(method: str, budget: str, task: str, steps: int | None) -> DDPGConfig:
    total = steps if steps is not None else mujoco_steps(budget, task)
    return DDPGConfig(method=method, total_steps=total,
                      learning_starts=1_000 if total >= 10_000 else max(1, total // 4))


def run_spec(task: str, method: str, seed: int, budget: str, cfg: DDPGConfig) -> dict[str, Any]:
    return {"section": SECTION, "env": {"id": TASKS[task], "task": task}, "method": method,
            "seed": seed, "budget": budget, "agent": cfg.to_dict()}


def run_cell(
    runs_dir: Path, task: str, method: str, seeds: list[int], budget: str,
    steps: int | None = None, on_steps: Callable[[int], None] | None = None,
) -> list[tuple[int, str, float | None]]:
    """Train the unfinished seeds of one cell together; returns (seed, status, last10)."""
    if task not in TASKS:
        raise UserError(f"unknown task {task!r}; choose from {', '.join(TASKS)} "
                        "(Thrower and Striker are not built yet)")
    cfg = mujoco_config(method, budget, task, steps)
    paths = {s: runs.seed_dir(runs_dir, SECTION, task, method, s) for s in seeds}
    specs = {s: run_spec(task, method, s, budget, cfg) for s in seeds}
    todo = [s for s in seeds if runs.run_status(paths[s], specs[s]) != "finished"]
    out: dict[int, tuple[int, str, float | None]] = {
        s: (s, "skipped", None) for s in seeds if s not in todo}
    if todo:
        with locks.locked([paths[s] for s in todo], wait=True):
            for s in todo:
                runs.write_config(paths[s], specs[s])
            torch.set_num_threads(1)
            start = time.perf_counter()
            report = (lambda k: on_steps(k * len(todo))) if on_steps is not None else None
            rows = train_ddpg(cfg, lambda: gym.make(TASKS[task]), todo, on_steps=report)
            wall = time.perf_counter() - start
            for k, s in enumerate(todo):
                runs.write_progress(paths[s], rows[k])
                runs.write_result(paths[s], rows[k], {
                    "steps": cfg.total_steps, "wall_time_s": round(wall, 2),
                    "batched_seeds": len(todo), "steps_per_s": round(cfg.total_steps / wall, 1)})
                out[s] = (s, "trained", runs.last_ten_average(rows[k]))
    return [out[s] for s in seeds]
