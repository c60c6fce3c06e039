"""A lean Adam for tiny networks: torch's own fused Adam kernel, without the Optimizer wrapper.

For a 64-64 MLP the wrapper's per-step Python work (hooks, param groups, state lookups) costs
about as much as the kernel itself; calling torch's functional ``adam`` directly removes it.
The update is exactly ``torch.optim.Adam(params, lr, fused=True)``'s.
"""

from __future__ import annotations

import torch
from torch.optim.adam import adam as _functional_adam


class LeanAdam:
    """Adam (Kingma & Ba 2015) (torch's fused kernel, CPU or CUDA); betas (0.9, 0.999), eps 1e-8."""

    def __init__(self, params: list[torch.nn.Parameter], lr: float) -> None:
        self.params = list(params)
        self.lr = lr
        self.exp_avgs = [torch.zeros_like(p) for p in self.params]
        self.exp_avg_sqs = [torch.zeros_like(p) for p in self.params]
        self.steps = [torch.zeros((), device=p.device) for p in self.params]

    def zero_grad(self) -> None:
        for p in self.params:
            p.grad = None

    @torch.no_grad()
    def step(self) -> None:
        _functional_adam(
            self.params, [p.grad for p in self.params], self.exp_avgs, self.exp_avg_sqs, [],
            self.steps, fused=True, amsgrad=False, beta1=0.9, beta2=0.999, lr=self.lr,
            weight_decay=0.0, eps=1e-8, maximize=False, has_complex=False,
        )

    def state_dict(self) -> dict[str, list[torch.Tensor]]:
        return {"exp_avgs": self.exp_avgs, "exp_avg_sqs": self.exp_avg_sqs, "steps": self.steps}

    def load_state_dict(self, state: dict[str, list[torch.Tensor]]) -> None:
        for name in ("exp_avgs", "exp_avg_sqs", "steps"):
            for dst, src in zip(getattr(self, name), state[name], strict=True):
                dst.copy_(src)
