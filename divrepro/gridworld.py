"""Sec. 4.2, the huge gridworld: run one (reward, size, method) cell for a set of seeds."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from divrepro import runs
from divrepro.dqn import DQNConfig, train_dqn
from divrepro.envs.gridworld import VecGridworld, default_max_steps
from divrepro.presets import gridworld_config

SECTION = "gridworld"


def cell_name(reward: str, size: int) -> str:
    return f"{reward}-{size}"


def encode_coordinates(size: int) -> Callable[[np.ndarray], np.ndarray]:
    """Network input: the absolute coordinate scaled from [0, size - 1] to [-1, 1]."""
    scale = 2.0 / (size - 1)

    def encode(obs: np.ndarray) -> np.ndarray:
        return (obs.astype(np.float32) * np.float32(scale)) - np.float32(1.0)

    return encode


def run_spec(
    reward: str, size: int, method: str, seed: int, budget: str, cfg: DQNConfig
) -> dict[str, Any]:
    """Everything that determines a run's result: what config.json's ``run`` holds."""
    return {
        "section": SECTION,
        "env": {"id": "divrepro/Gridworld-v0", "reward": reward, "size": size,
                "max_steps": default_max_steps(size)},
        "method": method,
        "seed": seed,
        "budget": budget,
        "agent": cfg.to_dict(),
    }


@dataclass
class SeedOutcome:
    seed: int
    status: str  # "trained" or "skipped"
    last10: float | None
    path: Path


def run_cell(
    runs_dir: Path,
    reward: str,
    size: int,
    method: str,
    seeds: list[int],
    budget: str,
    steps: int | None = None,
    batch: bool = True,
    on_steps: Callable[[int], None] | None = None,
) -> list[SeedOutcome]:
    """Train the unfinished seeds of one cell (together when ``batch``) and write their runs.

    Finished runs are skipped; a directory with a different config raises UserError before
    anything is trained. ``on_steps(k)`` reports progress in env steps (summed over seeds).
    """
    cfg = gridworld_config(method, budget, size, steps)
    cell = cell_name(reward, size)
    todo: list[int] = []
    outcomes: dict[int, SeedOutcome] = {}
    for seed in seeds:
        path = runs.seed_dir(runs_dir, SECTION, cell, method, seed)
        status = runs.run_status(path, run_spec(reward, size, method, seed, budget, cfg))
        if status == "finished":
            outcomes[seed] = SeedOutcome(seed, "skipped", _read_last10(path), path)
        else:
            todo.append(seed)
    groups = [todo] if batch and todo else [[s] for s in todo]
    for group in groups:
        for seed, outcome in zip(group, train_group(runs_dir, reward, size, method, group,
                                                    budget, cfg, on_steps)):
            outcomes[seed] = outcome
    return [outcomes[s] for s in seeds]


def train_group(
    runs_dir: Path,
    reward: str,
    size: int,
    method: str,
    seeds: list[int],
    budget: str,
    cfg: DQNConfig,
    on_steps: Callable[[int], None] | None = None,
) -> list[SeedOutcome]:
    """Train ``seeds`` as one ensemble and write each seed's run directory."""
    cell = cell_name(reward, size)
    paths = [runs.seed_dir(runs_dir, SECTION, cell, method, s) for s in seeds]
    for seed, path in zip(seeds, paths):
        runs.write_config(path, run_spec(reward, size, method, seed, budget, cfg))
    env = VecGridworld(len(seeds), size, reward)
    torch.set_num_threads(1)
    start = time.perf_counter()
    report = (lambda k: on_steps(k * len(seeds))) if on_steps is not None else None
    rows = train_dqn(cfg, env, seeds, encode_coordinates(size), 2, 4, on_steps=report)
    wall = time.perf_counter() - start
    outcomes = []
    for k, (seed, path) in enumerate(zip(seeds, paths)):
        runs.write_progress(path, rows[k])
        runs.atomic_save_npy(path / "visits.npy", env.visits[k])
        runs.write_result(path, rows[k], {
            "steps": cfg.total_steps,
            "wall_time_s": round(wall, 2),
            "batched_seeds": len(seeds),
            "steps_per_s": round(cfg.total_steps / wall, 1),
        })
        outcomes.append(SeedOutcome(seed, "trained", runs.last_ten_average(rows[k]), path))
    return outcomes


def _read_last10(path: Path) -> float | None:
    import json

    return json.loads((path / "result.json").read_text()).get("last10_return")
