"""Mixed precision for the networks: ``fp32`` (the default) or ``bf16`` autocast.

Under ``bf16`` the forward passes of a training update (and their backward passes, which follow
the forward's dtypes) run in bfloat16 where torch's autocast allows it, on the CPU's AMX units
or a GPU's tensor cores; the weights, their gradients and the optimiser state stay float32
(autocast never changes a parameter), and losses are computed from outputs cast back to
float32. Acting keeps float32: at batch 1 it is faster on this CPU (REPRODUCE.md, Atari
throughput).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import torch

PRECISIONS = ("fp32", "bf16")


def check_precision(precision: str) -> None:
    if precision not in PRECISIONS:
        raise ValueError(f"unknown precision {precision!r}; choose from {', '.join(PRECISIONS)}")


def cpu_has_native_bf16() -> bool:
    """Whether this CPU has bfloat16 instructions (avx512_bf16 or AMX tiles).

    Without them (an AVX2-only CPU, or AVX-512 without avx512_bf16) bf16 autocast on the CPU
    is emulated and runs several times slower than fp32 (REPRODUCE.md, Atari throughput), so
    the CLI warns.
    """
    cpu = torch.cpu
    try:
        return bool(cpu._is_avx512_bf16_supported() or cpu._is_amx_tile_supported())
    except AttributeError:  # a torch without these probes: assume the instructions are there
        return True


def autocast(device: torch.device, precision: str) -> contextlib.AbstractContextManager:
    """The context the training forward passes run in: bf16 autocast, or nothing for fp32."""
    check_precision(precision)
    if precision == "fp32":
        return contextlib.nullcontext()
    return torch.autocast(device.type, dtype=torch.bfloat16)


def float32_head(head: torch.nn.Module, h: torch.Tensor) -> torch.Tensor:
    """``head(h)`` in float32 even inside an autocast region (a no-op outside one)."""
    with torch.autocast(h.device.type, enabled=False):
        return head(h.float())


def denormals_flushed() -> bool:
    """Whether this thread's arithmetic flushes denormal floats now (torch has no getter)."""
    return torch.tensor([1e-39]).mul(1.0).item() == 0.0


@contextlib.contextmanager
def flush_denormals(on: bool = True) -> Iterator[None]:
    """Denormal floats read and written as zero (the CPU's FTZ/DAZ flags) inside the block.

    Why: an MLP's dead ReLU units get zero gradients, so their Adam first moments decay by
    beta1 = 0.9 per update into the denormal range within a few hundred updates, and denormal
    arithmetic is many times slower on x86 CPUs: a 64-member gridworld ensemble trains about
    30% faster with them flushed (REPRODUCE.md, gridworld throughput). Their effect on an
    update is some 1e-30 of the step, far below a parameter's last bit, so flushing them
    changes no result: the committed Table 1 logs are reproduced exactly (tested). TensorFlow
    flushes them by default for the same reason.

    The flags belong to the calling thread: everything it computes inside the block is
    flushed (torch, numpy and plain Python floats alike), torch's intra-op worker threads are
    not (with more than one torch thread only part of the work is), and a thread started
    inside the block inherits them. The state on entry is restored on exit, so blocks nest.
    On CPUs without the flags (``torch.set_flush_denormal`` returns False) it does nothing.
    """
    if not on or denormals_flushed():
        yield
        return
    supported = torch.set_flush_denormal(True)
    try:
        yield
    finally:
        if supported:
            torch.set_flush_denormal(False)
