"""The diversity term's one home: alpha's state and rule, clipping by c, and its evidence.

Every learner with a diversity variant (DQN's Eq. 5, DDPG's Eq. 6, A2C's Eq. 7) owns one
:class:`DiversityTerm` for its E members and calls :meth:`DiversityTerm.loss` once per update:

    L_D = L - alpha E[w clip(D, c)]    (Eq. 4, Sec. 3.4; w = 1 except Eq. 7's Eq. 9 weights)

The term keeps each member's alpha (E,) and moves it by the member's rule afterwards (Eq. 8,
bounded; linear; fixed), clips D at the member's c, and records per update the evidence that
it ran (diagnostics.DiversityWindow: D, alpha at its floor or cap, the clipped share, and every
``grad_every``-th update the term's share of the loss gradient). Its state goes into the
learner's checkpoint under the keys ``alpha``, ``last_distance`` and ``window``.

:class:`PriorPolicies` is Div-A2C's side of the term: the n most recent frozen copies pi' of
the policy, each with its performance P(pi'), and their Eq. (9) weights.

The maths are the pure functions of :mod:`divrepro.diversity`; this module only holds state.
"""

from __future__ import annotations

import copy
import functools
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import nn

from divrepro.core.diagnostics import GRAD_EVERY, DiversityWindow, gradient_share
from divrepro.diversity import (
    clip_distance,
    diversity_loss,
    performance_based_alpha,
    scheduled_alpha,
)


@dataclass(frozen=True)
class AlphaSchedule:
    """Each member's alpha rule and its settings as (E,) arrays (one member per config)."""

    rule: np.ndarray  # "distance", "linear" or "fixed"; "fixed" at 0 for a baseline
    alpha_init: np.ndarray
    alpha_min: np.ndarray
    alpha_max: np.ndarray
    delta: np.ndarray
    clip_c: np.ndarray
    decay_steps: np.ndarray

    @classmethod
    def of(cls, cfgs: Sequence[Any]) -> AlphaSchedule:
        """From member configs with ``diversity`` (the rule or None), ``div`` and
        ``total_steps`` (core/config.MethodConfig)."""
        def col(get: Any, dtype: Any = np.float64) -> np.ndarray:
            return np.array([get(c) for c in cfgs], dtype=dtype)

        return cls(
            rule=col(lambda c: c.diversity or "fixed", object),
            alpha_init=col(lambda c: 0.0 if c.diversity is None else c.div.alpha_init),
            alpha_min=col(lambda c: c.div.alpha_min), alpha_max=col(lambda c: c.div.alpha_max),
            delta=col(lambda c: c.div.delta), clip_c=col(lambda c: c.div.clip_c),
            decay_steps=col(lambda c: int(c.div.decay_fraction * c.total_steps), np.int64))

    @functools.cached_property
    def _rule(self) -> str | np.ndarray:
        """The one rule all members share (scheduled_alpha's one-branch path), else all (E,)."""
        return str(self.rule[0]) if len(set(self.rule.tolist())) == 1 else self.rule

    def initial(self) -> np.ndarray:
        """alpha_0 of each member (0 for a method without the diversity term): (E,)."""
        return self.alpha_init.copy()

    def next(self, alpha: np.ndarray, mean_distance: np.ndarray, step: int) -> np.ndarray:
        """Each member's rule applied once (Eq. 8 bounded, linear or fixed): (E,) -> (E,)."""
        return scheduled_alpha(self._rule, alpha, mean_distance, step, delta=self.delta,
                               alpha_min=self.alpha_min, alpha_max=self.alpha_max,
                               alpha_init=self.alpha_init, decay_steps=self.decay_steps)


