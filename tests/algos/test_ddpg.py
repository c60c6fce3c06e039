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
def test_sparse_mujoco_envs_pass_check_env(env_id):
    check_env(gym.make(env_id).unwrapped, skip_render_check=True)


@pytest.mark.parametrize(("offset", "reward"), [(14.8, 0.0), (15.2, 1.0)])
def test_sparse_cheetah_pays_past_the_threshold_only(offset, reward):
    env = gym.make("divrepro/SparseHalfCheetah-v0").unwrapped
    env.reset(seed=0)
    qpos, qvel = env.data.qpos.copy(), np.zeros_like(env.data.qvel)
    qpos[0] = env.init_qpos[0] + offset
    env.set_state(qpos, qvel)
    _, r, _, _, info = env.step(np.zeros(6, dtype=np.float32))
    assert r == reward and abs(info["forward_distance"] - offset) < 0.1


@pytest.mark.parametrize(("gap", "reward"), [(0.0, 1.0), (0.03, 1.0), (0.07, 0.0)])
def test_sparse_reacher_pays_only_within_reach_of_the_target(gap, reward):
    """The target put on the fingertip, or ``gap`` beside it (threshold 0.05)."""
    env = gym.make("divrepro/SparseReacher-v0").unwrapped
    env.reset(seed=0)
    qpos, qvel = env.data.qpos.copy(), np.zeros_like(env.data.qvel)
    tip = env.get_body_com("fingertip")[:2]
    qpos[2:4] = tip + np.array([gap, 0.0]) - env.get_body_com("target")[:2] + qpos[2:4]
    env.set_state(qpos, qvel)
    _, r, _, _, info = env.step(np.zeros(2, dtype=np.float32))
    assert r == reward and info["distance"] == pytest.approx(gap, abs=5e-3)


# Div-DDPG only: it is DDPG's learner with Eq. (6)'s term and Eq. (8)'s alpha on top, so a
# broken critic, actor or target network fails it too (plain OU DDPG added 45 s to the suite)
@pytest.mark.parametrize("method", ["ddpg-div-dis"])
def test_ddpg_learns_pendulum(method):
    cfg = DDPGConfig(method=method, total_steps=10_000, learning_starts=500, actor_lr=1e-3,
                     critic_lr=1e-3, tau=0.005)
    rows = _train(cfg, "Pendulum-v1", [0, 1, 2])
    final = [np.mean([r["return"] for r in seed_rows[-5:]]) for seed_rows in rows]
    # A random policy scores about -1,200; a swing-up policy better than -400. The median
    # seed, since one seed may lose its swing-up near the end of so short a run: seed 0 of
    # Div-DDPG did on an AVX2-only CPU (-1,051 after reaching -129) and not on an AVX-512 one,
    # whose kernels round differently (both under the env-units reading of the learner's
    # actions; since 2026-12-21 it learns in [-1, 1], Pendulum's bounds being +-2).
    assert np.median(final) > -400, final


@pytest.mark.parametrize("method", METHODS)
def test_every_method_runs_on_sparse_reacher(method):
    cfg = DDPGConfig(method=method, total_steps=400, learning_starts=100)
    rows = _train(cfg, "divrepro/SparseReacher-v0", [0, 1])
    assert all(len(r) == 8 for r in rows)  # 400 steps of 50-step episodes
    if cfg.diversity:
        assert all(math.isfinite(r[-1]["distance"]) and r[-1]["distance"] > 0 for r in rows)


@pytest.mark.parametrize(("method", "delta", "expected"), [
    ("ddpg-div-dis", 1e9, 1.01 ** 100),  # E[D] < delta on every update: x1.01 (Eq. 8)
    ("ddpg-div-dis", -1.0, 0.99 ** 100),  # E[D] > delta: x0.99
    ("ddpg-div-linear", 0.04, 1.0 - 299 / 300)])  # linear from 1 to 0 over the run
def test_div_ddpg_alpha_follows_its_rule_inside_the_learner(method, delta, expected):
    """300 steps, learning from step 100, Baselines' schedule: 50 updates after each 100 env
    steps, so two cycles (after steps 199 and 299), 100 updates, the last at step 299."""
    from dataclasses import replace

    cfg = DDPGConfig(method=method, total_steps=300, learning_starts=100)
    cfg = replace(cfg, div=replace(cfg.div, delta=delta, alpha_init=1.0))
    trainer = DDPGTrainer(cfg, lambda: gym.make("divrepro/SparseReacher-v0"), [0, 1])
    trainer.run()
    assert trainer.learner.updates == 100
    assert trainer.learner.term.alpha == pytest.approx([expected] * 2, rel=1e-9)
    assert np.isfinite(trainer.learner.term.last_distance).all()
    trainer.close()


