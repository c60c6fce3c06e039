"""Sec. 4.2, the huge gridworld: run one (reward, size, method) cell for a set of seeds."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch

from divrepro import runs
from divrepro.dqn import DQNConfig, DQNTrainer
from divrepro.envs.gridworld import VecGridworld, default_max_steps
from divrepro.errors import UserError
from divrepro.presets import gridworld_config
from divrepro.resumable import (
    DEFAULT_CHECKPOINT_EVERY,
    finish_runs,
    run_seeds,
    train_resumable,
)
from divrepro.runs import SeedOutcome

SECTION = "gridworld"


def cell_name(reward: str, size: int) -> str:
    return f"{reward}-{size}"


def encode_coordinates(size: int) -> Callable[[np.ndarray], np.ndarray]:
    """Network input: the absolute coordinate scaled from [0, size - 1] to [-1, 1]."""
    scale = 2.0 / (size - 1)

    def encode(obs: np.ndarray) -> np.ndarray:
        return (obs.astype(np.float32) * np.float32(scale)) - np.float32(1.0)

    return encode


def encoder(obs: str, size: int) -> Callable[[np.ndarray], np.ndarray]:
    """``scaled`` (the default): coordinates in [-1, 1]; ``raw``: the coordinates as they are."""
    if obs == "scaled":
        return encode_coordinates(size)
    if obs == "raw":
        return lambda o: o.astype(np.float32)
    raise UserError(f"unknown observation encoding {obs!r}; choose scaled or raw")


def run_spec(
    reward: str, size: int, method: str, seed: int, budget: str, cfg: DQNConfig,
    obs: str = "scaled",
) -> dict[str, Any]:
    """Everything that determines a run's result: what config.json's ``run`` holds.

    The network-input encoding is recorded only when it is not the default (``scaled``), so
    configurations written before the option existed still match.
    """
    env = {"id": "divrepro/Gridworld-v0", "reward": reward, "size": size,
           "max_steps": default_max_steps(size)}
    if obs != "scaled":
        env["obs"] = obs
    return {
        "section": SECTION,
        "env": env,
        "method": method,
        "seed": seed,
        "budget": budget,
        "agent": cfg.to_dict(),
    }


def _stderr(msg: str) -> None:
    print(f"divrepro: {msg}", file=sys.stderr, flush=True)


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
    checkpoint_every: int = DEFAULT_CHECKPOINT_EVERY,
    wait_for_lock: bool = True,
    log: Callable[[str], None] = _stderr,
    obs: str = "scaled",
) -> list[SeedOutcome]:
    """Train the unfinished seeds of one cell (together when ``batch``) and write their runs.

    Finished runs are skipped; a directory with a different config raises UserError before
    anything is trained; a partial run resumes from its checkpoint. Runs locked by another
    process are waited for (``wait_for_lock``) or reported "busy". ``on_steps(k)`` reports
    progress in env steps summed over seeds.
    """
    cfg = gridworld_config(method, budget, size, steps)
    cell = cell_name(reward, size)
    specs = {s: run_spec(reward, size, method, s, budget, cfg, obs) for s in seeds}
    paths = {s: runs.seed_dir(runs_dir, SECTION, cell, method, s) for s in seeds}
    return run_seeds(
        seeds, paths, specs, batch=batch, wait_for_lock=wait_for_lock,
        train=lambda mine: train_group(runs_dir, reward, size, method, mine, budget, cfg,
                                       on_steps, checkpoint_every, log, obs))


def train_group(
    runs_dir: Path,
    reward: str,
    size: int,
    method: str,
    seeds: list[int],
    budget: str,
    cfg: DQNConfig,
    on_steps: Callable[[int], None] | None = None,
    checkpoint_every: int = DEFAULT_CHECKPOINT_EVERY,
    log: Callable[[str], None] = _stderr,
    obs: str = "scaled",
) -> list[SeedOutcome]:
    """Train ``seeds`` as one ensemble, checkpointing, and write each seed's run directory.

    The caller holds the seeds' locks. A partial run continues from the newest checkpoint that
    every seed of the group has; Ctrl-C writes a checkpoint and raises KeyboardInterrupt.
    """
    cell = cell_name(reward, size)
    paths = [runs.seed_dir(runs_dir, SECTION, cell, method, s) for s in seeds]
    torch.set_num_threads(1)
    env = VecGridworld(len(seeds), size, reward)
    trainer = DQNTrainer(cfg, env, seeds, encoder(obs, size), 2, 4)
    specs = [run_spec(reward, size, method, s, budget, cfg, obs) for s in seeds]
    train_resumable(trainer, paths, specs, f"{cell} {method} seeds {seeds}", checkpoint_every,
                    on_steps, log)
    finish_runs(trainer, paths, cfg.total_steps, len(seeds),
                extra=lambda k, path: runs.atomic_save_npy(path / "visits.npy", env.visits[k]))
    return [SeedOutcome(seed, "trained", runs.last_ten_average(trainer.rows[k]), path)
            for k, (seed, path) in enumerate(zip(seeds, paths))]
