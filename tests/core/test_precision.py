"""Denormals flushed to zero while the gridworld trains: faster, and the same results."""

import os

import numpy as np
import pandas as pd
import pytest
import torch

from divrepro.algos.dqn import DQNConfig
from divrepro.algos.dqn_trainer import VectorDQNTrainer
from divrepro.core.precision import denormals_flushed, flush_denormals
from divrepro.envs.gridworld import VecGridworld
from divrepro.sections.gridworld import encode_coordinates

DENORMAL = 1e-39  # below float32's smallest normal, 1.18e-38


def _supported() -> bool:
    supported = torch.set_flush_denormal(True)
    torch.set_flush_denormal(False)
    return supported


needs_flags = pytest.mark.skipif(not _supported(), reason="this CPU has no FTZ/DAZ flags")


@needs_flags
def test_flush_denormals_zeroes_them_inside_the_block_only():
    assert not denormals_flushed()  # nothing earlier left the flags on
    with flush_denormals():
        assert denormals_flushed()
        assert np.float32(DENORMAL) * np.float32(1.0) == 0.0  # numpy in this thread too
    assert not denormals_flushed()
    with flush_denormals(False):
        assert not denormals_flushed()


@needs_flags
def test_flush_denormals_restores_the_state_it_found():
    with flush_denormals():
        with flush_denormals():
            pass
        assert denormals_flushed()  # an inner block leaves the outer one flushing
    assert not denormals_flushed()
    torch.set_flush_denormal(True)
    try:
        with flush_denormals():
            pass
        assert denormals_flushed()  # set before the block: still set after it
    finally:
        torch.set_flush_denormal(False)
    with pytest.raises(RuntimeError), flush_denormals():
        raise RuntimeError
    assert not denormals_flushed()


def _denormals(tensors: list[torch.Tensor]) -> int:
    tiny = torch.finfo(torch.float32).tiny
    return sum(int(((t != 0) & (t.abs() < tiny)).sum()) for t in tensors)


def _run(flush: bool | None, monkeypatch) -> VectorDQNTrainer:
    if flush is not None:  # None: the learner's own default
        monkeypatch.setattr(VectorDQNTrainer, "flush_denormal_floats", flush)
    cfg = DQNConfig(method="div-dqn", total_steps=3_000, learning_starts=500)
    trainer = VectorDQNTrainer(cfg, VecGridworld(3, 20, "sparse"), [0, 1, 2],
                               encode_coordinates(20), 2, 4)
    trainer.run()
    return trainer


@needs_flags
def test_a_gridworld_run_with_denormal_adam_moments_is_unchanged_by_the_flush(monkeypatch):
    assert VectorDQNTrainer.flush_denormal_floats  # the gridworld learner flushes by default
    flushed, plain = _run(None, monkeypatch), _run(False, monkeypatch)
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
    np.testing.assert_array_equal(plain.learner.term.alpha, flushed.learner.term.alpha)


@pytest.mark.parametrize("native", [True, False])
def test_bf16_on_a_cpu_without_bf16_instructions_warns(native, monkeypatch, capsys):
    """Emulated bf16 (an AVX2-only CPU) is several times slower than fp32: the CLI says so."""
    from divrepro.cli import sweep
    from divrepro.core import precision

    monkeypatch.setattr(precision, "cpu_has_native_bf16", lambda: native)
    assert sweep.atari_options(None, None, "bf16").precision == "bf16"
    assert ("no bf16 instructions" in capsys.readouterr().err) is not native
    sweep.atari_options(None, None, "fp32")
    sweep.atari_options(None, None, "bf16", device="cuda")  # bf16 pays on a GPU: no warning
    assert capsys.readouterr().err == ""


def test_native_bf16_is_the_cpus_bf16_instructions():
    """avx512_bf16 or AMX, read from torch's CPU probes (not oneDNN's AVX-512 check)."""
    from divrepro.core.precision import cpu_has_native_bf16

    flags = open("/proc/cpuinfo").read().split() if os.path.exists("/proc/cpuinfo") else None
    if flags is None:
        pytest.skip("no /proc/cpuinfo to read the CPU's flags from")
    assert cpu_has_native_bf16() == ("avx512_bf16" in flags or "amx_tile" in flags)