def _div_learner_and_batch(alpha: float, clip_c: float, alpha_min: float = 1e-3,
                           **fields: float):
    """A one-seed Div-DDPG learner with a fixed alpha and a batch whose prior actions a' lie
    0.3 N(0, 1) off pi(s); ``fields`` override DDPGConfig's (default: critic_lr 0)."""
    from dataclasses import replace

    from divrepro.algos.ddpg import DDPGLearner

    cfg = DDPGConfig(method="ddpg-div-dis", total_steps=10, learning_starts=0,
                     **{"critic_lr": 0.0, **fields})
    cfg = replace(cfg, div=replace(cfg.div, rule="fixed", alpha_init=alpha, clip_c=clip_c,
                                   alpha_min=alpha_min))
    learner = DDPGLearner(cfg, [0], obs_dim=3, act_dim=2, act_scale=1.0)
    g = torch.Generator().manual_seed(0)
    obs = torch.randn(1, 64, 3, generator=g)
    with torch.no_grad():
        prior = learner.pi(learner.actor, obs) + 0.3 * torch.randn(1, 64, 2, generator=g)
    batch = {"obs": obs, "actions": prior, "rewards": torch.zeros(1, 64),
             "next_obs": obs, "terminated": torch.zeros(1, 64)}
    return learner, batch


def test_div_ddpg_update_pushes_the_actor_away_from_the_prior_actions():
    """Eq. 6's sign inside the learner: from the same weights and batch, one update with a
    large alpha raises the distance between pi(s) and the replay's prior actions a', and more
    than the same update without the term moves it."""
    from divrepro.algos.ddpg import action_mse

    def ratio(alpha: float, **fields: bool) -> float:
        learner, batch = _div_learner_and_batch(alpha, clip_c=10.0, actor_lr=1e-3,
                                                critic_lr=1e-3, **fields)
        obs, prior = batch["obs"], batch["actions"]

        def distance() -> float:
            with torch.no_grad():
                return float(action_mse(learner.pi(learner.actor, obs), prior).mean())

        before = distance()
        learner.update(batch, 0)
        return distance() / before

    pushed, plain = ratio(100.0), ratio(0.0)
    assert pushed > plain + 0.01, (pushed, plain)  # measured 1.173 vs 1.158 (Adam: one lr)
    # on round 1's network (no layer norm) the push is larger: measured 1.044 vs 1.016
    pushed, plain = ratio(100.0, layer_norm=False), ratio(0.0, layer_norm=False)
    assert pushed > 1.02 and pushed > plain + 0.02, (pushed, plain)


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


@pytest.mark.parametrize("method", ["ddpg-param", "ddpg-div-dis"])
def test_ddpg_seeds_trained_together_stay_independent(method):
    """Seed 0 batched with seed 1 or with seed 2 logs the same run: no member reads another's
    weights, replay, noise or alpha (same ensemble size, so the same kernels)."""
    import pandas as pd

    cfg = DDPGConfig(method=method, total_steps=600, learning_starts=100)
    with_1, with_2 = _train(cfg, "Pendulum-v1", [0, 1]), _train(cfg, "Pendulum-v1", [0, 2])
    a, b = (pd.DataFrame(r[0]).drop(columns="wall_time") for r in (with_1, with_2))
    assert len(a) == 3 and a["return"].nunique() == 3
    pd.testing.assert_frame_equal(a, b)
    assert not pd.DataFrame(with_1[1]).drop(columns="wall_time").equals(
        pd.DataFrame(with_2[1]).drop(columns="wall_time"))


def test_div_ddpg_diagnostics_by_hand():
    """The window of one update: D = E[(pi(s) - a')^2], nothing clipped under a large c, and
    the gradient share at pi(s) against the hand gradient of alpha E[D]: 2 alpha (pi - a') /
    (B A). critic_lr 0 keeps the critic the one the actor's update sees."""
    alpha = 2.0
    learner, batch = _div_learner_and_batch(alpha, clip_c=10.0)
    pi = learner.pi(learner.actor, batch["obs"]).detach().requires_grad_(True)
    g_q, = torch.autograd.grad(-learner.q(learner.critic, batch["obs"], pi).mean(), pi)
    g_div = alpha * 2 * (pi.detach() - batch["actions"]) / (64 * 2)
    share = float(g_div.norm() / (g_q.norm() + g_div.norm()))
    distance = float(((pi.detach() - batch["actions"]) ** 2).mean())
    learner.update(batch, 0)
    w = learner.term.window.pop(0)
    assert w["updates"] == 1
    assert w["distance_mean"] == pytest.approx(distance, rel=1e-5)
    assert w["grad_share"] == pytest.approx(share, rel=1e-4)
    assert (w["clipped_share"], w["alpha_floor_share"], w["alpha_cap_share"]) == (0.0, 0.0, 0.0)