class DiversityTerm:
    """alpha E[w clip(D, c)] for E members: its alpha state, rule, clip and diagnostics.

    ``members``: one config per member (they may differ in their ``div`` settings,
    core/members.py). ``active`` is False when every member is a baseline: then nothing here
    runs. A baseline member of an active term (DQN beside Div-DQN) has alpha 0 throughout,
    so ``L - 0 E[clip D]`` is its loss L exactly, and its logs carry no alpha.
    """

    def __init__(self, members: Sequence[Any], device: torch.device | str = "cpu",
                 grad_every: int = GRAD_EVERY) -> None:
        self.on = np.array([m.diversity is not None for m in members])  # (E,) bool
        self.active = bool(self.on.any())
        self.schedule = AlphaSchedule.of(members)
        self.n, self.grad_every, self.device = len(members), grad_every, torch.device(device)
        self.alpha = self.schedule.initial()
        self.last_distance = np.full(self.n, np.nan)  # E[D] of the last update, for Eq. (8)
        if (self.schedule.clip_c <= 0).any():  # checked here once, not on every update
            raise ValueError(f"clip constant c must be positive, got {self.schedule.clip_c}")
        self.clip_c = torch.tensor(self.schedule.clip_c, dtype=torch.float32,
                                   device=self.device).unsqueeze(1)  # (E, 1)
        self.window = DiversityWindow(self.n)

    def loss(self, base_loss: torch.Tensor, distance: torch.Tensor, output: torch.Tensor,
             step: int, update: int, weights: torch.Tensor | None = None) -> torch.Tensor:
        """L - alpha E[w clip(D, c)] (Eq. 4), then record the update and move alpha.

        Shapes: base_loss (E,) = L; distance (E, ...) = unclipped D per sample (the
        expectation is the mean over all but the first axis); weights broadcastable to it, or
        None; output = the tensor both terms see (Q-values, actions, logits), where the
        gradient share is measured on every ``grad_every``-th ``update``. -> (E,).
        """
        alpha = torch.from_numpy(self.alpha.astype(np.float32)).to(self.device)
        clipped = clip_distance(distance, self.clip_c)
        weighted = clipped if weights is None else weights * clipped
        weighted = weighted.flatten(1)
        share = None
        if update % self.grad_every == 0:
            term = alpha * weighted.mean(dim=-1)
            share = gradient_share(base_loss, term, output).cpu().numpy()
        # E[D] and the clipped share (|D| > c: clamping moved it) in one reduction and one
        # copy to the host (the update's hot path): (2, E)
        d = distance.detach().flatten(1)
        moved = (clipped.detach() != distance.detach()).flatten(1).to(d.dtype)
        stats = torch.stack((d, moved)).mean(dim=-1).cpu().numpy()
        self.last_distance = stats[0].astype(np.float64)
        sch = self.schedule
        self.window.add(self.last_distance, self.alpha <= sch.alpha_min,
                        self.alpha >= sch.alpha_max, stats[1], share)
        self.alpha = sch.next(self.alpha, self.last_distance, step)
        return diversity_loss(base_loss, weighted, alpha)

    def log_columns(self, k: int) -> dict[str, Any]:
        """Member k's progress columns: alpha, distance and its window's diagnostics (closing
        the window); alpha and distance None for a baseline."""
        if not self.on[k]:
            if self.active:
                self.window.pop(k)  # restart the window all the same
            return {"alpha": None, "distance": None}
        return {"alpha": float(self.alpha[k]), "distance": float(self.last_distance[k]),
                **self.window.pop(k)}

    def state(self) -> dict[str, Any]:
        """Per-member state, members on the first axis (numpy: outside learner_sha256)."""
        return {"alpha": self.alpha.copy(), "last_distance": self.last_distance.copy(),
                "window": self.window.state()}

    def load(self, st: dict[str, Any]) -> None:
        self.alpha = np.array(st["alpha"], dtype=np.float64).reshape(self.n)
        self.last_distance = np.array(st["last_distance"], dtype=np.float64).reshape(self.n)
        if "window" in st:  # checkpoints from before the diagnostics have none
            self.window.load(st["window"])


class PriorPolicies:
    """Div-A2C's pi': the ``n`` most recent frozen copies of the policy, each with P(pi').

    P(pi') (Eq. 9's "average performance of pi' over five episodes") is the mean return of
    every episode that finished while the policy that became pi' was acting: since the
    previous prior was frozen. If fewer than ``episodes`` finished then, it is the mean of the
    last ``episodes`` finished, widened to every episode that finished at the same step as the
    earliest of them (episodes ending together are not ranked by env index); 0 before any
    finished. Eq. (9) turns the P of all priors into their weights, ``tie`` deciding a tie
    (diversity.performance_based_alpha).
    """

    def __init__(self, n: int, episodes: int, mode: str, tie: str = "middle") -> None:
        self.mode, self.episodes, self.tie = mode, episodes, tie
        self.priors: deque[tuple[nn.Module, float]] = deque(maxlen=n)
        # (step, return) of the finished episodes P may still read: those since the last
        # freeze, and before them the fewest that make up ``episodes`` in whole steps
        self.finished: list[tuple[int, float]] = []
        self.since_freeze = 0

    def __len__(self) -> int:
        return len(self.priors)

    def record(self, episode_return: float, step: int) -> None:
        """An episode finished at env step ``step`` (the trainer's, shared by the episodes
        that end in the same step of the vectorised envs)."""
        self.finished.append((int(step), float(episode_return)))
        self.since_freeze += 1

    def performance(self) -> float:
        """P of a prior frozen now (the rule in the class docstring)."""
        if self.since_freeze >= self.episodes:
            return float(np.mean([r for _, r in self.finished[-self.since_freeze:]]))
        tail = self._tail()
        return float(np.mean([r for _, r in tail])) if tail else 0.0

    def _tail(self) -> list[tuple[int, float]]:
        """The last ``episodes`` finished episodes and every one that ended with the earliest."""
        if not self.finished:
            return []
        first_step = self.finished[-min(self.episodes, len(self.finished))][0]
        start = len(self.finished) - min(self.episodes, len(self.finished))
        while start > 0 and self.finished[start - 1][0] == first_step:
            start -= 1
        return self.finished[start:]

    def freeze(self, model: nn.Module) -> None:
        """pi' := a frozen copy of ``model``, with P(pi') by :meth:`performance`."""
        prior = copy.deepcopy(model).requires_grad_(False)
        self.priors.append((prior, self.performance()))
        self.since_freeze = 0
        self.finished = self._tail()  # all a later P can read of what has finished so far

    def modules(self) -> list[nn.Module]:
        return [p for p, _ in self.priors]

    def weights(self) -> np.ndarray:
        """alpha_pi' of each prior by Eq. (9), proactive or reactive: (n,)."""
        return performance_based_alpha(np.array([perf for _, perf in self.priors]), self.mode,
                                       self.tie)

    def state(self) -> dict[str, Any]:
        return {"priors": [(p.state_dict(), perf) for p, perf in self.priors],
                "finished_episodes": [list(e) for e in self.finished],
                "since_freeze": self.since_freeze}

    def load(self, st: dict[str, Any], model: nn.Module) -> None:
        """Restore priors as copies of ``model`` holding the saved weights."""
        self.priors.clear()
        for sd, perf in st["priors"]:
            prior = copy.deepcopy(model).requires_grad_(False)
            prior.load_state_dict(sd)
            self.priors.append((prior, perf))
        self.finished = [(int(s), float(r)) for s, r in st["finished_episodes"]]
        self.since_freeze = int(st["since_freeze"])
