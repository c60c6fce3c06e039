"""The paper's equations against values worked out by hand."""

import math

import numpy as np
import pytest
import torch

from divrepro.diversity import (
    action_mse,
    clip_distance,
    distance_based_alpha,
    diversity_loss,
    linear_alpha,
    performance_based_alpha,
    softmax_policy_kl,
)


def test_kl_of_softmax_q_by_hand():
    # Q = [0, ln 3] -> pi = [1/4, 3/4]; Q' = [0, 0] -> pi' = [1/2, 1/2]
    q = torch.tensor([[0.0, math.log(3.0)]])
    q_prior = torch.tensor([[0.0, 0.0]])
    expected = 0.25 * math.log(0.25 / 0.5) + 0.75 * math.log(0.75 / 0.5)
    assert softmax_policy_kl(q, q_prior).item() == pytest.approx(expected, abs=1e-6)


def test_kl_is_zero_for_equal_and_invariant_to_shift():
    q = torch.tensor([[1.0, 2.0, -3.0, 0.5]])
    assert softmax_policy_kl(q, q).item() == pytest.approx(0.0, abs=1e-7)
    assert softmax_policy_kl(q + 5.0, q).item() == pytest.approx(0.0, abs=1e-6)


def test_kl_gradient_flows_only_through_current_q():
    q = torch.tensor([[0.0, 1.0]], requires_grad=True)
    q_prior = torch.tensor([[1.0, 0.0]], requires_grad=True)
    softmax_policy_kl(q, q_prior).sum().backward()
    assert q.grad is not None and q.grad.abs().sum() > 0
    assert q_prior.grad is None


def test_clip_distance_bounds_and_zero_gradient_when_clipped():
    d = torch.tensor([-2.0, -0.1, 0.3, 5.0], requires_grad=True)
    out = clip_distance(d, 0.5)
    assert out.tolist() == pytest.approx([-0.5, -0.1, 0.3, 0.5])
    out.sum().backward()
    assert d.grad.tolist() == [0.0, 1.0, 1.0, 0.0]
    with pytest.raises(ValueError):
        clip_distance(d, 0.0)


def test_diversity_loss_subtracts_alpha_times_mean_distance():
    base = torch.tensor([1.0, 2.0])
    dist = torch.tensor([[0.2, 0.4], [1.0, 3.0]])
    alpha = torch.tensor([0.5, 2.0])
    # 1 - 0.5 * 0.3 = 0.85 ; 2 - 2 * 2 = -2
    assert diversity_loss(base, dist, alpha).tolist() == pytest.approx([0.85, -2.0])


def test_distance_based_alpha_eq8():
    alpha = np.array([1.0, 1.0, 2.0])
    out = distance_based_alpha(alpha, np.array([0.01, 0.02, 0.5]), delta=0.01)
    # D <= delta (equal counts) -> x1.01 ; above -> x0.99
    assert out.tolist() == pytest.approx([1.01, 0.99, 1.98])
    assert alpha.tolist() == [1.0, 1.0, 2.0]  # pure


def test_linear_alpha():
    assert linear_alpha(0, 2.0, 100) == 2.0
    assert linear_alpha(25, 2.0, 100) == pytest.approx(1.5)
    assert linear_alpha(100, 2.0, 100) == 0.0
    assert linear_alpha(500, 2.0, 100) == 0.0
    assert linear_alpha(10, 2.0, 0) == 0.0


def test_performance_based_alpha_eq9():
    p = np.array([0.0, 5.0, 10.0])
    assert performance_based_alpha(p, "proactive").tolist() == pytest.approx([1.0, 0.0, -1.0])
    assert performance_based_alpha(p, "reactive").tolist() == pytest.approx([1.0, 0.5, 0.0])


def test_performance_based_alpha_equal_performance():
    p = np.array([3.0, 3.0])
    assert performance_based_alpha(p, "proactive").tolist() == [0.0, 0.0]
    assert performance_based_alpha(p, "reactive").tolist() == [0.5, 0.5]
    assert performance_based_alpha(p, "proactive", "worst").tolist() == [1.0, 1.0]
    with pytest.raises(ValueError, match="tie"):
        performance_based_alpha(p, "reactive", "coin")
    with pytest.raises(ValueError):
        performance_based_alpha(p, "sideways")


def test_action_mse_eq6():
    a = torch.tensor([[1.0, -1.0]])
    prior = torch.tensor([[0.0, 1.0]])
    assert action_mse(a, prior).item() == pytest.approx((1 + 4) / 2)


def test_scheduled_alpha_rules():
    from divrepro.diversity import scheduled_alpha

    kw = {"delta": 0.1, "alpha_min": 0.5, "alpha_max": 1.005, "alpha_init": 2.0,
          "decay_steps": 10}
    out = scheduled_alpha("distance", np.array([1.0, 0.5]), np.array([0.0, 1.0]), 3, **kw)
    assert out.tolist() == pytest.approx([1.005, 0.5])  # clipped at both bounds
    assert scheduled_alpha("linear", np.zeros(2), np.zeros(2), 5, **kw).tolist() == [1.0, 1.0]
    with pytest.raises(ValueError):
        scheduled_alpha("cubic", np.zeros(1), np.zeros(1), 0, **kw)


@pytest.mark.parametrize("rule", ["distance", "linear", "fixed"])
def test_scheduled_alpha_one_rule_path_equals_the_per_member_path(rule):
    """A rule given once (the hot path) gives exactly what the same rule given per member does,
    with per-member bounds, delta and decay; the result is a fresh array."""
    from divrepro.diversity import scheduled_alpha

    rng = np.random.default_rng(0)
    alpha, dist = rng.uniform(0.01, 5, 6), rng.uniform(0, 0.2, 6)
    kw = {"delta": rng.uniform(0, 0.2, 6), "alpha_min": np.full(6, 0.05),
          "alpha_max": rng.uniform(1, 4, 6), "alpha_init": rng.uniform(0.5, 2, 6),
          "decay_steps": np.array([0, 5, 10, 20, 40, 80])}
    for step in (0, 7, 100):
        one = scheduled_alpha(rule, alpha, dist, step, **kw)
        each = scheduled_alpha(np.array([rule] * 6, dtype=object), alpha, dist, step, **kw)
        assert one.dtype == np.float64 and np.array_equal(one, each)
        one[0] = -1.0  # writable, and not a view of the inputs
        assert kw["alpha_init"][0] > 0 and alpha[0] > 0
