"""The DDPG hot path's plumbing: flat parameter buffers, the one-call Adam and soft update,
the direct backward, and the width-1 layer: each equal, bit for bit, to what it replaced."""

import pytest
import torch
from torch import nn

from divrepro.core import backward
from divrepro.core.flat import FlatParams, soft_update
from divrepro.core.nets import EnsembleMLP, seed_generators, width_one
from divrepro.core.optim import SIMD_BLOCK, LeanAdam


def _nets(seeds=(0, 1, 2)):
    gens = seed_generators(list(seeds), 1)
    return EnsembleMLP([5, 16, 3], gens), EnsembleMLP([8, 16, 1], gens)


def _train(opt_pairs, steps=6, flat=None):
    """Adam steps on fixed pseudo-random losses of both nets; returns their parameters."""
    g = torch.Generator().manual_seed(7)
    for _ in range(steps):
        for net, opt, n_in in opt_pairs:
            x = torch.randn(3, 4, n_in, generator=g)
            opt.zero_grad()
            (net(x) ** 2).sum().backward()
            if flat is not None:
                flat.check_grads()
            opt.step()
    return [p.detach().clone() for net, _, _ in opt_pairs for p in net.parameters()]


def test_flat_adam_updates_as_the_padded_per_tensor_adam():
    """One fused call on the flat buffer = one padded call per tensor (optim.py's ensemble
    path), and the gradients stay views of the buffer after every backward pass."""
    a1, c1 = _nets()
    padded = _train([(a1, LeanAdam(list(a1.parameters()), 1e-2, min_block=SIMD_BLOCK), 5),
                     (c1, LeanAdam(list(c1.parameters()), 1e-3, min_block=SIMD_BLOCK), 8)])
    a2, c2 = _nets()
    flat = FlatParams([a2, c2])
    assert flat.data.numel() % SIMD_BLOCK == 0
    assert all(p.data_ptr() % (SIMD_BLOCK * 4) == flat.data.data_ptr() % (SIMD_BLOCK * 4)
               for p in flat.params)  # every parameter starts on a block
    opt_a = LeanAdam(list(a2.parameters()), 1e-2, flat=flat.segment(0))
    opt_c = LeanAdam(list(c2.parameters()), 1e-3, flat=flat.segment(1))
    got = _train([(a2, opt_a, 5), (c2, opt_c, 8)], flat=flat)
    for p, q in zip(padded, got):
        assert torch.equal(p, q)
    # the moments are views of the flat ones: a checkpoint sees the real moments
    assert opt_a.exp_avgs[0].abs().sum() > 0 and opt_a.steps[0].item() == 6


def test_flat_adam_refuses_parameters_outside_its_buffer():
    a, c = _nets()
    flat = FlatParams([a])
    with pytest.raises(ValueError, match="view of the flat buffer"):
        LeanAdam(list(c.parameters()), 1e-3, flat=flat.segment(0))


def test_a_gradient_replaced_by_hand_is_caught():
    a, _ = _nets()
    flat = FlatParams([a])
    next(a.parameters()).grad = None
    with pytest.raises(RuntimeError, match="left the flat buffer"):
        flat.check_grads()


def test_soft_update_is_the_per_tensor_formula_and_needs_one_layout():
    on_a, on_c = _nets((0, 1))
    tg_a, tg_c = _nets((5, 6))
    ref = [t.detach().clone() * (1 - 0.01) + p.detach() * 0.01
           for t, p in zip([*tg_a.parameters(), *tg_c.parameters()],
                           [*on_a.parameters(), *on_c.parameters()])]
    online, target = FlatParams([on_a, on_c]), FlatParams([tg_a, tg_c], grads=False)
    soft_update(target, online, 0.01)
    for r, t in zip(ref, target.params):
        assert torch.equal(r, t)
    assert target.grad is None
    with pytest.raises(ValueError, match="layout"):
        soft_update(FlatParams([_nets((0, 1))[0]], grads=False), online, 0.01)


def test_direct_backward_equals_autograd():
    torch.manual_seed(0)
    net1, net2 = nn.Linear(4, 3), nn.Linear(4, 3)
    net2.load_state_dict(net1.state_dict())
    x = torch.randn(2, 5, 4)
    net1(x).pow(2).mean(dim=(1, 2)).sum().backward()
    backward.backward(net2(x).pow(2).mean(dim=(1, 2)), torch.ones(2))
    for p, q in zip(net1.parameters(), net2.parameters()):
        assert torch.equal(p.grad, q.grad)
    # inputs=: only those leaves receive a gradient
    net3 = nn.Linear(4, 3)
    backward.backward(net3(x).pow(2).mean(dim=(1, 2)), torch.ones(2), inputs=[net3.bias])
    assert net3.weight.grad is None and net3.bias.grad is not None
    y = net1(x).pow(2).mean(dim=(1, 2))
    ref, = torch.autograd.grad(y.sum(), net1.weight, retain_graph=True)
    got, = backward.grad(y, [net1.weight])
    assert torch.equal(ref, got)
    with pytest.raises(ValueError, match="does not match"):
        backward.backward(y, torch.ones(3))


def test_width_one_layer_rounds_the_same_for_a_lone_member_and_its_row():
    """The Q head of a lone seed equals its row of any ensemble, output and gradients; torch's
    own batched matmul does not (its lone-member kernel rounds otherwise)."""
    g = torch.Generator().manual_seed(0)
    for e in (2, 3, 8):
        x = torch.randn(e, 64, 64, generator=g)
        w = torch.randn(e, 64, 1, generator=g)
        b = torch.randn(e, 1, 1, generator=g)
        gy = torch.randn(e, 64, 1, generator=g)

        def run(k, x=x, w=w, b=b, gy=gy):
            xs, ws, bs = (t[:k].clone().requires_grad_() for t in (x, w, b))
            y = width_one(xs, ws, bs)
            (y * gy[:k]).sum().backward()
            return y[:1], xs.grad[:1], ws.grad[:1], bs.grad[:1]

        for lone, row in zip(run(1), run(e)):
            assert torch.equal(lone, row)
