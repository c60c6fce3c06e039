"""--device: auto / cpu / cuda resolve as documented, and the resolved device reaches the
trainer of every section (a GPU machine also compares cuda with cpu)."""

import pandas as pd
import pytest
import torch

from divrepro.core.device import resolve_device
from divrepro.core.errors import UserError


@pytest.mark.parametrize(("gpu", "name", "expected"), [
    (True, "auto", "cuda"), (False, "auto", "cpu"), (True, "cuda", "cuda"), (True, "cpu", "cpu"),
    (False, "cpu", "cpu")])
def test_resolution(monkeypatch, gpu, name, expected):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: gpu)
    assert resolve_device(name) == torch.device(expected)


def test_cuda_without_a_gpu_and_unknown_names_are_refused(monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    with pytest.raises(UserError, match="no CUDA GPU"):
        resolve_device("cuda")
    with pytest.raises(UserError, match="unknown --device 'tpu'"):
        resolve_device("tpu")


class Reached(Exception):
    pass


@pytest.mark.parametrize(("section", "cell", "method"), [
    ("gridworld", "sparse-6", "dqn"), ("mujoco", "SparseReacher", "ddpg-div-dis"),
    ("atari", "Freeway", "div-a2c-pro")])
def test_the_resolved_device_reaches_the_trainer(monkeypatch, tmp_path, section, cell, method):
    from divrepro.sections import SECTIONS
    from divrepro.sections.base import run_cell

    sec = SECTIONS[section]
    seen = []

    def make_trainer(cell, cfg, seeds, device, **options):
        seen.append(device)
        raise Reached

    monkeypatch.setattr(sec, "make_trainer", make_trainer)
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)  # "auto" must pick the GPU
    with pytest.raises(Reached):
        run_cell(sec, tmp_path, cell, method, [0], "smoke", device="auto")
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    with pytest.raises(Reached):
        run_cell(sec, tmp_path, cell, method, [0], "smoke", device="auto")
    assert seen == [torch.device("cuda"), torch.device("cpu")]


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA GPU")
def test_cuda_matches_cpu_within_tolerance():
    import gymnasium as gym

    from divrepro.algos.ddpg import DDPGConfig
    from divrepro.algos.ddpg_trainer import DDPGTrainer

    cfg = DDPGConfig(method="ddpg-ou", total_steps=600, learning_starts=100)
    rows = []
    for device in ("cpu", "cuda"):
        t = DDPGTrainer(cfg, lambda: gym.make("divrepro/SparseReacher-v0"), [0], device=device)
        t.run()
        assert next(t.learner.actor.parameters()).device.type == device
        rows.append(pd.DataFrame(t.rows[0]).drop(columns="wall_time"))
    pd.testing.assert_frame_equal(*rows, atol=1e-3, rtol=1e-3)
