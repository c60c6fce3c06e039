"""The DDPG network of OpenAI Baselines (2018) for every method: observation normalisation
and critic L2 by hand, the 50-per-100 schedule, the saturation diagnostic, and round 1's
network kept as an option."""

import gymnasium as gym
import numpy as np
import pytest
import torch

import divrepro.envs  # noqa: F401
from divrepro.algos.ddpg import DDPGConfig, critic_l2_penalty
from divrepro.algos.ddpg_trainer import DDPGTrainer
from divrepro.core.obs_norm import RunningObsNorm
from divrepro.sections.mujoco import SECTION, MujocoOptions


def test_running_obs_norm_by_hand():
    """Baselines' RunningMeanStd: sums start at 0 / 1e-2 / count 1e-2, variance floored at
    1e-2, inputs clipped to [-5, 5]."""
    norm = RunningObsNorm(2, 1)
    norm.update(np.array([[2.0], [0.0]]))
    norm.update(np.array([[4.0], [0.0]]))
    count, mean = 2.01, 6.0 / 2.01
    std = np.sqrt(20.01 / count - mean ** 2)  # member 0: about 1.022
    x = torch.tensor([[[4.0]], [[1.0]]])
    got = norm(x)
    assert got[0, 0, 0].item() == pytest.approx((4.0 - mean) / std, rel=1e-6)
    # member 1 saw only zeros: variance at its floor (std 0.1), so 1.0 -> 10 -> clipped to 5
    assert got[1, 0, 0].item() == 5.0
    again = RunningObsNorm(2, 1)
    again.load(norm.state())
    assert torch.equal(again(x), got)


def test_critic_l2_penalty_by_hand():
    w = [torch.ones(2, 3, 4), torch.full((2, 4, 4), 2.0)]
    # per member: 0.5 * 0.01 * (12 * 1 + 16 * 4)
    assert critic_l2_penalty(w, 0.01).tolist() == pytest.approx([0.38, 0.38])


def test_every_method_gets_the_baselines_network_and_round1_stays_an_option():
    for method in ("ddpg-ou", "ddpg-param", "ddpg-div-linear", "ddpg-div-dis"):
        cfg = SECTION.config("SparseReacher", method, 100_000, MujocoOptions())
        assert (cfg.layer_norm, cfg.obs_norm, cfg.critic_l2, cfg.rollout_steps,
                cfg.train_steps, cfg.actions) == (True, True, 1e-2, 100, 50, "unit")
        old = SECTION.config("SparseReacher", method, 100_000, MujocoOptions("round1"))
        assert (old.layer_norm, old.obs_norm, old.critic_l2, old.rollout_steps,
                old.train_steps, old.actions) == (method == "ddpg-param", False, 0.0, 1, 1, "env")
        spec = SECTION.run_spec("SparseReacher", method, 0, "paper", cfg, MujocoOptions())
        assert spec["network"] == "baselines" and spec["agent"]["obs_norm"] is True
        # config.json records the reading where it changes the run (bounds not +-1), and
        # round 1's and the +-1 tasks' configurations still match those run before it
        assert "actions" not in spec["agent"]
        pusher = SECTION.config("Pusher", method, 100_000, MujocoOptions())
        assert SECTION.run_spec("Pusher", method, 0, "paper", pusher,
                                MujocoOptions())["agent"]["actions"] == "unit"
        old_pusher = SECTION.config("Pusher", method, 100_000, MujocoOptions("round1"))
        assert "actions" not in SECTION.run_spec("Pusher", method, 0, "paper", old_pusher,
                                                 MujocoOptions("round1"))["agent"]
        old_spec = SECTION.run_spec("SparseReacher", method, 0, "paper", old,
                                    MujocoOptions("round1"))
        assert "network" not in old_spec  # round 1's configurations still match
    with pytest.raises(Exception, match="network"):
        MujocoOptions("tf1")


def test_the_schedule_is_50_updates_after_every_100_steps_and_obs_stats_see_every_step():
    cfg = DDPGConfig(method="ddpg-ou", total_steps=450, learning_starts=100)
    trainer = DDPGTrainer(cfg, lambda: gym.make("divrepro/SparseReacher-v0"), [0])
    seen = []
    for _ in range(450):
        trainer.advance()
        seen.append(trainer.learner.updates)
    # updates after steps 199, 299 and 399 (the first cycle that starts past step 100)
    assert seen[198] == 0 and seen[199] == 50 and seen[299] == 100 and seen[-1] == 150
    assert trainer.learner.obs_norm.count[0, 0] == pytest.approx(450 + 1e-2)
    trainer.close()


def test_saturated_share_is_the_actors_own_actions_at_the_bound():
    """An actor whose output layer's bias is pushed far out acts at its tanh bound in every
    dimension (share 1); OU noise added after it does not count."""
    cfg = DDPGConfig(method="ddpg-ou", total_steps=200, learning_starts=200)
    trainer = DDPGTrainer(cfg, lambda: gym.make("divrepro/SparseReacher-v0"), [0])
    rows = []
    for _ in range(50):
        trainer.advance()
    first = trainer.rows[0][-1]["saturated_share"]
    with torch.no_grad():
        trainer.learner.actor.layers[-1].bias.fill_(20.0)
    for _ in range(50):
        trainer.advance()
    rows = trainer.rows[0]
    assert len(rows) == 2 and 0.0 <= first < 1.0 and rows[1]["saturated_share"] == 1.0
    trainer.close()


def test_humanoid_logs_its_torso_height_and_lean_and_others_do_not():
    from divrepro.envs.posture import torso_lean

    assert torso_lean(np.array([1.0, 0.0, 0.0, 0.0])) == 0.0  # upright
    half = np.sqrt(0.5)  # 90 degrees about the y axis: lying down
    assert torso_lean(np.array([half, 0.0, half, 0.0])) == pytest.approx(np.pi / 2)
    cfg = DDPGConfig(method="ddpg-ou", total_steps=400, learning_starts=400)
    trainer = DDPGTrainer(cfg, lambda: gym.make("Humanoid-v5"), [0])
    while not trainer.rows[0]:  # a random humanoid falls within a few dozen steps
        trainer.advance()
    row = trainer.rows[0][0]
    assert row["length"] < 400 and 0.9 < row["torso_height"] < 1.5
    assert 0.0 <= row["torso_lean"] < np.pi
    trainer.close()
    reacher = DDPGTrainer(cfg, lambda: gym.make("divrepro/SparseReacher-v0"), [0])
    for _ in range(50):
        reacher.advance()
    assert reacher.rows[0][0]["torso_height"] is None
    reacher.close()
