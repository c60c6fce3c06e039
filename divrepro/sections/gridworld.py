"""Sec. 4.2, the huge gridworld (Table 1, Fig. 2): cells ``<reward>-<size>`` x DQN methods."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch

from divrepro import runs
from divrepro.algos.dqn import DQNConfig
from divrepro.algos.dqn_trainer import VectorDQNTrainer
from divrepro.core.errors import UserError
from divrepro.core.knobs import apply_point
from divrepro.core.replay import replay_bytes
from divrepro.core.trainer import Trainer
from divrepro.envs.gridworld import (
    REWARD_SETTINGS,
    VecGridworld,
    check_size,
    default_max_steps,
)
from divrepro.paper import GRIDWORLD_METHODS, GRIDWORLD_SIZES, TABLE1_METHODS
from divrepro.sections.base import Section, learning_starts_for

SIZES = GRIDWORLD_SIZES
METHODS = GRIDWORLD_METHODS
OBS_ENCODINGS = ("scaled", "raw")

# The settings each method runs with: what `divrepro tune` chose on the tuning seeds. Keys are
# DQNConfig's (and its DiversityConfig's) field names (core/knobs.py); a method not listed
# keeps DQNConfig's defaults. Round 1 (REPRODUCE.md, "Tuning protocol"): one preset per input
# reading, tuned at 50x50 only; config.json records its name as the reading.
PRESETS: dict[str, dict[str, dict[str, Any]]] = {
    "scaled": {  # tuned on deceptive-50, seeds 1000-1002
        "dqn": {"lr": 1e-4, "exploration_fraction": 0.3},
        "noisy-dqn": {"lr": 1e-4, "noisy_sigma0": 0.25},
        "div-dqn": {"rule": "fixed", "alpha_init": 0.1, "clip_c": 0.01},
    },
    "raw": {  # tuned on sparse-50, seeds 1000-1002
        "dqn": {"lr": 1e-4, "exploration_fraction": 0.3},
        "noisy-dqn": {"lr": 1e-4, "noisy_sigma0": 0.25},
        "div-dqn": {"rule": "fixed", "alpha_init": 0.1, "clip_c": 0.01},
    },
}
# Round 2 (REPRODUCE.md, "Table 1, round 2"): the scaled reading, one preset per time-out
# convention, chosen over the sparse cells of every size (`divrepro tune choose`); recorded
# as "round2-scaled" or "round2-scaled-terminal". A convention not listed is not tuned yet.
PRESETS_ROUND2: dict[str, dict[str, dict[str, Any]]] = {
    "bootstrap": {  # tuned 2026-12-18 on sparse-50/100/200, seeds 1000-1002 (9 runs each)
        "dqn": {"lr": 2.5e-4, "exploration_fraction": 0.1},
        "noisy-dqn": {"lr": 2.5e-4, "noisy_sigma0": 0.25},
        "div-dqn": {"lr": 5e-4, "exploration_fraction": 0.1, "rule": "fixed",
                    "alpha_init": 0.01, "clip_c": 0.01},
    },
    "terminal": {  # tuned 2026-12-18/19 the same way, time-outs terminal (9 runs each)
        "dqn": {"lr": 2.5e-4, "exploration_fraction": 0.1},
        "noisy-dqn": {"lr": 2.5e-4, "noisy_sigma0": 0.1},
        "div-dqn": {"lr": 5e-4, "exploration_fraction": 0.3, "rule": "linear",
                    "alpha_init": 0.1, "decay_fraction": 0.5, "clip_c": 0.01},
    },
}
PRESET_ROUNDS = ("latest", "round1", "round2")


@dataclass(frozen=True)
class GridworldOptions:
    """The gridworld's options: the network's input reading and the env changes of the
    baseline-gap study (sections/gridworld_gap.py). Defaults are Table 1's cells.

    ``obs``: scaled (coordinates in [-1, 1]) or raw; ``goal``: (row, col), default the far
    corner; ``max_steps``: the time limit, default 4 x size; ``timeout_terminal``: a time-out
    ends the episode without a bootstrap; ``gamma``: the discount, default DQNConfig's;
    ``study``: (study, variant) of a side study, recorded in config.json; ``preset``: whose
    tuned settings (round1, round2, or latest: round 2's where it has tuned this reading and
    convention, else round 1's).
    """

    obs: str = "scaled"
    goal: tuple[int, int] | None = None
    max_steps: int | None = None
    timeout_terminal: bool = False
    gamma: float | None = None
    study: tuple[str, str] | None = None
    preset: str = "latest"

    def __post_init__(self) -> None:
        if self.obs not in OBS_ENCODINGS:
            raise UserError(f"unknown --obs {self.obs!r}; choose scaled or raw")
        if self.preset not in PRESET_ROUNDS:
            raise UserError(f"unknown --preset {self.preset!r}; choose from "
                            f"{', '.join(PRESET_ROUNDS)}")
        if self.max_steps is not None and self.max_steps < 1:
            raise UserError(f"max_steps must be at least 1, got {self.max_steps}")

    @property
    def convention(self) -> str:
        """The time-out convention: terminal or bootstrap (--timeouts)."""
        return "terminal" if self.timeout_terminal else "bootstrap"

    @property
    def preset_round(self) -> str:
        """round1 or round2: ``preset`` with latest resolved."""
        if self.preset != "latest":
            return self.preset
        tuned = self.obs == "scaled" and self.convention in PRESETS_ROUND2
        return "round2" if tuned else "round1"

    @property
    def preset_name(self) -> str:
        """What config.json records: round 1's reading, or round 2's name."""
        if self.preset_round == "round1":
            return self.obs
        return f"round2-{self.obs}" + ("-terminal" if self.timeout_terminal else "")

    def preset_settings(self, method: str) -> dict[str, Any]:
        """The method's tuned settings under this preset."""
        if self.preset_round == "round1":
            return PRESETS.get(self.obs, {}).get(method, {})
        if self.obs != "scaled" or self.convention not in PRESETS_ROUND2:
            raise UserError(f"round 2 has not tuned the {self.obs} reading with time-outs "
                            f"{self.convention} (REPRODUCE.md, 'Table 1, round 2'); use "
                            "--preset round1")
        return PRESETS_ROUND2[self.convention].get(method, {})


def cell_name(reward: str, size: int) -> str:
    return f"{reward}-{size}"


def parse_cell(cell: str) -> tuple[str, int]:
    """``sparse-50`` -> ("sparse", 50)."""
    reward, size = cell.rsplit("-", 1)
    return reward, int(size)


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


class Gridworld(Section[GridworldOptions]):
    name = "gridworld"
    methods = METHODS
    default_methods = TABLE1_METHODS
    default_seeds = 10
    options_type = GridworldOptions

    def steps(self, budget: str, cell: str) -> int:
        """``paper``: 2,000 x size env steps per seed (the paper gives no budget); ``smoke``
        2,000."""
        return 2_000 if budget == "smoke" else 2_000 * parse_cell(cell)[1]

    def config(self, cell: str, method: str, total_steps: int, opts: GridworldOptions
               ) -> DQNConfig:
        """DQNConfig's defaults with the method's preset (``opts.preset_settings``);
        ``opts.gamma`` overrides the discount (the baseline-gap study)."""
        cfg = DQNConfig(method=method, total_steps=total_steps,
                        learning_starts=learning_starts_for(total_steps))
        cfg = apply_point(cfg, opts.preset_settings(method))
        return cfg if opts.gamma is None else replace(cfg, gamma=opts.gamma)

    def env_spec(self, cell: str, opts: GridworldOptions) -> dict[str, Any]:
        """The env's settings; ``obs``, ``goal`` and ``timeout_terminal`` are recorded only
        when not the default, so older configurations still match."""
        reward, size = parse_cell(cell)
        env: dict[str, Any] = {"id": "divrepro/Gridworld-v0", "reward": reward, "size": size,
                               "max_steps": opts.max_steps or default_max_steps(size)}
        if opts.obs != "scaled":
            env["obs"] = opts.obs
        if opts.goal is not None:
            env["goal"] = list(opts.goal)
        if opts.timeout_terminal:
            env["timeout_terminal"] = True
        return env

    def run_spec(self, cell: str, method: str, seed: int, budget: str, cfg: DQNConfig,
                 opts: GridworldOptions) -> dict[str, Any]:
        """The base spec plus ``preset``: whose tuned settings the run used (round 1's input
        reading, or round2-...: GridworldOptions.preset_name); ``study`` marks a run of a
        side study (gridworld_gap.py), which no Table 1 reads."""
        spec = {**super().run_spec(cell, method, seed, budget, cfg, opts),
                "preset": opts.preset_name}
        if opts.study is None:
            return spec
        return {**spec, "study": {"name": opts.study[0], "variant": opts.study[1]}}

    def make_trainer(self, cell: str, cfg: DQNConfig, seeds: list[int],
                     device: torch.device, opts: GridworldOptions,
                     members: list[DQNConfig] | None = None,
                     member_cells: list[str] | None = None) -> Trainer:
        """``members``: one config per seed when they differ (a tuning grid or DQN beside
        Div-DQN, core/members.py); ``member_cells``: each seed's cell (the sparse and
        deceptive grids of one size); ``opts`` may change the env (envs/gridworld.py)."""
        reward, size = parse_cell(cell)
        if member_cells is not None:
            if {self.merge_key(c) for c in member_cells} != {self.merge_key(cell)}:
                raise ValueError(f"cells {sorted(set(member_cells))} differ in size")
            reward = [parse_cell(c)[0] for c in member_cells]
        env = VecGridworld(len(seeds), size, reward, opts.max_steps, opts.goal,
                           opts.timeout_terminal)
        return VectorDQNTrainer(cfg, env, seeds, encoder(opts.obs, size), 2, 4,
                                members=members)

    def merge_key(self, cell: str) -> str:
        """The sparse and deceptive cells of one size share an ensemble (only the grid
        differs)."""
        return str(parse_cell(cell)[1])

    def member_bytes(self, cell: str, cfg: DQNConfig) -> int:
        """A seed's replay (2-d observations, 4 actions' Q') and its visit counts at most."""
        size = parse_cell(cell)[1]
        return replay_bytes(cfg.buffer_size, 2, n_actions=4) + 16 * size * size

    def write_extras(self, trainer: Trainer, k: int, path: Path) -> None:
        """``visits.npz``: the cells seed k entered (flat ids row * size + col) and how often,
        so the file grows with the cells visited, not with size^2."""
        env: VecGridworld = trainer.env  # type: ignore[attr-defined]
        cells, counts = env.visits.sparse(k)
        runs.atomic_save_npz(path / "visits.npz", size=np.int64(env.size), cells=cells,
                             counts=counts)

    def select(self, sizes: list[int] | None, reward: str) -> list[str]:
        """The cells named by ``--size`` (repeatable) and ``--reward`` (one, or both)."""
        sizes = sizes or list(SIZES)
        for s in sizes:
            if s < 2:
                raise UserError(f"--size must be an integer of at least 2, got {s}")
            try:
                check_size(s)
            except ValueError as err:
                raise UserError(f"--{err}") from None
        if reward != "both" and reward not in REWARD_SETTINGS:
            raise UserError(f"unknown --reward {reward!r}; choose sparse, deceptive or both")
        rewards = list(REWARD_SETTINGS) if reward == "both" else [reward]
        return [cell_name(r, s) for r in rewards for s in sizes]


SECTION = Gridworld()
