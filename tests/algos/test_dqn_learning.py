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
