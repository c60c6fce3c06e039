"""``loss.backward(grad, inputs=...)`` with autograd's engine called directly.

Why: ``torch.autograd.backward``'s Python side (argument checks, logging hooks, a context
stash for compiled graphs) costs about 35 us a call on a 2.4 GHz EPYC, as much as the engine's
own pass through a small MLP; DDPG makes two calls per update. This runs the engine as that
wrapper does after its checks, so the gradients are the same; a test holds them equal.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch

_ENGINE = torch.autograd.Variable._execution_engine


def backward(loss: torch.Tensor, grad: torch.Tensor,
             inputs: Sequence[torch.Tensor] = ()) -> None:
    """Accumulate d(sum(grad * loss))/dx into x.grad for the leaves x (only ``inputs`` if
    given); frees the graph. ``grad`` has ``loss``'s shape."""
    if grad.shape != loss.shape:
        raise ValueError(f"grad {tuple(grad.shape)} does not match loss {tuple(loss.shape)}")
    _ENGINE.run_backward((loss,), (grad,), False, False, tuple(inputs),
                         allow_unreachable=True, accumulate_grad=True)


def grad(output: torch.Tensor, inputs: Sequence[torch.Tensor],
         retain_graph: bool = False) -> tuple[torch.Tensor, ...]:
    """``torch.autograd.grad(output.sum(), inputs, retain_graph)`` for a scalar or (E,)
    ``output``, through the engine directly (see the module docstring)."""
    return _ENGINE.run_backward((output,), (torch.ones_like(output),), retain_graph, False,
                                tuple(inputs), allow_unreachable=True, accumulate_grad=False)
