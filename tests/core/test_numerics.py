"""What a run records of its numerics, and the portable mode's switches."""

import pytest
import torch

from divrepro.core import numerics
from divrepro.core.errors import UserError


def test_a_run_records_the_cpu_torch_dispatches_to_and_the_libraries():
    rec = numerics.record()
    assert rec["cpu"] and rec["isa"] == torch.backends.cpu.get_cpu_capability()
    assert rec["mkl"] and rec["onednn"] and rec["threads"] == torch.get_num_threads()
    assert rec["mode"] in numerics.MODES and isinstance(rec["flags"], list)
    # "model" is its own field, not the start of "model name"
    assert rec["family"] is None or rec["family"].replace("/", "").isdigit(), rec["family"]


def test_portable_is_refused_once_torch_has_read_its_switches(monkeypatch):
    for k in numerics.PORTABLE_ENV:
        monkeypatch.delenv(k, raising=False)
    monkeypatch.setenv(numerics.ENV_VAR, "native")  # apply_mode sets it; undone after
    with pytest.raises(UserError, match="before torch loads"):
        numerics.apply_mode("portable")  # torch is loaded in this process
    with pytest.raises(UserError, match="unknown --numerics"):
        numerics.apply_mode("fast")
    numerics.apply_mode("native")  # changes nothing, so it is allowed
    assert numerics.current_mode() == "native"
    for k, v in numerics.PORTABLE_ENV.items():
        monkeypatch.setenv(k, v)
    assert numerics.current_mode() == "portable"
    assert numerics.child_env()["ATEN_CPU_CAPABILITY"] == "avx2"
