"""What makes a run's bits depend on the machine: recorded with every run, and pinned on request.

torch's CPU kernels take other code paths, which round differently, on other instruction sets:
MKL for BLAS (``MKL_CBWR``), oneDNN for convolutions and some matmuls (``ONEDNN_MAX_CPU_ISA``),
and ATen's own vectorised kernels (``ATEN_CPU_CAPABILITY``). Each switch is read once, when
torch loads. The ``portable`` mode caps all three at AVX2, an instruction set every x86-64 CPU
of the last decade has (Intel since Haswell, 2013; AMD since Zen, 2017), so a run should give
the same bits on any of them; ``native`` (the default) lets each library take its fastest path.

Nothing here imports torch at module level: the CLI sets the mode before torch loads.
"""

from __future__ import annotations

import os
import platform
import re
import sys
from typing import Any

from divrepro.core.errors import UserError

MODES = ("native", "portable")
PORTABLE_ENV = {"MKL_CBWR": "AVX2", "ONEDNN_MAX_CPU_ISA": "AVX2", "ATEN_CPU_CAPABILITY": "avx2"}
# every variable that changes which kernels run, or how many threads they use
RECORDED_ENV = ("MKL_CBWR", "ONEDNN_MAX_CPU_ISA", "DNNL_MAX_CPU_ISA", "ATEN_CPU_CAPABILITY",
                "MKL_ENABLE_INSTRUCTIONS", "MKL_DEBUG_CPU_TYPE", "OMP_NUM_THREADS",
                "MKL_NUM_THREADS")
ENV_VAR = "DIVREPRO_NUMERICS"  # the mode, for processes the CLI starts (sweeps, Ray workers)


def apply_mode(mode: str) -> dict[str, str]:
    """Set ``mode``'s variables in this process's environment (inherited by its children).

    Must run before torch loads: afterwards the libraries have read their switches, and a
    mode that would change them is refused. Returns the variables set.
    """
    if mode not in MODES:
        raise UserError(f"unknown --numerics {mode!r}; choose from {', '.join(MODES)}")
    wanted = PORTABLE_ENV if mode == "portable" else {}
    if "torch" in sys.modules and any(os.environ.get(k) != v for k, v in wanted.items()):
        raise UserError("--numerics portable must be chosen before torch loads (set "
                        + " ".join(f"{k}={v}" for k, v in PORTABLE_ENV.items()) + ")")
    os.environ.update(wanted)
    os.environ[ENV_VAR] = mode
    return dict(wanted)


def current_mode() -> str:
    """``portable`` when all of PORTABLE_ENV is in force, else ``native``."""
    on = all(os.environ.get(k) == v for k, v in PORTABLE_ENV.items())
    return "portable" if on else "native"


def _cpuinfo(field: str) -> str | None:
    """The first CPU's ``field`` in /proc/cpuinfo (Linux), None where there is none."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                key, sep, value = line.partition(":")
                if sep and key.strip() == field:
                    return value.strip()
    except OSError:
        pass
    return None


def cpu_model() -> str:
    """The CPU's model name (/proc/cpuinfo on Linux), else what platform says."""
    return _cpuinfo("model name") or platform.processor() or platform.machine()


def cpu_family() -> str | None:
    """'family/model' of the CPU (/proc/cpuinfo), e.g. '25/17': two CPUs with one model name
    ("AMD EPYC") can differ in instruction sets, hence in torch's rounding. None off Linux."""
    family, model = _cpuinfo("cpu family"), _cpuinfo("model")
    return f"{family}/{model}" if family and model else None


def cpu_flags() -> list[str]:
    """The instruction-set flags that change torch's kernels, as /proc/cpuinfo lists them."""
    wanted = ("avx", "avx2", "fma", "avx512f", "avx512_vnni", "avx512_bf16", "amx_tile",
              "amx_bf16")
    have = set((_cpuinfo("flags") or "").split())
    return [w for w in wanted if w in have]


def child_env() -> dict[str, str]:
    """The numerics variables in force, for processes started elsewhere (Ray workers)."""
    return {k: os.environ[k] for k in (*RECORDED_ENV, ENV_VAR) if k in os.environ}


def _library_versions() -> dict[str, str | None]:
    """MKL's and oneDNN's versions from torch's build description (torch loaded)."""
    import torch

    text = torch.__config__.show()
    mkl = re.search(r"Math Kernel Library Version ([\d.]+)", text)
    dnn = re.search(r"MKL-DNN v([\w.]+)", text)
    return {"mkl": mkl.group(1) if mkl else None, "onednn": dnn.group(1) if dnn else None}


def bench_keys() -> dict[str, str]:
    """What a benchmark row says of its machine, so that figures from two CPUs are never
    read as one machine's: the CPU model, torch's instruction set, the numerics mode."""
    import torch

    return {"cpu": cpu_model(), "isa": torch.backends.cpu.get_cpu_capability(),
            "numerics": current_mode()}


def record() -> dict[str, Any]:
    """This process's numerics, for config.json's ``meta``: the CPU, the instruction set
    torch dispatches to, the BLAS and oneDNN versions, the switches in force, the threads.
    Without torch loaded, only what needs no torch."""
    out: dict[str, Any] = {"mode": current_mode(), "cpu": cpu_model(), "family": cpu_family(),
                           "flags": cpu_flags(),
                           "env": {k: os.environ[k] for k in RECORDED_ENV if k in os.environ}}
    torch = sys.modules.get("torch")
    if torch is not None:
        out.update({"isa": torch.backends.cpu.get_cpu_capability(),
                    **_library_versions(), "threads": torch.get_num_threads()})
    return out
