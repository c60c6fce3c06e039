"""``divrepro bench atari``: agent steps/s of the Atari learners beside Stable-Baselines3's.

DQN side: one env, an update (batch 32) every 4 agent steps after ``warmup`` random steps,
Nature CNN; SB3's DQN with CnnPolicy and the same settings on FreewayNoFrameskip-v4 with its
AtariWrapper and 4 stacked frames. A2C side: 16 envs x 5 steps per update, Nature CNN; SB3's A2C
with CnnPolicy and the same, both timed over ten times the DQN's steps (an update is 80 agent
steps). Only steps after learning starts are timed (A2C: after the first ``warmup`` steps).
"""

from __future__ import annotations

import dataclasses
import os
import time
from typing import Any

import torch

from divrepro.algos import a2c
from divrepro.bench.gridworld import BenchRow, sb3_rate
from divrepro.core.numerics import bench_keys
from divrepro.sections.atari import DQN_FAMILY, SECTION, AtariOptions

GAME = "Freeway"
A2C_STEPS_FACTOR = 10  # 2,000 DQN steps are 500 updates; 20,000 A2C steps are 250


def time_divrepro(method: str, steps: int, warmup: int, device: str, threads: int,
                  precision: str = "fp32") -> BenchRow:
    torch.set_num_threads(threads)
    trainer: Any
    opts = AtariOptions(precision=precision)
    if method in DQN_FAMILY:
        cfg = dataclasses.replace(SECTION.config(GAME, method, warmup + steps, opts),
                                  learning_starts=warmup, buffer_size=warmup + steps)
    else:
        # the section's config: short budgets freeze a prior every tenth of the run, so
        # Div-A2C's timed steps include its five priors' forward passes
        cfg = SECTION.config(GAME, method, warmup + steps, opts)
    trainer = SECTION.make_trainer(GAME, cfg, [0], torch.device(device), opts)
    trainer.run(until=warmup)
    if device != "cpu":
        torch.cuda.synchronize()
    start, done = time.perf_counter(), trainer.step
    trainer.run()
    if device != "cpu":
        torch.cuda.synchronize()
    rate = (trainer.step - done) / (time.perf_counter() - start)
    trainer.close()
    ref = "stable-baselines3 DQN" if method in DQN_FAMILY else "stable-baselines3 A2C"
    return BenchRow(f"divrepro {method}", 1, rate, threads, ref, precision)


def time_sb3(algo: str, steps: int, warmup: int, threads: int) -> BenchRow | None:
    try:
        from stable_baselines3 import A2C, DQN
        from stable_baselines3.common.env_util import make_atari_env
        from stable_baselines3.common.vec_env import VecFrameStack
    except ImportError:
        return None
    import ale_py
    import gymnasium as gym

    gym.register_envs(ale_py)

    torch.set_num_threads(threads)
    n_envs = 1 if algo == "dqn" else 16
    env = VecFrameStack(make_atari_env(f"{GAME}NoFrameskip-v4", n_envs=n_envs, seed=0), 4)
    if algo == "dqn":
        model: Any = DQN("CnnPolicy", env, learning_rate=1e-4, buffer_size=warmup + steps,
                         learning_starts=warmup, batch_size=32, train_freq=4, gradient_steps=1,
                         target_update_interval=1000, optimize_memory_usage=False,
                         device="cpu", seed=0, verbose=0)
    else:
        model = A2C("CnnPolicy", env, n_steps=5, device="cpu", seed=0, verbose=0)
    rate = sb3_rate(model, warmup + steps, warmup)
    return BenchRow(f"stable-baselines3 {algo.upper()}", 1, rate, threads)


def run_atari_bench(methods: list[str], steps: int, warmup: int, with_sb3: bool,
                    device: str = "cpu", threads: int = 1,
                    precisions: tuple[str, ...] | list[str] = ("fp32",)
                    ) -> tuple[list[BenchRow], dict[str, str]]:
    rows: list[BenchRow] = []
    for family, members in (("dqn", DQN_FAMILY), ("a2c", a2c.METHODS)):
        mine = [m for m in methods if m in members]
        if not mine:
            continue
        # an A2C update is 80 agent steps: time it over A2C_STEPS_FACTOR x more steps
        n = steps if family == "dqn" else steps * A2C_STEPS_FACTOR
        if with_sb3 and device == "cpu":
            sb3 = time_sb3(family, n, warmup, threads)
            if sb3 is not None:
                rows.append(sb3)
        rows += [time_divrepro(m, n, warmup, device, threads, p)
                 for p in precisions for m in mine]
    name = torch.cuda.get_device_name() if device != "cpu" else f"{os.cpu_count()} CPUs"
    machine = {"device": name, **bench_keys(), "torch": torch.__version__, "game": GAME,
               "timed_steps": f"{steps} (A2C {steps * A2C_STEPS_FACTOR})",
               "warmup_steps": str(warmup)}
    return rows, machine
