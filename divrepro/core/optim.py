"""A lean Adam: torch's own fused Adam kernel, without the Optimizer wrapper.

For a 64-64 MLP the wrapper's per-step Python work (hooks, param groups, state lookups) costs
about as much as the kernel itself; calling torch's functional ``adam`` directly removes it.
The update is ``torch.optim.Adam(params, lr, eps=eps, fused=True)``'s.

Why ``min_block``: the fused CPU kernel updates a tensor in SIMD blocks and its last few
elements in a scalar tail, and the two paths can round differently. An ensemble's 4-wide
output bias is 20 floats for 5 seeds (seeds 0-3 in the vector body, seed 4 in the tail) but
4 floats for a lone seed (all tail), so a lone seed drifted from its row in a batched cell
after a few dozen updates. Every tensor whose length is not a multiple of ``min_block`` floats
is updated inside a zero-padded buffer of the next multiple, so every element of every member
takes the vector body: member k of any ensemble updates exactly as it would alone.

``flat``: parameters that are views of one flat buffer (core/flat.py) are updated by one
kernel call on the buffer, with their moments views of two flat buffers of its shape. The
buffer's layout already puts every element in the vector body, so the update is the padded
path's, bit for bit, in one call instead of one per tensor plus the padding copies.
"""

from __future__ import annotations

import torch

# 16 floats: one AVX-512 vector, two AVX2 ones.
SIMD_BLOCK = 16


def fused_adam_step(params: list[torch.Tensor], grads: list[torch.Tensor],
                    avgs: list[torch.Tensor], sqs: list[torch.Tensor],
                    steps: list[torch.Tensor], lr: float, eps: float) -> None:
    """One Adam step (betas 0.9, 0.999) in place: torch.optim.adam._fused_adam's two kernels,
    without its regrouping by device and dtype (all ours share one): the same update, bit
    for bit."""
    torch._foreach_add_(steps, 1)
    torch._fused_adam_(params, grads, avgs, sqs, [], steps, amsgrad=False, lr=lr, beta1=0.9,
                       beta2=0.999, weight_decay=0.0, eps=eps, maximize=False,
                       grad_scale=None, found_inf=None)