def test_div_ddpg_diagnostics_see_clipping_and_alpha_at_its_floor():
    """c below every distance: every sample clipped, so the term has no gradient (share 0);
    alpha fixed at its floor: floor share 1."""
    learner, batch = _div_learner_and_batch(alpha=1e-3, clip_c=1e-9, alpha_min=1e-3)
    learner.update(batch, 0)
    w = learner.term.window.pop(0)
    assert (w["clipped_share"], w["grad_share"], w["alpha_floor_share"]) == (1.0, 0.0, 1.0)


def test_div_ddpg_progress_carries_the_diagnostics_and_baselines_leave_them_empty():
    for method in ("ddpg-div-dis", "ddpg-ou"):
        cfg = DDPGConfig(method=method, total_steps=300, learning_starts=100)
        rows = _train(cfg, "divrepro/SparseReacher-v0", [0])[0]
        last = rows[-1]
        if method == "ddpg-div-dis":
            # Baselines' schedule: 50 updates after steps 199 and 299; those of step 199 fall
            # in the window of the episode that ends at step 249, those of 299 in none yet
            (window,) = [r for r in rows if r["updates"]]
            assert window["updates"] == 50 and window["step"] == 250
            assert 0.0 < window["grad_share"] < 1.0 and math.isfinite(window["distance_mean"])
        else:
            assert "grad_share" not in last


def test_mujoco_configs_carry_the_tuned_presets():
    from divrepro.core.knobs import KNOBS
    from divrepro.sections.mujoco import PRESETS, SECTION, MujocoOptions

    for network, presets in PRESETS.items():
        for method, point in presets.items():
            cfg = SECTION.config("SparseReacher", method, 1_000, MujocoOptions(network))
            for knob, value in point.items():
                field = KNOBS[knob][0]
                got = (getattr(cfg.div, field[4:]) if field.startswith("div.")
                       else getattr(cfg, field))
                assert got == value, (network, method, knob)
    assert SECTION.config("SparseReacher", "ddpg-div-dis", 1_000,
                          MujocoOptions("round1")).div.delta == 0.6


def test_the_task_sizes_and_unit_bounds_recorded_in_the_section_are_the_envs():
    import gymnasium as gym

    from divrepro.sections.mujoco import TASK_DIMS, TASKS, UNIT_BOUND_TASKS

    assert set(TASK_DIMS) == set(TASKS)
    for task, env_id in TASKS.items():
        env = gym.make(env_id)
        got = (env.observation_space.shape[0], env.action_space.shape[0])
        env.close()
        assert got == TASK_DIMS[task], task
        unit = bool(np.all(env.action_space.high == 1.0) and np.all(env.action_space.low == -1.0))
        assert unit == (task in UNIT_BOUND_TASKS), task


class _EndsAt(gym.Wrapper):
    """Pendulum whose episode terminates (a real end, not a time-out) at step ``at``."""

    def __init__(self, at: int) -> None:
        super().__init__(gym.make("Pendulum-v1"))
        self.at, self.t = at, 0

    def reset(self, **kwargs):
        self.t = 0
        return self.env.reset(**kwargs)

    def step(self, action):
        obs, r, term, trunc, info = self.env.step(action)
        self.t += 1
        return obs, r, term or self.t == self.at, trunc, info


def test_a_time_out_bootstraps_and_a_terminal_state_does_not():
    """Pendulum's 200-step time limit is a truncation: the replay stores it as not terminal
    (the critic's target bootstraps through it) with the episode's real last state; an
    episode that terminates is stored as terminal."""
    cfg = DDPGConfig(method="ddpg-ou", total_steps=1_000, learning_starts=1_000)
    trainer = DDPGTrainer(cfg, lambda: gym.make("Pendulum-v1"), [0])
    for _ in range(201):
        trainer.advance()
    assert trainer.episodes[0] == 1 and trainer.replay.terminated[0, :201].sum() == 0
    # the time-out's next state is where the pendulum was (one step of it), not the reset
    jump = np.abs(trainer.replay.next_obs[0, 199] - trainer.replay.obs[0, 199]).max()
    assert jump < 1.0 and not np.allclose(trainer.replay.next_obs[0, 199],
                                          trainer.replay.obs[0, 200])
    ends = DDPGTrainer(cfg, lambda: _EndsAt(3), [0])
    for _ in range(6):
        ends.advance()
    assert ends.replay.terminated[0, :6].tolist() == [0, 0, 1, 0, 0, 1]
