"""Sec. 4.4, MuJoCo (Fig. 5): cells are tasks x the four DDPG methods."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import torch

import divrepro.envs  # noqa: F401  (registers the sparse and arm tasks)
from divrepro.algos.ddpg import ACTION_SPACES, METHODS, DDPGConfig
from divrepro.algos.ddpg_trainer import DDPGTrainer
from divrepro.core.errors import UserError
from divrepro.core.knobs import apply_point
from divrepro.core.replay import replay_bytes
from divrepro.paper import MUJOCO_DENSE_STEPS, MUJOCO_SPARSE_STEPS, UNIT_BOUND_TASKS
from divrepro.sections.base import Section, learning_starts_for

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
# (observation, action) sizes, to size a replay before any env is built (building one writes
# MUJOCO_LOG.TXT where MuJoCo warns); tests/algos/test_ddpg.py checks them against the envs
TASK_DIMS = {"HalfCheetah": (17, 6), "Humanoid": (348, 17), "Pusher": (23, 7),
             "Thrower": (23, 7), "Striker": (23, 7), "SparseReacher": (10, 2),
             "SparseHalfCheetah": (17, 6)}
# the sparse tasks' budgets from Fig. 5 (divrepro/paper.py); 1M for the dense tasks
PAPER_STEPS = MUJOCO_SPARSE_STEPS

# The two networks and training schedules (``--network``): ``baselines``, OpenAI Baselines'
# DDPG of 2018 for every method (DDPGConfig's defaults: layer norm, observation normalisation,
# critic L2 1e-2, 50 updates per 100 env steps), and ``round1``, as the first reproductions
# ran (layer norm for parameter noise only, one update per step, the learner in the env's
# action units).
NETWORKS = ("baselines", "round1")
ROUND1_NETWORK: dict[str, Any] = {"obs_norm": False, "critic_l2": 0.0, "rollout_steps": 1,
                                  "train_steps": 1, "actions": "env"}

# The settings each method runs with, per network: what `divrepro tune mujoco` chose on
# SparseReacher's tuning seeds 1000-1002 for round 1 (REPRODUCE.md, "Div-DDPG with its term
# switched on"), and for the baselines network what round 2's tuning chose over SparseReacher
# and SparseHalfCheetah (seeds 1000-1002; "MuJoCo, round 2: tuning results"), Div-DDPG (Dis)'s
# from round 2b's grid with delta on D's measured scale (round 2's had no active setting;
# "MuJoCo, round 2b: tuning results"). Keys are DDPGConfig's (and
# its DiversityConfig's) field names (core/knobs.py); config.json records the result.
PRESETS: dict[str, dict[str, dict[str, Any]]] = {
    "round1": {
        "ddpg-div-dis": {"delta": 0.6, "clip_c": 4.0},
        "ddpg-div-linear": {"alpha_init": 1.0, "clip_c": 4.0},
        "ddpg-param": {"param_delta": 0.1},
        "ddpg-ou": {"ou_sigma": 0.5},
    },
    "baselines": {
        "ddpg-div-dis": {"clip_c": 0.2, "delta": 1.0},
        "ddpg-div-linear": {"alpha_init": 1.0, "clip_c": 0.2},
        "ddpg-param": {"param_delta": 0.1},
        "ddpg-ou": {"ou_sigma": 0.3},
    },
}


@dataclass(frozen=True)
class MujocoOptions:
    """``network``: baselines (the default) or round1 (NETWORKS); ``actions``: the learner's
    action space (DDPGConfig.actions, ACTION_SPACES), None for the network's own (baselines
    ``unit``, round1 ``env``)."""

    network: str = "baselines"
    actions: str | None = None

    def __post_init__(self) -> None:
        if self.network not in NETWORKS:
            raise UserError(f"unknown --network {self.network!r}; choose from "
                            f"{', '.join(NETWORKS)}")
        if self.actions is not None and self.actions not in ACTION_SPACES:
            raise UserError(f"unknown --actions {self.actions!r}; choose from "
                            f"{', '.join(ACTION_SPACES)}")


class Mujoco(Section[MujocoOptions]):
    name = "mujoco"
    methods = METHODS
    default_methods = METHODS
    default_cells = ("SparseHalfCheetah", "SparseReacher")
    cell_names = tuple(TASKS)
    default_seeds = 3
    options_type = MujocoOptions

    def steps(self, budget: str, cell: str) -> int:
        """``paper``: 1M steps for the dense tasks, 200K SparseHalfCheetah, 100K SparseReacher;
        ``smoke`` (1,000 steps, one Thrower/Striker episode ten times over) only shows it runs."""
        return 1_000 if budget == "smoke" else PAPER_STEPS.get(cell, MUJOCO_DENSE_STEPS)

    def check_cell(self, cell: str) -> None:
        if cell not in TASKS:
            raise UserError(f"unknown task {cell!r}; choose from {', '.join(TASKS)}")

    def config(self, cell: str, method: str, total_steps: int, opts: MujocoOptions
               ) -> DDPGConfig:
        """DDPGConfig's defaults on the network ``opts.network``, with the method's tuned
        preset for it (PRESETS)."""
        network = ({} if opts.network == "baselines"
                   else {**ROUND1_NETWORK, "layer_norm": method == "ddpg-param"})
        if opts.actions is not None:
            network["actions"] = opts.actions
        cfg = DDPGConfig(method=method, total_steps=total_steps,
                         learning_starts=learning_starts_for(total_steps), **network)
        return apply_point(cfg, PRESETS[opts.network].get(method, {}))

    def member_bytes(self, cell: str, cfg: DDPGConfig) -> int:
        """A seed's replay (capped at the budget, as the trainer caps it) and its env."""
        obs_dim, act_dim = TASK_DIMS[cell]
        replay = replay_bytes(min(cfg.buffer_size, cfg.total_steps), obs_dim, action_dim=act_dim)
        return replay + 2**20  # about a MiB for the env and the five small networks

    def run_spec(self, cell: str, method: str, seed: int, budget: str, cfg: DDPGConfig,
                 opts: MujocoOptions) -> dict[str, Any]:
        """The base spec plus ``network`` for the baselines network (a run without it ran on
        round1's, as every run before 2026-12-18 did), and ``agent.actions`` only where it
        changes the run: ``unit`` on a task whose bounds are not +-1 (a run without it learnt
        in the env's units, as every run before 2026-12-21 23:13 did, or had bounds of +-1,
        where the two readings are one)."""
        spec = super().run_spec(cell, method, seed, budget, cfg, opts)
        if cfg.actions == "env" or cell in UNIT_BOUND_TASKS:
            spec["agent"] = {k: v for k, v in spec["agent"].items() if k != "actions"}
        return spec if opts.network == "round1" else {**spec, "network": opts.network}

    def env_spec(self, cell: str, opts: MujocoOptions) -> dict[str, Any]:
        return {"id": TASKS[cell], "task": cell}

    def make_trainer(self, cell: str, cfg: DDPGConfig, seeds: list[int],
                     device: torch.device, opts: MujocoOptions,
                     members: list[DDPGConfig] | None = None) -> DDPGTrainer:
        """``members``: one config per seed when they differ (a tuning grid, core/members.py)."""
        return DDPGTrainer(cfg, lambda: gym.make(TASKS[cell]), seeds, device=device,
                           members=members)


SECTION = Mujoco()
