"""Networks' parameters re-homed as views of one flat, zero-padded buffer.

Why: a 64-64 DDPG's update is a few dozen small kernels, and each kernel's launch costs about
as much as its arithmetic. With every parameter (and its gradient) a view of one buffer, Adam
is one fused call instead of one per tensor (and no padded copies, optim.py), zeroing the
gradients is one fill, and the soft target update is three element-wise kernels over the
whole buffer instead of a dozen per tensor.

Each parameter starts at a multiple of ``block`` floats and the buffer's length is one too,
so every element takes the element-wise kernels' vector body (see optim.py): a member updates
exactly as it would alone, whatever its batch mates. The gaps hold zeros and zero gradients,
which Adam leaves at zero.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

from divrepro.core.optim import SIMD_BLOCK


def _padded(n: int, block: int) -> int:
    return -(-n // block) * block


class FlatParams:
    """The parameters of ``modules`` (in order) as views of ``data``, their gradients as
    views of ``grad`` (None with ``grads=False``, for target networks).

    The modules keep working as before: ``load_state_dict`` and in-place updates write into
    the buffer. Backward passes accumulate into the gradient views, so :meth:`zero_grad`
    replaces setting ``.grad`` to None.
    """

    def __init__(self, modules: Sequence[nn.Module], grads: bool = True,
                 block: int = SIMD_BLOCK) -> None:
        self.params = [p for m in modules for p in m.parameters()]
        first = self.params[0]
        offsets, end = [], 0
        self.segments: list[tuple[int, int]] = []  # each module's [start, end) in the buffer
        for m in modules:
            start = end
            for p in m.parameters():
                offsets.append(end)
                end = _padded(end + p.numel(), block)
            self.segments.append((start, end))
        self.data = torch.zeros(end, dtype=first.dtype, device=first.device)
        self.grad = torch.zeros_like(self.data) if grads else None
        with torch.no_grad():
            for p, off in zip(self.params, offsets):
                view = self.data[off : off + p.numel()].view_as(p)
                view.copy_(p)
                p.data = view
                if self.grad is not None:
                    p.grad = self.grad[off : off + p.numel()].view_as(p)

    def segment(self, i: int) -> tuple[torch.Tensor, torch.Tensor | None]:
        """Module i's part of the buffer and of its gradient (1-D views)."""
        start, end = self.segments[i]
        grad = None if self.grad is None else self.grad[start:end]
        return self.data[start:end], grad

    def zero_grad(self) -> None:
        if self.grad is not None:
            self.grad.zero_()

    def check_grads(self) -> None:
        """Raise if a backward pass replaced a gradient view instead of adding into it."""
        if self.grad is None:
            return
        lo, hi = self.grad.data_ptr(), self.grad.data_ptr() + self.grad.numel() * 4
        if any(p.grad is None or not lo <= p.grad.data_ptr() < hi for p in self.params):
            raise RuntimeError("a gradient left the flat buffer")


@torch.no_grad()
def soft_update(target: FlatParams, online: FlatParams, tau: float) -> None:
    """theta' <- (1 - tau) theta' + tau theta over whole buffers (the same layout).

    Two products and a sum, each rounded once: lerp (or add with alpha) fuses them and its
    vector body and scalar tail round differently.
    """
    if target.data.shape != online.data.shape:
        raise ValueError("target and online buffers differ in layout")
    scaled = torch.mul(online.data, tau)
    target.data.mul_(1.0 - tau).add_(scaled)
