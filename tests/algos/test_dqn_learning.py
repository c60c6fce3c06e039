"""A correct DQN must solve a small sparse grid; Div-DQN must too (the same learner)."""

import numpy as np
import pytest

from divrepro.algos.dqn import DQNConfig
from divrepro.algos.dqn_trainer import VectorDQNTrainer
from divrepro.envs.gridworld import VecGridworld
from divrepro.sections.gridworld import encode_coordinates


@pytest.mark.parametrize("method", ["dqn", "div-dqn"])
def test_solves_sparse_8x8(method):
    seeds = [0, 1, 2, 3]
    cfg = DQNConfig(method=method, total_steps=8_000, learning_starts=500, lr=1e-3,
                    target_update=100, exploration_fraction=0.3)
    env = VecGridworld(len(seeds), 8, "sparse", max_steps=32)
    trainer = VectorDQNTrainer(cfg, env, seeds, encode_coordinates(8), 2, 4)
    trainer.run()
    rows = trainer.rows
    success = [np.mean([r["success"] for r in seed_rows[-10:]]) for seed_rows in rows]
    # A greedy policy with epsilon 0.02 reaches the goal nearly always once learned.
    assert np.mean(success) >= 0.9, success
    lengths = [np.mean([r["length"] for r in seed_rows[-10:]]) for seed_rows in rows]
    assert np.mean(lengths) < 20, lengths  # shortest path is 14 steps


@pytest.mark.parametrize("timeout_terminal", [False, True])
def test_a_time_out_bootstraps_unless_the_convention_makes_it_terminal(timeout_terminal):
    """What the replay stores at a time-out decides the TD target (Eq. 1: no bootstrap past a
    terminal state). Round 1's convention (`--timeouts bootstrap`) stores a time-out as not
    terminal, and its next state as the state reached, not the reset one; `--timeouts
    terminal` (the paper's baseline conditions) stores it as terminal. A goal reached is
    terminal under both."""
    cfg = DQNConfig(method="dqn", total_steps=100, learning_starts=100)
    env = VecGridworld(2, 5, "sparse", max_steps=3, timeout_terminal=timeout_terminal)
    trainer = VectorDQNTrainer(cfg, env, [0, 1], encode_coordinates(5), 2, 4)
    for step in range(6):  # two time-outs per seed: steps 2 and 5 (the goal is 8 steps away)
        trainer.collect(step)
    stored = trainer.replay.terminated[:, :6]
    expected = np.zeros((2, 6))
    expected[:, [2, 5]] = float(timeout_terminal)
    assert stored.tolist() == expected.tolist()
    # the next state stored at the time-out is where the agent stood, one move from the state
    # before it; the following row starts from the reset corner
    start = encode_coordinates(5)(np.zeros((1, 2)))[0]
    moved = np.abs(trainer.replay.next_obs[:, 2] - trainer.replay.obs[:, 2]).sum(axis=1)
    assert np.all(moved <= 0.5 + 1e-6)  # one cell is 0.5 in [-1, 1] coordinates
    assert np.allclose(trainer.replay.obs[:, 3], start)
    # a reached goal is terminal either way
    goal_env = VecGridworld(1, 2, "sparse", max_steps=50, timeout_terminal=timeout_terminal)
    goal = VectorDQNTrainer(cfg, goal_env, [0], encode_coordinates(2), 2, 4)
    for step in range(50):
        goal.collect(step)
        if goal.episodes[0] >= 1:
            break
    t = goal.replay.ptr - 1
    assert goal.replay.rewards[0, t] == 1.0 and goal.replay.terminated[0, t] == 1.0
