"""A hyperparameter grid trained as one ensemble: every member equals its solo run."""

import dataclasses

import numpy as np
import pandas as pd
import pytest
import torch

from divrepro.algos.dqn import DQNConfig
from divrepro.algos.dqn_trainer import VectorDQNTrainer
from divrepro.core.config import DiversityConfig
from divrepro.core.diversity_term import AlphaSchedule
from divrepro.core.members import check_members
from divrepro.envs.gridworld import VecGridworld
from divrepro.sections.gridworld import encode_coordinates

BASE = DQNConfig(method="div-dqn", total_steps=1_500, learning_starts=200)
MEMBERS = [
    BASE,
    dataclasses.replace(BASE, div=DiversityConfig(delta=1e-2, clip_c=1e-1, alpha_init=3.0)),
    dataclasses.replace(BASE, div=DiversityConfig(rule="fixed", alpha_init=0.5, clip_c=0.05),
                        eps_final=0.2, exploration_fraction=0.5),
    dataclasses.replace(BASE, div=DiversityConfig(rule="linear", alpha_init=2.0)),
    dataclasses.replace(BASE, div=DiversityConfig(alpha_min=0.25, alpha_max=2.0, delta=0.0)),
]
SEEDS = [1000, 1000, 1001, 1002, 1001]


def _trainer(cfgs, seeds):
    return VectorDQNTrainer(cfgs[0], VecGridworld(len(seeds), 10, "sparse"), seeds,
                            encode_coordinates(10), 2, 4, members=cfgs)


def test_every_member_of_a_grid_equals_its_solo_run():
    # 900 steps (700 updates) of each; test_schedules_by_hand works MEMBERS' 1,500 by hand
    members = [dataclasses.replace(m, total_steps=900) for m in MEMBERS]
    grid = _trainer(members, SEEDS)
    grid.run()
    for k, (cfg, seed) in enumerate(zip(members, SEEDS)):
        solo = _trainer([cfg], [seed])
        solo.run()
        got = pd.DataFrame(grid.rows[k]).drop(columns="wall_time")
        want = pd.DataFrame(solo.rows[0]).drop(columns="wall_time")
        assert len(want) > 5 and want["updates"].sum() > 600
        pd.testing.assert_frame_equal(got, want)
        for p_grid, p_solo in zip(grid.learner.online.parameters(),
                                  solo.learner.online.parameters()):
            assert torch.equal(p_grid[k : k + 1], p_solo)
    # the settings really differed: fixed, floored and linear alphas; same seed, other runs
    alpha = grid.learner.term.alpha
    assert alpha[2] == 0.5 and alpha[4] == 0.25
    left = 1 - (grid.learner.updates + 199) / members[3].total_steps
    assert alpha[3] == pytest.approx(2.0 * left, abs=0.01)
    assert not pd.DataFrame(grid.rows[0]).drop(columns="wall_time").equals(
        pd.DataFrame(grid.rows[1]).drop(columns="wall_time"))


def test_dqn_and_div_dqn_on_both_grids_as_one_ensemble_equal_their_solo_runs():
    """Table 1's merged cells: DQN (its own lr and epsilon decay) and Div-DQN members, on the
    sparse and the deceptive grid of one size, in one ensemble; each equals its run alone,
    logs (a DQN member logs no alpha) and weights."""
    dqn = DQNConfig(method="dqn", total_steps=900, learning_starts=200, lr=1e-4,
                    exploration_fraction=0.3)
    div = DQNConfig(method="div-dqn", total_steps=900, learning_starts=200,
                    div=DiversityConfig(rule="fixed", alpha_init=0.1, clip_c=0.01))
    members = [(dqn, 0, "sparse"), (dqn, 1, "deceptive"), (div, 0, "sparse"),
               (div, 0, "deceptive"), (dqn, 2, "sparse")]

    def trainer(group):
        cfgs = [c for c, _, _ in group]
        env = VecGridworld(len(group), 10, [r for _, _, r in group])
        return VectorDQNTrainer(cfgs[0], env, [s for _, s, _ in group],
                                encode_coordinates(10), 2, 4, members=cfgs)

    grid = trainer(members)
    grid.run()
    for k, member in enumerate(members):
        solo = trainer([member])
        solo.run()
        got = pd.DataFrame(grid.rows[k]).drop(columns="wall_time")
        want = pd.DataFrame(solo.rows[0]).drop(columns="wall_time")
        assert len(want) > 5
        pd.testing.assert_frame_equal(got, want)
        for p_grid, p_solo in zip(grid.learner.online.parameters(),
                                  solo.learner.online.parameters()):
            assert torch.equal(p_grid[k : k + 1], p_solo)
        assert want["alpha"].isna().all() == (member[0] is dqn)
    # the grids really differed: the same DQN seed on the other grid is another run
    other = trainer([(dqn, 0, "deceptive")])
    other.run()
    assert not pd.DataFrame(other.rows[0]).drop(columns="wall_time").equals(
        pd.DataFrame(grid.rows[0]).drop(columns="wall_time"))


