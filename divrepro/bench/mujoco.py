"""``divrepro bench mujoco``: DDPG env steps/s on HalfCheetah-v5, beside Stable-Baselines3's DDPG.

Both sides train for real with the same networks (64-64 actor and critic), batch 64, one
gradient step per env step and OU action noise for SB3; only steps after learning starts are
timed.
"""

from __future__ import annotations

import os
import time

import gymnasium as gym
import torch

from divrepro.algos.ddpg import DDPGConfig
from divrepro.algos.ddpg_trainer import DDPGTrainer
from divrepro.bench.gridworld import BenchRow, sb3_rate
from divrepro.core.numerics import bench_keys
from divrepro.sections.mujoco import ROUND1_NETWORK

ENV_ID = "HalfCheetah-v5"


def time_divrepro_ddpg(method: str, n_seeds: int, steps: int, warmup: int,
                       threads: int = 1) -> BenchRow:
    torch.set_num_threads(threads)
    # like for like with SB3's DDPG below: one update per env step, no observation
    # normalisation or critic L2 (the round1 network; the baselines network does half the
    # updates, so its steps/s are not SB3's work)
    cfg = DDPGConfig(method=method, total_steps=warmup + steps, learning_starts=warmup,
                     **ROUND1_NETWORK, layer_norm=method == "ddpg-param")
    trainer = DDPGTrainer(cfg, lambda: gym.make(ENV_ID), list(range(n_seeds)))
    trainer.run(until=warmup)
    start = time.perf_counter()
    trainer.run()
    elapsed = time.perf_counter() - start
    trainer.close()
    return BenchRow(f"divrepro {method}", n_seeds, steps / elapsed, threads)


def time_sb3_ddpg(steps: int, warmup: int, threads: int = 1) -> BenchRow | None:
    """SB3's DDPG with our sizes (if the ``bench`` extra is installed)."""
    try:
        import numpy as np
        from stable_baselines3 import DDPG
        from stable_baselines3.common.noise import OrnsteinUhlenbeckActionNoise
    except ImportError:
        return None

    torch.set_num_threads(threads)
    env = gym.make(ENV_ID)
    act_dim = env.action_space.shape[0]
    cfg = DDPGConfig()
    model = DDPG("MlpPolicy", env, learning_rate=cfg.actor_lr, buffer_size=warmup + steps,
                 learning_starts=warmup, batch_size=cfg.batch_size, tau=cfg.tau, gamma=cfg.gamma,
                 train_freq=1, gradient_steps=1,
                 action_noise=OrnsteinUhlenbeckActionNoise(np.zeros(act_dim),
                                                           cfg.ou_sigma * np.ones(act_dim)),
                 policy_kwargs={"net_arch": list(cfg.hidden)}, device="cpu", seed=0, verbose=0)
    return BenchRow("stable-baselines3 DDPG", 1, sb3_rate(model, warmup + steps, warmup),
                    threads)


def run_mujoco_bench(methods: list[str], seed_counts: list[int], steps: int, warmup: int,
                     with_sb3: bool, threads: int = 1) -> tuple[list[BenchRow], dict[str, str]]:
    rows = []
    if with_sb3:
        sb3 = time_sb3_ddpg(steps, warmup, threads)
        if sb3 is not None:
            rows.append(sb3)
    for method in methods:
        for n in seed_counts:
            rows.append(time_divrepro_ddpg(method, n, steps, warmup, threads))
    machine = {"cpus": str(os.cpu_count()), **bench_keys(), "torch": torch.__version__,
               "env": ENV_ID,
               "timed_steps": str(steps), "warmup_steps": str(warmup)}
    return rows, machine
