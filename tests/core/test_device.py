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

    def make_trainer(cell, cfg, seeds, device, opts, members=None):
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


def test_tuning_trains_on_the_device_asked_for(monkeypatch, tmp_path):
    """`divrepro tune mujoco --device` reaches the trainer (it used to be validated, then
    dropped for the CPU)."""
    from divrepro.sections.mujoco import SECTION
    from divrepro.tuning import tune_cell

    seen = []

    def make_trainer(cell, cfg, seeds, device, opts, members=None):
        seen.append((device, len(members)))
        raise Reached

    monkeypatch.setattr(SECTION, "make_trainer", make_trainer)
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    with pytest.raises(Reached):
        tune_cell(SECTION, tmp_path, "SparseReacher", "ddpg-div-dis", {"clip_c": [1.0, 2.0]},
                  [1000], "smoke", device="cuda")
    assert seen == [(torch.device("cuda"), 2)]


def test_a_section_refuses_options_it_does_not_have(tmp_path):
    """Typed options: a misspelt option is an error, and so are another section's options."""
    from divrepro.sections.atari import AtariOptions
    from divrepro.sections.base import run_cell
    from divrepro.sections.gridworld import SECTION, GridworldOptions

    with pytest.raises(TypeError, match="obsx"):
        GridworldOptions(obsx="raw")  # type: ignore[call-arg]
    with pytest.raises(TypeError, match="takes GridworldOptions, not AtariOptions"):
        run_cell(SECTION, tmp_path, "sparse-6", "dqn", [0], "smoke",
                 options=AtariOptions(precision="bf16"))
    with pytest.raises(UserError, match="unknown --obs"):
        GridworldOptions(obs="pixels")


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
