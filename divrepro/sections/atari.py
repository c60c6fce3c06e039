"""Sec. 4.3, Atari 2600 (Figs. 3 and 4): cells are games x the DQN and A2C families.

A cell's seeds train one after another: the Nature CNN's convolutions dominate a step on a CPU,
so an ensemble of seeds costs as much as the seeds in turn (measured in REPRODUCE.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import torch

from divrepro.algos import a2c
from divrepro.algos.a2c_trainer import A2CTrainer
from divrepro.algos.dqn import METHODS as DQN_METHODS
from divrepro.algos.dqn import DQNConfig
from divrepro.algos.dqn_trainer import FrameDQNTrainer
from divrepro.core.errors import UserError
from divrepro.core.precision import PRECISIONS
from divrepro.core.trainer import Trainer
from divrepro.envs.atari import CARTPOLE, FRAME_SKIP, GAMES, STICKY_ACTIONS, make_env
from divrepro.paper import ATARI_PAPER_STEPS
from divrepro.sections.base import Section, learning_starts_for

DQN_FAMILY = tuple(m for m in DQN_METHODS if m != "div-dqn")  # Atari says div-dqn-dis
METHODS = DQN_FAMILY + a2c.METHODS
PAPER_STEPS = ATARI_PAPER_STEPS  # agent steps = 40M frames (paper.py)
SMOKE_STEPS = 500

# The Nature DQN (Mnih et al. 2015) as CleanRL's dqn_atari: the paper's "Atari DQN".
NATURE_DQN: dict[str, Any] = {
    "hidden": (512,), "lr": 1e-4, "adam_eps": 1.5e-4, "buffer_size": 1_000_000,
    "train_freq": 4, "target_update": 1_000, "eps_final": 0.01, "loss": "huber",
    "max_grad_norm": 10.0, "clip_rewards": True, "life_loss_terminal": True}
MIN_BUFFER_SIZE = 1_000


@dataclass(frozen=True)
class AtariOptions:
    """Atari's options; None keeps the config's own default (DQNConfig, A2CConfig, the
    NATURE_DQN preset). ``buffer_size``: the DQN family's replay in transitions (1M = about
    7.1 GB); ``prior_target``: Div-A2C's pi' in Eq. (7), soft or argmax; ``prior_tie``: Eq.
    (9) when every prior has the same P, middle or worst (A2CConfig); ``precision``: both
    families' training passes, fp32 or bf16 (core/precision.py)."""

    buffer_size: int | None = None
    prior_target: str | None = None
    precision: str | None = None
    prior_tie: str | None = None

    def __post_init__(self) -> None:
        if self.buffer_size is not None and self.buffer_size < MIN_BUFFER_SIZE:
            raise UserError(f"--buffer-size must be at least {MIN_BUFFER_SIZE}, "
                            f"got {self.buffer_size}")
        if self.prior_target is not None and self.prior_target not in a2c.PRIOR_TARGETS:
            raise UserError(f"unknown --prior-target {self.prior_target!r}; choose from "
                            f"{', '.join(a2c.PRIOR_TARGETS)}")
        if self.prior_tie is not None and self.prior_tie not in a2c.PRIOR_TIES:
            raise UserError(f"unknown --prior-tie {self.prior_tie!r}; choose from "
                            f"{', '.join(a2c.PRIOR_TIES)}")
        if self.precision is not None and self.precision not in PRECISIONS:
            raise UserError(f"unknown --precision {self.precision!r}; choose from "
                            f"{', '.join(PRECISIONS)}")

    def fields(self, names: tuple[str, ...]) -> dict[str, Any]:
        """The options among ``names`` that were set, as config fields."""
        return {k: getattr(self, k) for k in names if getattr(self, k) is not None}


def family(method: str) -> str:
    if method in DQN_FAMILY:
        return "dqn"
    if method in a2c.METHODS:
        return "a2c"
    raise UserError(f"unknown method {method!r}; choose from {', '.join(METHODS)}")


class Atari(Section[AtariOptions]):
    name = "atari"
    methods = METHODS
    default_methods = ("div-dqn-dis",)
    default_cells = ("Freeway",)
    cell_names = tuple(GAMES)
    default_seeds = 3
    options_type = AtariOptions
    batch_seeds = False
    # checkpoints hold the replay (up to 7 GB at 1M transitions), so they are rarer
    checkpoint_every = 250_000

    def steps(self, budget: str, cell: str) -> int:
        """Agent steps per seed: ``paper`` 10M (40M frames), ``smoke`` 500 (it runs, no more)."""
        return PAPER_STEPS if budget == "paper" else SMOKE_STEPS

    def check_cell(self, cell: str) -> None:
        if cell not in GAMES and cell != CARTPOLE:
            raise UserError(f"unknown game {cell!r}; choose from {', '.join(GAMES)}")

    def config(self, cell: str, method: str, total_steps: int, opts: AtariOptions
               ) -> DQNConfig | a2c.A2CConfig:
        """The Nature DQN preset or A2CConfig's defaults, with the options that were set."""
        if family(method) == "dqn":
            starts = 80_000 if total_steps >= 1_000_000 else learning_starts_for(total_steps)
            return DQNConfig(method=method, total_steps=total_steps, learning_starts=starts,
                             **{**NATURE_DQN, **opts.fields(("buffer_size", "precision"))})
        updates = total_steps // (a2c.A2CConfig.num_envs * a2c.A2CConfig.n_steps)
        # a prior every 100 updates; short budgets freeze one every tenth of the run instead,
        # so that Eq. (7) is active in them too
        prior_every = 100 if updates >= 1_000 else max(1, updates // 10)
        return a2c.A2CConfig(method=method, total_steps=total_steps, prior_every=prior_every,
                             **opts.fields(("prior_target", "prior_tie", "precision")))

    def member_bytes(self, cell: str, cfg: Any) -> int:
        """The DQN family's frame-once replay (one 84x84 byte frame and its Q' per step);
        A2C holds no replay."""
        if not isinstance(cfg, DQNConfig):
            return 0
        return min(cfg.buffer_size, cfg.total_steps) * (84 * 84 + 8 + 4 + 4 + 1 + 4 * 18)

    def env_spec(self, cell: str, opts: AtariOptions) -> dict[str, Any]:
        return {"game": cell, "frame_skip": FRAME_SKIP, "sticky_actions": STICKY_ACTIONS}

    def run_spec(self, cell: str, method: str, seed: int, budget: str, cfg: Any,
                 opts: AtariOptions) -> dict[str, Any]:
        return {**super().run_spec(cell, method, seed, budget, cfg, opts),
                "family": family(method)}

    def make_trainer(self, cell: str, cfg: Any, seeds: list[int], device: torch.device,
                     opts: AtariOptions, members: list[Any] | None = None) -> Trainer:
        if members is not None:
            raise ValueError("Atari trains one seed at a time: no ensemble members")
        (seed,) = seeds
        if isinstance(cfg, DQNConfig):
            return FrameDQNTrainer(cfg, lambda: make_env(cell, 1), seed, device)
        return A2CTrainer(cfg, lambda n: make_env(cell, n), seed, device)


SECTION = Atari()