class LeanAdam:
    """Adam (Kingma & Ba 2015) with betas (0.9, 0.999), on torch's fused kernel (CPU or CUDA)."""

    def __init__(self, params: list[torch.nn.Parameter], lr: float, eps: float = 1e-8,
                 min_block: int = 1,
                 flat: tuple[torch.Tensor, torch.Tensor] | None = None) -> None:
        self.params = list(params)
        self.lr, self.eps = lr, eps
        self.flat = flat
        if flat is not None:
            self._init_flat(*flat)
            return
        # the padded length each parameter is updated in: the next multiple of min_block
        self.lengths = [-(-p.numel() // min_block) * min_block for p in self.params]
        self.small = [i for i, p in enumerate(self.params) if self.lengths[i] != p.numel()]
        # A padded tensor's Adam moments live in padded buffers for good (exp_avgs /
        # exp_avg_sqs hold views of their real part), so a step pads only the parameters and
        # gradients. The rest keep zeros_like's memory format (channels-last convolutions).
        self._avg_bufs: dict[int, torch.Tensor] = {}
        self._sq_bufs: dict[int, torch.Tensor] = {}
        self.exp_avgs, self.exp_avg_sqs = [], []
        for i, p in enumerate(self.params):
            if i in self.small:
                self._avg_bufs[i] = torch.zeros(self.lengths[i], device=p.device, dtype=p.dtype)
                self._sq_bufs[i] = torch.zeros_like(self._avg_bufs[i])
                self.exp_avgs.append(self._avg_bufs[i][: p.numel()].view_as(p))
                self.exp_avg_sqs.append(self._sq_bufs[i][: p.numel()].view_as(p))
            else:
                self.exp_avgs.append(torch.zeros_like(p))
                self.exp_avg_sqs.append(torch.zeros_like(p))
        self.steps = [torch.zeros((), device=p.device) for p in self.params]

    def _init_flat(self, data: torch.Tensor, grad: torch.Tensor) -> None:
        """Moments as views of flat buffers laid out as ``data`` (1-D), whose views the
        parameters are; one step count for all (listed once per parameter, as saved)."""
        self.small, self.lengths = [], [p.numel() for p in self.params]
        self._flat_avg, self._flat_sq = torch.zeros_like(data), torch.zeros_like(data)
        base, size = data.data_ptr(), data.element_size()
        self.exp_avgs, self.exp_avg_sqs = [], []
        for p in self.params:
            off = (p.data_ptr() - base) // size
            if not 0 <= off <= data.numel() - p.numel():
                raise ValueError("a parameter is not a view of the flat buffer")
            self.exp_avgs.append(self._flat_avg[off : off + p.numel()].view_as(p))
            self.exp_avg_sqs.append(self._flat_sq[off : off + p.numel()].view_as(p))
        self._flat_step = torch.zeros((), device=data.device)
        self.steps = [self._flat_step] * len(self.params)

    def zero_grad(self) -> None:
        if self.flat is not None:
            self.flat[1].zero_()
            return
        for p in self.params:
            p.grad = None

    def _padded(self, i: int, t: torch.Tensor) -> torch.Tensor:
        if self.lengths[i] == t.numel():
            return t
        out = t.new_zeros(self.lengths[i])
        out[: t.numel()] = t.reshape(-1)
        return out

    @torch.no_grad()
    def step(self) -> None:
        if self.flat is not None:
            self._adam([self.flat[0]], [self.flat[1]], [self._flat_avg], [self._flat_sq],
                       [self._flat_step])
            return
        small = self.small
        if not small:
            params, grads = self.params, [p.grad for p in self.params]
            avgs, sqs = self.exp_avgs, self.exp_avg_sqs
        else:
            params = [p.data for p in self.params]
            grads = [p.grad for p in self.params]
            for i in small:  # only these need a padded copy
                params[i], grads[i] = self._padded(i, params[i]), self._padded(i, grads[i])
            avgs = [self._avg_bufs.get(i, m) for i, m in enumerate(self.exp_avgs)]
            sqs = [self._sq_bufs.get(i, v) for i, v in enumerate(self.exp_avg_sqs)]
        self._adam(params, grads, avgs, sqs, self.steps)
        for i in small:  # copy the padded parameters back into the real tensors
            self.params[i].data.view(-1).copy_(params[i][: self.params[i].numel()])

    def _adam(self, params: list[torch.Tensor], grads: list[torch.Tensor],
              avgs: list[torch.Tensor], sqs: list[torch.Tensor],
              steps: list[torch.Tensor]) -> None:
        fused_adam_step(params, grads, avgs, sqs, steps, self.lr, self.eps)

    def state_dict(self) -> dict[str, list[torch.Tensor]]:
        return {"exp_avgs": self.exp_avgs, "exp_avg_sqs": self.exp_avg_sqs, "steps": self.steps}

    def load_state_dict(self, state: dict[str, list[torch.Tensor]]) -> None:
        for name in ("exp_avgs", "exp_avg_sqs", "steps"):
            for dst, src in zip(getattr(self, name), state[name], strict=True):
                dst.copy_(src)


class MemberAdam:
    """LeanAdam for an ensemble whose members have learning rates of their own.

    ``lrs``: one rate per member (the first axis of every parameter). Each run of adjacent
    members at one rate is one fused call on the parameters' rows of those members (order
    members by rate for the fewest calls); a row block whose length is not a multiple of
    ``min_block`` floats goes through a zero-padded copy, so every element takes the vector
    body and a member updates exactly as it would alone (LeanAdam's ensemble path). The API
    is LeanAdam's.
    """

    def __init__(self, params: list[torch.nn.Parameter], lrs: list[float], eps: float = 1e-8,
                 min_block: int = SIMD_BLOCK) -> None:
        self.params, self.eps, self.min_block = list(params), eps, min_block
        if any(p.shape[0] != len(lrs) for p in self.params):
            raise ValueError(f"{len(lrs)} learning rates for parameters of "
                             f"{sorted({p.shape[0] for p in self.params})} members")
        self.groups: list[tuple[int, int, float]] = []  # [k0, k1) members at one rate
        for k, lr in enumerate(lrs):
            if self.groups and self.groups[-1][2] == lr:
                self.groups[-1] = (self.groups[-1][0], k + 1, lr)
            else:
                self.groups.append((k, k + 1, lr))
        self.exp_avgs = [torch.zeros_like(p) for p in self.params]
        self.exp_avg_sqs = [torch.zeros_like(p) for p in self.params]
        self._group_steps = [[torch.zeros((), device=p.device) for p in self.params]
                             for _ in self.groups]
        self.steps = self._group_steps[0]  # every group counts the same steps

    def zero_grad(self) -> None:
        for p in self.params:
            p.grad = None

    def _rows(self, t: torch.Tensor, k0: int, k1: int) -> torch.Tensor:
        rows = t[k0:k1].reshape(-1)
        pad = -rows.numel() % self.min_block
        return rows if pad == 0 else torch.cat([rows, rows.new_zeros(pad)])

    @torch.no_grad()
    def step(self) -> None:
        for (k0, k1, lr), steps in zip(self.groups, self._group_steps):
            tensors = [[self._rows(t, k0, k1) for t in ts] for ts in (
                [p.data for p in self.params], [p.grad for p in self.params],
                self.exp_avgs, self.exp_avg_sqs)]
            fused_adam_step(*tensors, steps, lr, self.eps)
            for dsts, srcs in zip(([p.data for p in self.params], self.exp_avgs,
                                   self.exp_avg_sqs), (tensors[0], tensors[2], tensors[3])):
                for dst, src in zip(dsts, srcs):
                    rows = dst[k0:k1]
                    if src.data_ptr() != rows.data_ptr():  # a padded copy: write it back
                        rows.view(-1).copy_(src[: rows.numel()])

    def state_dict(self) -> dict[str, list[torch.Tensor]]:
        return {"exp_avgs": self.exp_avgs, "exp_avg_sqs": self.exp_avg_sqs, "steps": self.steps}

    def load_state_dict(self, state: dict[str, list[torch.Tensor]]) -> None:
        for name in ("exp_avgs", "exp_avg_sqs"):
            for dst, src in zip(getattr(self, name), state[name], strict=True):
                dst.copy_(src)
        for steps in self._group_steps:
            for dst, src in zip(steps, state["steps"], strict=True):
                dst.copy_(src)


def member_adam(params: list[torch.nn.Parameter], lrs: list[float], eps: float,
                min_block: int) -> LeanAdam | MemberAdam:
    """LeanAdam when the members share one learning rate, else MemberAdam."""
    if len(set(lrs)) == 1:
        return LeanAdam(params, lr=lrs[0], eps=eps, min_block=min_block)
    return MemberAdam(params, lrs, eps=eps, min_block=min_block)
