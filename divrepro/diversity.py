"""The paper's contribution as small pure functions (Sections 3.1-3.4).

Every function here is framework-light: tensors in, tensors out, no state. They are what the
gridworld, Atari and MuJoCo agents share, and what a user imports into an agent of their own.

Shapes use ``...`` for any leading batch dimensions (seeds, batch) and ``A`` for actions.
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F


def softmax_policy_kl(q: torch.Tensor, q_prior: torch.Tensor) -> torch.Tensor:
    """D_KL(pi || pi') with pi = softmax(Q(s, .)) and pi' = softmax(Q'(s, .)) (Sec. 3.1, Eq. 5).

    Args:
        q: current Q-values, shape (..., A); gradients flow through it.
        q_prior: past Q-values Q'(s, .) stored in the replay, shape (..., A); treated as constant.

    Returns:
        KL divergence per state, shape (...).
    """
    log_pi = F.log_softmax(q, dim=-1)
    log_pi_prior = F.log_softmax(q_prior.detach(), dim=-1)
    return (log_pi.exp() * (log_pi - log_pi_prior)).sum(dim=-1)


def categorical_kl(logits: torch.Tensor, prior_logits: torch.Tensor) -> torch.Tensor:
    """D_KL(pi(s) || pi'(s)) between two categorical policies given by logits (Eq. 7).

    Shapes: (..., A) -> (...). The prior is treated as constant.
    """
    return softmax_policy_kl(logits, prior_logits)


def argmax_target_kl(logits: torch.Tensor, prior_logits: torch.Tensor) -> torch.Tensor:
    """D_KL(onehot(argmax pi'(s)) || pi(s)) = -log pi(a' | s), a' = argmax pi'(s): the prior as
    a one-hot of its greedy action, the target the authors' own A2C code uses by default.

    KL(pi || onehot) would be infinite wherever pi puts mass off a', so the one-hot stands on
    the left; the result is the cross-entropy of pi against a'. Shapes: (..., A) -> (...).
    """
    target = prior_logits.detach().argmax(dim=-1, keepdim=True)
    return -F.log_softmax(logits, dim=-1).gather(-1, target).squeeze(-1)


def action_mse(action: torch.Tensor, prior_action: torch.Tensor) -> torch.Tensor:
    """D(pi(s), a') as the mean squared error between actions (Sec. 3.1, Eq. 6).

    Shapes: (..., action_dim) -> (...). The prior action is treated as constant.
    """
    return ((action - prior_action.detach()) ** 2).mean(dim=-1)


def clip_distance(distance: torch.Tensor, c: float | torch.Tensor) -> torch.Tensor:
    """Clip D to [-c, c] (Sec. 3.4). Where D is clipped, its gradient is zero.

    Shapes: any -> same; ``c`` a float or a tensor broadcastable to ``distance`` (one clip
    constant per ensemble member: (E, 1) for (E, B) distances). A tensor ``c`` is checked once
    by its owner (core/diversity_term.DiversityTerm), not on every update.
    """
    if not isinstance(c, torch.Tensor) and c <= 0:
        raise ValueError(f"clip constant c must be positive, got {c}")
    return distance.clamp(-c, c)


def diversity_loss(
    base_loss: torch.Tensor, distance: torch.Tensor, alpha: torch.Tensor | float
) -> torch.Tensor:
    """L_D = L - E[alpha * D(pi, pi')] (Eq. 4).

    Args:
        base_loss: the algorithm's own loss L, shape (E,) (one value per ensemble member/seed).
        distance: (clipped) distances, shape (E, B): the expectation is the mean over B.
        alpha: scaling factor, a float or shape (E,).
    Returns:
        shape (E,).
    """
    return base_loss - alpha * distance.mean(dim=-1)


def distance_based_alpha(
    alpha: np.ndarray, mean_distance: np.ndarray, delta: float
) -> np.ndarray:
    """Distance-based adaptive scaling (Eq. 8): alpha * 1.01 if E[D] <= delta, else alpha * 0.99.

    Shapes: alpha (E,), mean_distance (E,) -> (E,). Pure: returns a new array.
    """
    alpha = np.asarray(alpha, dtype=np.float64)
    return np.where(np.asarray(mean_distance) <= delta, alpha * 1.01, alpha * 0.99)


def linear_schedule(step: int, start: float | np.ndarray, end: float | np.ndarray,
                    duration: int | np.ndarray) -> float | np.ndarray:
    """The one linear schedule (alpha's and epsilon's): ``start`` at step 0, then a straight
    line to ``end`` at ``duration`` steps, ``end`` after (and throughout if duration <= 0).

    Written as end + (start - end) * (1 - step / duration) so that a schedule to 0 is exactly
    start * (1 - step / duration). Scalars, or (E,) arrays (one schedule per member) -> same.
    """
    d = np.asarray(duration, dtype=np.float64)
    left = np.maximum(0.0, 1.0 - step / np.where(d > 0, d, 1.0))
    out = np.where(d > 0, end + (np.asarray(start) - end) * left, end)
    return float(out) if out.ndim == 0 else out


def linear_alpha(step: int, alpha_init: float | np.ndarray, decay_steps: int | np.ndarray
                 ) -> float | np.ndarray:
    """Linearly annealed alpha: alpha_init at step 0, down to 0 at ``decay_steps`` (Sec. 3.3:
    "alpha can be linearly annealed over time"; the paper gives no length, REPRODUCE.md says
    ours). :func:`linear_schedule` to 0."""
    return linear_schedule(step, alpha_init, 0.0, decay_steps)


PRIOR_TIES = ("middle", "worst")


def performance_based_alpha(performance: np.ndarray, mode: str, tie: str = "middle"
                            ) -> np.ndarray:
    """Performance-based alpha per prior policy (Eq. 9).

    Proactive: -(2 (P - P_min) / (P_max - P_min) - 1), in [-1, 1].
    Reactive:  1 - (P - P_min) / (P_max - P_min),     in [0, 1].

    When P_max == P_min the normalised performance is 0/0, which the paper leaves open
    (REPRODUCE.md). ``tie`` "middle": every prior is average (0.5), which gives 0 for proactive
    (no term at all) and 0.5 for reactive; "worst": every prior counts as the worst (0),
    which gives 1 for both (push away from all of them).

    Shapes: performance (n,) -> (n,).
    """
    if tie not in PRIOR_TIES:
        raise ValueError(f"tie must be one of {', '.join(PRIOR_TIES)}, got {tie!r}")
    p = np.asarray(performance, dtype=np.float64)
    p_min, p_max = p.min(), p.max()
    if p_max == p_min:
        normalised = np.full_like(p, 0.5 if tie == "middle" else 0.0)
    else:
        normalised = (p - p_min) / (p_max - p_min)
    if mode == "proactive":
        return -(2.0 * normalised - 1.0)
    if mode == "reactive":
        return 1.0 - normalised
    raise ValueError(f"mode must be 'proactive' or 'reactive', got {mode!r}")


ALPHA_RULES = ("distance", "linear", "fixed")


def scheduled_alpha(
    rule: str | np.ndarray, alpha: np.ndarray, mean_distance: np.ndarray, step: int, *,
    delta: float | np.ndarray, alpha_min: float | np.ndarray, alpha_max: float | np.ndarray,
    alpha_init: float | np.ndarray, decay_steps: int | np.ndarray,
) -> np.ndarray:
    """alpha for the next update, per seed: (E,) -> (E,).

    ``distance``: Eq. (8), kept in [alpha_min, alpha_max] (the rule is multiplicative and
    would otherwise overflow or vanish over a long run); ``linear``: :func:`linear_alpha`;
    ``fixed``: alpha_init throughout. Every setting may be a scalar or one value per member
    (E,), so the members of one ensemble can follow different rules; each member's value is
    what it would be alone.
    """
    alpha = np.asarray(alpha, dtype=np.float64)

    def init() -> np.ndarray:
        return np.broadcast_to(np.asarray(alpha_init, dtype=np.float64), alpha.shape).copy()

    def eq8() -> np.ndarray:  # np.clip's value, without its dispatch (the hot path)
        return np.minimum(np.maximum(distance_based_alpha(alpha, mean_distance, delta),
                                     alpha_min), alpha_max)

    def linear() -> np.ndarray:
        decay = np.broadcast_to(np.asarray(decay_steps), alpha.shape)
        return np.asarray(linear_alpha(step, init(), decay), dtype=np.float64)

    if isinstance(rule, str):  # one rule for every member: only its branch (the hot path)
        if rule not in ALPHA_RULES:
            raise ValueError(f"rule must be one of {', '.join(ALPHA_RULES)}, got {[rule]}")
        return {"distance": eq8, "linear": linear}.get(rule, init)()
    rules = np.broadcast_to(np.asarray(rule), alpha.shape)
    unknown = set(rules.tolist()) - set(ALPHA_RULES)
    if unknown:
        raise ValueError(f"rule must be one of {', '.join(ALPHA_RULES)}, got {sorted(unknown)}")
    return np.select([rules == "distance", rules == "linear"], [eq8(), linear()], init())
