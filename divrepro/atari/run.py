"""Run one (game, method) cell of the Atari section for a set of seeds, one seed at a time."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch

from divrepro import runs
from divrepro.atari import a2c, dqn
from divrepro.atari.envs import CARTPOLE, GAMES, make_env
from divrepro.device import resolve_device
from divrepro.errors import UserError
from divrepro.presets import learning_starts_for
from divrepro.resumable import finish_runs, run_seeds, train_resumable
from divrepro.runs import SeedOutcome

SECTION = "atari"
METHODS = dqn.METHODS + a2c.METHODS
PAPER_STEPS = 10_000_000  # agent steps = 40M frames (Sec. 4.3)
SMOKE_STEPS = 500
# checkpoints hold the replay (up to 7 GB at 1M transitions), so they are rarer than elsewhere
DEFAULT_CHECKPOINT_EVERY = 250_000


def family(method: str) -> str:
    if method in dqn.METHODS:
        return "dqn"
    if method in a2c.METHODS:
        return "a2c"
    raise UserError(f"unknown method {method!r}; choose from {', '.join(METHODS)}")


def atari_steps(budget: str) -> int:
    """Agent steps per seed: ``paper`` 10M (40M frames), ``smoke`` 500 (it runs, no more)."""
    if budget == "paper":
        return PAPER_STEPS
    if budget == "smoke":
        return SMOKE_STEPS
    raise UserError(f"unknown budget {budget!r}; choose smoke or paper")


def atari_config(method: str, budget: str, steps: int | None = None,
                 replay_size: int | None = None) -> dqn.AtariDQNConfig | a2c.A2CConfig:
    total = steps if steps is not None else atari_steps(budget)
    if family(method) == "dqn":
        starts = 80_000 if total >= 1_000_000 else learning_starts_for(total)
        kw: dict[str, Any] = {} if replay_size is None else {"buffer_size": replay_size}
        return dqn.AtariDQNConfig(method=method, total_steps=total, learning_starts=starts, **kw)
    updates = total // (a2c.A2CConfig.num_envs * a2c.A2CConfig.n_steps)
    # a prior every 100 updates; short budgets freeze one every tenth of the run instead, so
    # that Eq. (7) is active in them too
    prior_every = 100 if updates >= 1_000 else max(1, updates // 10)
    return a2c.A2CConfig(method=method, total_steps=total, prior_every=prior_every)


def make_trainer(cfg: Any, game: str, seed: int, device: torch.device) -> Any:
    if isinstance(cfg, dqn.AtariDQNConfig):
        return dqn.AtariDQNTrainer(cfg, lambda: make_env(game, 1, seed), seed, device)
    return a2c.A2CTrainer(cfg, lambda n: make_env(game, n, seed), seed, device)


def run_cell(
    runs_dir: Path, game: str, method: str, seeds: list[int], budget: str,
    steps: int | None = None, on_steps: Callable[[int], None] | None = None,
    checkpoint_every: int = DEFAULT_CHECKPOINT_EVERY, wait_for_lock: bool = True,
    log: Callable[[str], None] = lambda msg: None, device: str = "auto",
    replay_size: int | None = None,
) -> list[SeedOutcome]:
    """Train the unfinished seeds of one cell, one after another, resumably."""
    if game not in GAMES and game != CARTPOLE:
        raise UserError(f"unknown game {game!r}; choose from {', '.join(GAMES)}")
    cfg = atari_config(method, budget, steps, replay_size)
    dev = resolve_device(device)
    paths = {s: runs.seed_dir(runs_dir, SECTION, game, method, s) for s in seeds}
    specs = {s: {"section": SECTION, "env": {"game": game, "frame_skip": 4,
                                             "sticky_actions": 0.0},
                 "family": family(method), "method": method, "seed": s, "budget": budget,
                 "agent": cfg.to_dict()} for s in seeds}

    def train(mine: list[int]) -> list[SeedOutcome]:
        (seed,) = mine
        if dev.type == "cpu":
            torch.set_num_threads(1)
        trainer = make_trainer(cfg, game, seed, dev)
        train_resumable(trainer, [paths[seed]], [specs[seed]], f"{game} {method} seed {seed}",
                        checkpoint_every, on_steps, log)
        finish_runs(trainer, [paths[seed]], cfg.total_steps, 1)
        trainer.close()
        return [SeedOutcome(seed, "trained", runs.last_ten_average(trainer.rows[0]),
                            paths[seed])]

    return run_seeds(seeds, paths, specs, train, batch=False, wait_for_lock=wait_for_lock)
