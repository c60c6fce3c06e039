"""Throughput benchmarks (``divrepro bench``): env steps per second, never a timed test.

Every measurement trains for real (updates every step, batch 32, 64-64 MLP) on the sparse
gridworld; learning starts after ``warmup`` steps and only the steps after it are timed.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from divrepro.algos.dqn import DQNConfig
from divrepro.core.numerics import bench_keys
from divrepro.sections.gridworld import SECTION, cell_name, encode_coordinates


@dataclass
class BenchRow:
    name: str
    seeds: int
    lockstep_steps_per_s: float  # env steps per second of each seed
    threads: int = 1
    ref: str | None = None  # the SB3 row this one is compared with (default: the only one)
    precision: str = "fp32"  # of the networks' training passes (core/precision.py)

    @property
    def total_steps_per_s(self) -> float:
        """Env steps per second summed over the seeds trained together."""
        return self.lockstep_steps_per_s * self.seeds


def time_divrepro(
    method: str, n_seeds: int, size: int, steps: int, warmup: int, threads: int = 1
) -> BenchRow:
    """Time ``steps`` training steps after ``warmup`` untimed ones, for ``n_seeds`` batched."""
    torch.set_num_threads(threads)
    marks: list[float] = []
    cfg = DQNConfig(method=method, total_steps=warmup + steps, learning_starts=warmup)

    def on_steps(_k: int) -> None:
        marks.append(time.perf_counter())

    trainer = SECTION.make_trainer(cell_name("sparse", size), cfg, list(range(n_seeds)),
                                   torch.device("cpu"), SECTION.options())
    trainer.run(on_steps=on_steps, report_every=warmup)
    elapsed = marks[-1] - marks[0]  # from the end of warm-up to the last step
    return BenchRow(f"divrepro {method}", n_seeds, steps / elapsed, threads)


def sb3_rate(model: Any, total: int, warmup: int) -> float:
    """Train a Stable-Baselines3 model for ``total`` steps; its steps/s after ``warmup``."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Clock(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.start: float | None = None
            self.at = 0

        def _on_step(self) -> bool:
            if self.start is None and self.num_timesteps >= warmup:
                self.start, self.at = time.perf_counter(), self.num_timesteps
            return True

    clock = Clock()
    model.learn(total, callback=clock)
    assert clock.start is not None
    return (model.num_timesteps - clock.at) / (time.perf_counter() - clock.start)


def time_sb3_dqn(size: int, steps: int, warmup: int, threads: int = 1) -> BenchRow | None:
    """Stable-Baselines3's DQN on the same grid, network, batch and update ratio (if installed)."""
    try:
        from stable_baselines3 import DQN
    except ImportError:
        return None
    import gymnasium as gym

    from divrepro.envs.gridworld import GridworldEnv

    class Scaled(gym.ObservationWrapper):
        def __init__(self, env: gym.Env) -> None:
            super().__init__(env)
            self.observation_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)

        def observation(self, obs: np.ndarray) -> np.ndarray:
            return encode_coordinates(size)(obs)

    torch.set_num_threads(threads)
    env = gym.wrappers.TimeLimit(Scaled(GridworldEnv(size, "sparse")), 4 * size)
    model = DQN("MlpPolicy", env, learning_rate=5e-4, buffer_size=50_000, batch_size=32,
                learning_starts=warmup, train_freq=1, gradient_steps=1, target_update_interval=500,
                policy_kwargs={"net_arch": [64, 64]}, device="cpu", seed=0, verbose=0)
    return BenchRow("stable-baselines3 DQN", 1, sb3_rate(model, warmup + steps, warmup),
                    threads)


def run_gridworld_bench(
    methods: list[str], seed_counts: list[int], size: int, steps: int, warmup: int,
    with_sb3: bool, threads: list[int],
) -> tuple[list[BenchRow], dict[str, str]]:
    rows = []
    for t in threads:
        for method in methods:
            for n in seed_counts:
                rows.append(time_divrepro(method, n, size, steps, warmup, t))
        if with_sb3:
            sb3 = time_sb3_dqn(size, steps, warmup, t)
            if sb3 is not None:
                rows.append(sb3)
    machine = {"cpus": str(os.cpu_count()), **bench_keys(), "torch": torch.__version__,
               "grid": f"sparse {size}x{size}",
               "timed_steps": str(steps), "warmup_steps": str(warmup)}
    return rows, machine
