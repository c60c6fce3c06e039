"""Sec. 4.3, Atari 2600 (Figs. 3 and 4): cells are games x the DQN and A2C families.

A cell's seeds train one after another: the Nature CNN's convolutions dominate a step on a CPU,
so an ensemble of seeds costs as much as the seeds in turn (measured in REPRODUCE.md).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from divrepro import runs
from divrepro.algos import a2c
from divrepro.algos.dqn import METHODS as DQN_METHODS
from divrepro.algos.dqn import DQNConfig
from divrepro.algos.dqn_collectors import FrameDQNTrainer
from divrepro.core.config import DiversityConfig
from divrepro.core.errors import UserError
from divrepro.core.trainer import Trainer
from divrepro.envs.atari import CARTPOLE, GAMES, make_env
from divrepro.paper import ATARI_PAPER_STEPS
from divrepro.sections.base import Section, learning_starts_for
from divrepro.sections.base import run_cell as run_section_cell

DQN_FAMILY = tuple(m for m in DQN_METHODS if m != "div-dqn")  # Atari says div-dqn-dis
METHODS = DQN_FAMILY + a2c.METHODS
PAPER_STEPS = ATARI_PAPER_STEPS  # agent steps = 40M frames (paper.py)
SMOKE_STEPS = 500

# The Nature DQN (Mnih et al. 2015) as CleanRL's dqn_atari: the paper's "Atari DQN".
NATURE_DQN: dict[str, Any] = {
    "hidden": (512,), "lr": 1e-4, "adam_eps": 1.5e-4, "buffer_size": 1_000_000,
    "train_freq": 4, "target_update": 1_000, "eps_final": 0.01, "loss": "huber",
    "max_grad_norm": 10.0, "clip_rewards": True, "life_loss_terminal": True,
    "div": DiversityConfig(alpha_max=100.0, delta=1e-5, clip_c=1e-3)}


def family(method: str) -> str:
    if method in DQN_FAMILY:
        return "dqn"
    if method in a2c.METHODS:
        return "a2c"
    raise UserError(f"unknown method {method!r}; choose from {', '.join(METHODS)}")


class Atari(Section):
    name = "atari"
    methods = METHODS
    default_methods = ("div-dqn-dis",)
    default_cells = ("Freeway",)
    cell_names = tuple(GAMES)
    default_seeds = 3
    batch_seeds = False
    # checkpoints hold the replay (up to 7 GB at 1M transitions), so they are rarer
    checkpoint_every = 250_000

    def steps(self, budget: str, cell: str) -> int:
        """Agent steps per seed: ``paper`` 10M (40M frames), ``smoke`` 500 (it runs, no more)."""
        return PAPER_STEPS if budget == "paper" else SMOKE_STEPS

    def check_cell(self, cell: str) -> None:
        if cell not in GAMES and cell != CARTPOLE:
            raise UserError(f"unknown game {cell!r}; choose from {', '.join(GAMES)}")

    def config(self, cell: str, method: str, total_steps: int,
               replay_size: int | None = None, prior_target: str | None = None,
               precision: str | None = None, **options: Any) -> DQNConfig | a2c.A2CConfig:
        """``replay_size`` sets the DQN family's replay, ``prior_target`` Div-A2C's pi',
        ``precision`` both families' (core/precision.py)."""
        precision = precision or "fp32"
        if family(method) == "dqn":
            starts = 80_000 if total_steps >= 1_000_000 else learning_starts_for(total_steps)
            preset = dict(NATURE_DQN)
            if replay_size is not None:
                preset["buffer_size"] = replay_size
            return DQNConfig(method=method, total_steps=total_steps, learning_starts=starts,
                             precision=precision, **preset)
        updates = total_steps // (a2c.A2CConfig.num_envs * a2c.A2CConfig.n_steps)
        # a prior every 100 updates; short budgets freeze one every tenth of the run instead,
        # so that Eq. (7) is active in them too
        prior_every = 100 if updates >= 1_000 else max(1, updates // 10)
        return a2c.A2CConfig(method=method, total_steps=total_steps, prior_every=prior_every,
                             prior_target=prior_target or "soft", precision=precision)

    def env_spec(self, cell: str, **options: Any) -> dict[str, Any]:
        return {"game": cell, "frame_skip": 4, "sticky_actions": 0.0}

    def run_spec(self, cell: str, method: str, seed: int, budget: str, cfg: Any,
                 **options: Any) -> dict[str, Any]:
        return {**super().run_spec(cell, method, seed, budget, cfg), "family": family(method)}

    def make_trainer(self, cell: str, cfg: Any, seeds: list[int], device: torch.device,
                     **options: Any) -> Trainer:
        (seed,) = seeds
        if isinstance(cfg, DQNConfig):
            return FrameDQNTrainer(cfg, lambda: make_env(cell, 1, seed), seed, device)
        return a2c.A2CTrainer(cfg, lambda n: make_env(cell, n, seed), seed, device)


SECTION = Atari()


def atari_steps(budget: str) -> int:
    return SECTION.resolve_steps(budget, "Freeway", None)


def atari_config(method: str, budget: str, steps: int | None = None,
                 replay_size: int | None = None) -> DQNConfig | a2c.A2CConfig:
    return SECTION.config("Freeway", method, SECTION.resolve_steps(budget, "Freeway", steps),
                          replay_size=replay_size)


def run_cell(runs_dir: Path, game: str, method: str, seeds: list[int], budget: str,
             steps: int | None = None, **kwargs: Any) -> list[runs.SeedOutcome]:
    """:func:`sections.base.run_cell` for one game; ``replay_size`` sets the DQN replay."""
    kwargs.setdefault("log", lambda msg: None)
    kwargs.setdefault("device", "auto")
    if kwargs.get("replay_size") is None:
        kwargs.pop("replay_size", None)
    return run_section_cell(SECTION, runs_dir, game, method, seeds, budget, steps, **kwargs)


def atari_dqn_config(**fields: Any) -> DQNConfig:
    """The Nature DQN preset with ``fields`` changed (tests, benchmarks, your own runs)."""
    return DQNConfig(**{**NATURE_DQN, **fields})
