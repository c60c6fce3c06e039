"""Ensemble members with settings of their own: a hyperparameter grid trained as one ensemble.

The E members of one DQN or DDPG ensemble share the network shape, the replay's shape and
every loop constant. Each member may set on its own the fields in :data:`MEMBER_FIELDS`:
every :class:`DiversityConfig` field (rule, alpha_0, bounds, delta, c); for DQN the epsilon
schedule, Noisy-DQN's sigma_0 and the learning rate; for DDPG the OU noise's sigma and
parameter noise's target distance. DQN and Div-DQN may share an ensemble (the config's
``ensemble_methods``): a DQN member is a diversity member whose alpha is 0 throughout, which
leaves its loss and gradients bit for bit the baseline's. Every per-member quantity is
computed elementwise, so a member trains exactly as it would alone
(tests/core/test_members.py). The diversity settings become (E,) arrays in
core/diversity_term.AlphaSchedule, the epsilon schedule in algos/dqn_trainer.py, the learning
rates optim.MemberAdam's runs of members.

DDPG's learning rates stay shared: its flat buffers (core/flat.py) update all members in one
fused call, which takes one rate.
"""

from __future__ import annotations

import dataclasses
from typing import Any

MEMBER_FIELDS = ("eps_start", "eps_final", "exploration_fraction", "noisy_sigma0", "div",
                 "lr", "ou_sigma", "param_delta")  # the last two: DDPG's (algos/ddpg.py)


def ensemble_key(cfg: Any) -> tuple[tuple[str, str], ...]:
    """The fields members of one ensemble must share, as a hashable key; ``method`` stands
    for the methods it may share an ensemble with (MethodConfig.ensemble_methods)."""
    return tuple((f.name, cfg.member_kind if f.name == "method" else repr(getattr(cfg, f.name)))
                 for f in dataclasses.fields(cfg) if f.name not in MEMBER_FIELDS)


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
