"""Denormals flushed to zero while the gridworld trains: faster, and the same results."""

import numpy as np
import pandas as pd
import torch

from divrepro.algos.dqn import DQNConfig
from divrepro.algos.dqn_collectors import VectorDQNTrainer
from divrepro.core.precision import flush_denormals
from divrepro.envs.gridworld import VecGridworld
from divrepro.sections.gridworld import encode_coordinates

DENORMAL = 1e-39  # below float32's smallest normal, 1.18e-38


def test_flush_denormals_zeroes_them_inside_the_block_only():
    x = torch.tensor([DENORMAL])
    assert (x * 1.0).item() != 0.0
    with flush_denormals():
        assert (x * 1.0).item() == 0.0
    assert (x * 1.0).item() != 0.0
    with flush_denormals(False):
        assert (x * 1.0).item() != 0.0


def _denormals(tensors: list[torch.Tensor]) -> int:
    tiny = torch.finfo(torch.float32).tiny
    return sum(int(((t != 0) & (t.abs() < tiny)).sum()) for t in tensors)


def _run(flush: bool, monkeypatch) -> VectorDQNTrainer:
    monkeypatch.setattr(VectorDQNTrainer, "flush_denormals", flush)
    cfg = DQNConfig(method="div-dqn", total_steps=3_000, learning_starts=500)
    trainer = VectorDQNTrainer(cfg, VecGridworld(3, 20, "sparse"), [0, 1, 2],
                               encode_coordinates(20), 2, 4)
    trainer.run()
    return trainer


def test_a_gridworld_run_with_denormal_adam_moments_is_unchanged_by_the_flush(monkeypatch):
    plain, flushed = _run(False, monkeypatch), _run(True, monkeypatch)
    # dead ReLU units' first moments decay into the denormal range: the flush has work to do
    assert _denormals(plain.learner.optimizer.exp_avgs) > 0
    assert _denormals(flushed.learner.optimizer.exp_avgs) == 0
    for a, b in zip(plain.learner.online.parameters(), flushed.learner.online.parameters()):
        assert torch.equal(a, b)
    for k in range(3):
        assert len(plain.rows[k]) > 0
        got = pd.DataFrame(flushed.rows[k]).drop(columns="wall_time")
        want = pd.DataFrame(plain.rows[k]).drop(columns="wall_time")
        pd.testing.assert_frame_equal(got, want)
    np.testing.assert_array_equal(plain.learner.alpha, flushed.learner.alpha)
