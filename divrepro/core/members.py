"""Ensemble members with settings of their own: a hyperparameter grid trained as one ensemble.

The E members of one DQN or DDPG ensemble share the network shape, the replay's shape, the
optimisers' learning rates and every loop constant. Each member may set on its own the fields
in :data:`MEMBER_FIELDS`: every :class:`DiversityConfig` field (rule, alpha_0, bounds, delta,
c); for DQN the epsilon schedule and Noisy-DQN's sigma_0; for DDPG the OU noise's sigma and
parameter noise's target distance. Every per-member quantity
is computed elementwise, so a member trains exactly as it would alone
(tests/core/test_members.py). The diversity settings become (E,) arrays in
core/diversity_term.AlphaSchedule, the epsilon schedule in algos/dqn_trainer.py.

Why the learning rate is shared: torch's fused Adam kernel takes one learning rate, and
scaling each member's step afterwards would round differently from the solo run. A grid over
learning rates is one ensemble per rate (``divrepro tune`` groups them so).
"""

from __future__ import annotations

import dataclasses
from typing import Any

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


def member_configs(cfg: Any, n: int, members: list[Any] | None) -> list[Any]:
    """One config per member (``cfg`` for all when ``members`` is None), checked to share
    every field outside :data:`MEMBER_FIELDS`."""
    members = members or [cfg] * n
    if len(members) != n:
        raise ValueError(f"{len(members)} member configs for {n} members")
    check_members(members)
    return members
