"""Ensemble members with settings of their own: a hyperparameter grid trained as one ensemble.

The E members of one DQN or DDPG ensemble share the network shape, the replay's shape, the
optimisers' learning rates and every loop constant. Each member may set on its own the fields
in :data:`MEMBER_FIELDS`: every :class:`DiversityConfig` field (rule, alpha_0, bounds, delta,
c); for DQN the epsilon schedule and Noisy-DQN's sigma_0; for DDPG the OU noise's sigma and
parameter noise's target distance. Every per-member quantity
is computed elementwise, so a member trains exactly as it would alone
(tests/core/test_members.py).

Why the learning rate is shared: torch's fused Adam kernel takes one learning rate, and
scaling each member's step afterwards would round differently from the solo run. A grid over
learning rates is one ensemble per rate (``divrepro tune`` groups them so).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from divrepro.diversity import scheduled_alpha

MEMBER_FIELDS = ("eps_start", "eps_final", "exploration_fraction", "noisy_sigma0", "div",
                 "ou_sigma", "param_delta")  # the last two: DDPG's (algos/ddpg.py)


def ensemble_key(cfg: Any) -> tuple[tuple[str, str], ...]:
    """The fields members of one ensemble must share, as a hashable key."""
    return tuple((f.name, repr(getattr(cfg, f.name))) for f in dataclasses.fields(cfg)
                 if f.name not in MEMBER_FIELDS)


def check_members(cfgs: list[Any]) -> None:
    """Refuse members that differ in a field outside :data:`MEMBER_FIELDS`."""
    first = dict(ensemble_key(cfgs[0]))
    for cfg in cfgs[1:]:
        for name, value in ensemble_key(cfg):
            if value != first[name]:
                raise ValueError(f"members of one ensemble must share {name}: "
                                 f"{first[name]} vs {value}")


@dataclass(frozen=True)
class MemberSchedules:
    """Each member's alpha rule and epsilon schedule as (E,) arrays."""

    rule: np.ndarray  # "distance", "linear" or "fixed"; "fixed" at 0 for a baseline
    alpha_init: np.ndarray
    alpha_min: np.ndarray
    alpha_max: np.ndarray
    delta: np.ndarray
    clip_c: np.ndarray
    decay_steps: np.ndarray
    eps_start: np.ndarray
    eps_final: np.ndarray
    eps_steps: np.ndarray

    @classmethod
    def of(cls, cfgs: list[Any]) -> MemberSchedules:
        check_members(cfgs)

        def col(get: Any, dtype: Any = np.float64) -> np.ndarray:
            return np.array([get(c) for c in cfgs], dtype=dtype)

        on = cfgs[0].diversity is not None
        return cls(
            rule=col(lambda c: c.diversity or "fixed", object),
            alpha_init=col(lambda c: c.div.alpha_init if on else 0.0),
            alpha_min=col(lambda c: c.div.alpha_min), alpha_max=col(lambda c: c.div.alpha_max),
            delta=col(lambda c: c.div.delta), clip_c=col(lambda c: c.div.clip_c),
            decay_steps=col(lambda c: int(c.div.decay_fraction * c.total_steps), np.int64),
            # DDPG has no epsilon: its members get a constant 0 that nothing reads
            eps_start=col(lambda c: getattr(c, "eps_start", 0.0)),
            eps_final=col(lambda c: getattr(c, "eps_final", 0.0)),
            eps_steps=col(lambda c: int(getattr(c, "exploration_fraction", 0.0)
                                        * c.total_steps), np.int64))

    @functools.cached_property
    def _rule(self) -> str | np.ndarray:
        """The one rule all members share (scheduled_alpha's one-branch path), else all (E,)."""
        return str(self.rule[0]) if len(set(self.rule.tolist())) == 1 else self.rule

    def initial_alpha(self) -> np.ndarray:
        """alpha_0 of each member (0 for a method without the diversity term): (E,)."""
        return self.alpha_init.copy()

    def next_alpha(self, alpha: np.ndarray, mean_distance: np.ndarray, step: int) -> np.ndarray:
        """Each member's alpha rule applied once (Eq. 8, linear or fixed): (E,) -> (E,)."""
        return scheduled_alpha(self._rule, alpha, mean_distance, step, delta=self.delta,
                               alpha_min=self.alpha_min, alpha_max=self.alpha_max,
                               alpha_init=self.alpha_init, decay_steps=self.decay_steps)

    def epsilon(self, step: int) -> np.ndarray:
        """Each member's linearly decayed epsilon at ``step`` (diversity.linear_schedule): (E,)."""
        frac = np.minimum(1.0, step / np.where(self.eps_steps > 0, self.eps_steps, 1))
        eps = self.eps_start + frac * (self.eps_final - self.eps_start)
        return np.where(self.eps_steps > 0, eps, self.eps_final)
