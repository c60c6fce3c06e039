"""DDPG family: exploration pieces against hand values, learning on Pendulum, sparse tasks."""

import math

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env

import divrepro.envs  # noqa: F401
from divrepro.algos.ddpg import (
    METHODS,
    DDPGConfig,
    action_rms_distance,
    adapt_param_sigma,
    ou_step,
)
from divrepro.algos.ddpg_trainer import DDPGTrainer


def test_ou_step_by_hand():
    x = np.array([1.0, -2.0])
    out = ou_step(x, theta=0.15, sigma=0.2, dt=0.01, normal=np.array([0.5, 0.0]))
    assert out.tolist() == pytest.approx([1.0 - 0.0015 + 0.2 * 0.1 * 0.5, -2.0 + 0.003])


def test_param_noise_adaptation_by_hand():
    sigma = np.array([0.2, 0.2])
    out = adapt_param_sigma(sigma, np.array([0.1, 0.3]), delta=0.2)
    assert out.tolist() == pytest.approx([0.202, 0.2 / 1.01])
    a = torch.zeros(1, 2, 2)
    b = torch.tensor([[[1.0, 1.0], [1.0, 1.0]]])
    assert action_rms_distance(a, b).item() == pytest.approx(1.0)
    b[0, 0, 0] = 3.0  # mean of squares (9 + 1 + 1 + 1) / 4 = 3
    assert action_rms_distance(a, b).item() == pytest.approx(math.sqrt(3.0))


@pytest.mark.parametrize("env_id", ["divrepro/SparseHalfCheetah-v0", "divrepro/SparseReacher-v0"])
def test_sparse_mujoco_envs(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    env.reset(seed=0)
    rewards = [env.step(env.action_space.sample())[1] for _ in range(20)]
    assert set(rewards) <= {0.0, 1.0}


def test_sparse_cheetah_pays_past_the_threshold():
    env = gym.make("divrepro/SparseHalfCheetah-v0").unwrapped
    env.reset(seed=0)
    qpos, qvel = env.data.qpos.copy(), env.data.qvel.copy()
    qpos[0] = env.init_qpos[0] + 15.5
    env.set_state(qpos, qvel)
    _, r, *_ = env.step(np.zeros(6, dtype=np.float32))
    assert r == 1.0


@pytest.mark.parametrize("method", ["ddpg-ou", "ddpg-div-dis"])
def test_ddpg_learns_pendulum(method):
    cfg = DDPGConfig(method=method, total_steps=10_000, learning_starts=500, actor_lr=1e-3,
                     critic_lr=1e-3, tau=0.005)
    rows = _train(cfg, "Pendulum-v1", [0, 1])
    final = [np.mean([r["return"] for r in seed_rows[-5:]]) for seed_rows in rows]
    # A random policy scores about -1,200; a swing-up policy better than -400.
    assert np.mean(final) > -400, final


@pytest.mark.parametrize("method", METHODS)
def test_every_method_runs_on_sparse_reacher(method):
    cfg = DDPGConfig(method=method, total_steps=400, learning_starts=100)
    rows = _train(cfg, "divrepro/SparseReacher-v0", [0, 1])
    assert all(len(r) == 8 for r in rows)  # 400 steps of 50-step episodes
    if cfg.diversity:
        assert rows[0][-1]["alpha"] is not None and rows[0][-1]["distance"] is not None


def test_mujoco_cli_smoke_and_report(tmp_path):
    import subprocess
    import sys

    runs = tmp_path / "runs"
    cmd = [sys.executable, "-m", "divrepro.cli.app", "mujoco", "--task", "SparseReacher",
           "--method", "ddpg-div-dis", "--method", "ddpg-param", "--seeds", "1",
           "--budget", "smoke", "--steps", "300", "--runs-dir", str(runs)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    d = runs / "mujoco" / "SparseReacher" / "ddpg-div-dis" / "seed-0"
    assert {"config.json", "progress.csv", "result.json"} <= {p.name for p in d.iterdir()}
    r = subprocess.run(cmd[:4] + ["--task", "Walker"], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "unknown --task" in r.stderr
    r = subprocess.run(cmd + ["--device", "tpu"], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--device" in r.stderr
    r = subprocess.run([sys.executable, "-m", "divrepro.cli.app", "report", "--runs-dir", str(runs),
                        "--out", str(tmp_path / "rep")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "rep" / "figures" / "mujoco_curves.png").is_file()


def _train(cfg: DDPGConfig, env_id: str, seeds: list[int]) -> list[list[dict]]:
    trainer = DDPGTrainer(cfg, lambda: gym.make(env_id), seeds)
    trainer.run()
    trainer.close()
    return trainer.rows