def test_noisy_members_with_their_own_sigma0_equal_their_solo_runs():
    base = DQNConfig(method="noisy-dqn", total_steps=800, learning_starts=200)
    cfgs = [base, dataclasses.replace(base, noisy_sigma0=0.1)]
    grid = _trainer(cfgs, [1000, 1000])
    grid.run()
    for k, cfg in enumerate(cfgs):
        solo = _trainer([cfg], [1000])
        solo.run()
        for p_grid, p_solo in zip(grid.learner.online.parameters(),
                                  solo.learner.online.parameters()):
            assert torch.equal(p_grid[k : k + 1], p_solo)
    sigma = grid.learner.online.layers[0].bias_sigma
    assert not torch.equal(sigma[0], sigma[1])


def test_schedules_by_hand():
    sch = AlphaSchedule.of(MEMBERS)
    assert sch.rule.tolist() == ["distance", "distance", "fixed", "linear", "distance"]
    # epsilon: 1 -> 0.02 over 150 steps; member 2: 1 -> 0.2 over 750 steps
    trainer = _trainer(MEMBERS, SEEDS)
    eps = trainer.epsilon(75)
    assert eps[0] == pytest.approx(1.0 - 0.5 * 0.98) and eps[2] == pytest.approx(1.0 - 0.1 * 0.8)
    assert trainer.epsilon(10_000).tolist() == pytest.approx([0.02, 0.02, 0.2, 0.02, 0.02])
    alpha = sch.next(np.array([1.0, 1.0, 0.5, 2.0, 2.0]), np.zeros(5), 750)
    # Eq. 8 up (D = 0 <= delta), Eq. 8 up, fixed, linear half-way, Eq. 8 up but capped at 2
    assert alpha.tolist() == pytest.approx([1.01, 1.01, 0.5, 1.0, 2.0])
    # delta = 0 for the last member: D = 0.1 > 0, so alpha falls (Eq. 8: 0.5 x 0.99), and from
    # just above the floor it would fall below 0.25 (0.252 x 0.99 = 0.2495): floored there
    assert sch.next(np.full(5, 0.5), np.full(5, 0.1), 0)[4] == pytest.approx(0.495)
    assert sch.next(np.full(5, 0.252), np.full(5, 0.1), 0)[4] == 0.25


def test_members_must_share_the_rest():
    with pytest.raises(ValueError, match="gamma"):
        check_members([BASE, dataclasses.replace(BASE, gamma=0.9)])
    check_members([BASE, dataclasses.replace(BASE, method="dqn", lr=1e-4)])  # one network
    with pytest.raises(ValueError, match="method"):
        check_members([BASE, dataclasses.replace(BASE, method="noisy-dqn")])


@pytest.mark.parametrize("method", ["ddpg-div-dis", "ddpg-ou", "ddpg-param"])
def test_ddpg_members_with_their_own_settings_equal_their_solo_runs(method):
    """Div-DDPG members differ in delta, c, alpha_0 and the rule; OU members in sigma;
    parameter-noise members in the target distance: each equals its run alone."""
    import gymnasium as gym

    import divrepro.envs  # noqa: F401  (registers SparseReacher)
    from divrepro.algos.ddpg import DDPGConfig
    from divrepro.algos.ddpg_trainer import DDPGTrainer

    base = DDPGConfig(method=method, total_steps=400, learning_starts=100)
    other = {"ddpg-div-dis": {"div": DiversityConfig(delta=0.5, clip_c=0.05, alpha_init=3.0,
                                                     alpha_max=100.0)},
             "ddpg-ou": {"ou_sigma": 0.6}, "ddpg-param": {"param_delta": 10.0}}[method]
    cfgs = [base, dataclasses.replace(base, **other)]
    if method == "ddpg-div-dis":
        cfgs.append(dataclasses.replace(base, div=DiversityConfig(rule="fixed", alpha_init=0.3,
                                                                  clip_c=1.0)))
    seeds = [1000, 1000, 1001][: len(cfgs)]

    def train(members, member_seeds):
        t = DDPGTrainer(members[0], lambda: gym.make("divrepro/SparseReacher-v0"),
                        member_seeds, members=members)
        t.run()
        t.close()
        return t

    grid = train(cfgs, seeds)
    for k, (cfg, seed) in enumerate(zip(cfgs, seeds)):
        solo = train([cfg], [seed])
        pd.testing.assert_frame_equal(pd.DataFrame(grid.rows[k]).drop(columns="wall_time"),
                                      pd.DataFrame(solo.rows[0]).drop(columns="wall_time"))
        for p_grid, p_solo in zip(grid.learner.actor.parameters(),
                                  solo.learner.actor.parameters()):
            assert torch.equal(p_grid[k : k + 1], p_solo)
    # the settings really differed: same seed, other runs
    assert not torch.equal(next(grid.learner.actor.parameters())[0],
                           next(grid.learner.actor.parameters())[1])
