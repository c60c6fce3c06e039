"""Evidence that the diversity term ran: each member's statistics over one logged window.

A window is the updates between two progress rows of a member (one episode). Per window the
diversity term (core/diversity_term.DiversityTerm) records, for every member, how many updates
it made and their means of: D (the unclipped distance), alpha at its floor, alpha at its cap,
the share of samples whose D was clipped (no gradient, Sec. 3.4), and the diversity term's
share of the loss gradient at the network's output (sampled every ``grad_every``-th update).
``divrepro/activity.py`` turns these into the *active* verdict.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from divrepro.core import backward
from divrepro.core.progress import DIAGNOSTIC_COLUMNS

GRAD_EVERY = 10  # updates between two samples of the gradient share (it costs two backwards)
_SUMS = ("updates", "distance", "floor", "cap", "clipped", "grad", "grad_n")


class DiversityWindow:
    """Running sums per member (E,); :meth:`pop` returns a member's means and restarts it."""

    def __init__(self, n: int) -> None:
        self.sums = {k: np.zeros(n) for k in _SUMS}

    def add(self, distance: np.ndarray, at_floor: np.ndarray, at_cap: np.ndarray,
            clipped: np.ndarray, grad_share: np.ndarray | None) -> None:
        """One update of every member; all arguments (E,)."""
        s = self.sums
        s["updates"] += 1
        s["distance"] += distance
        s["floor"] += at_floor
        s["cap"] += at_cap
        s["clipped"] += clipped
        if grad_share is not None:
            s["grad"] += grad_share
            s["grad_n"] += 1

    def pop(self, k: int) -> dict[str, Any]:
        """Member k's window as progress columns (None where it had no update)."""
        s = {name: float(v[k]) for name, v in self.sums.items()}
        for v in self.sums.values():
            v[k] = 0.0
        n = s["updates"]
        if n == 0:
            return {c: (0 if c == "updates" else None) for c in DIAGNOSTIC_COLUMNS}
        return {"updates": int(n), "distance_mean": s["distance"] / n,
                "alpha_floor_share": s["floor"] / n, "alpha_cap_share": s["cap"] / n,
                "clipped_share": s["clipped"] / n,
                "grad_share": s["grad"] / s["grad_n"] if s["grad_n"] else None}

    def state(self) -> dict[str, np.ndarray]:
        return {k: v.copy() for k, v in self.sums.items()}

    def load(self, state: dict[str, Any]) -> None:
        self.sums = {k: np.array(state[k], dtype=np.float64) for k in _SUMS}


def gradient_share(td: torch.Tensor, div_term: torch.Tensor, q_all: torch.Tensor
                   ) -> torch.Tensor:
    """The diversity term's share of the loss gradient at the network's output, per member:
    |d(alpha E[clip D])/dy| / (|dL/dy| + |d(alpha E[clip D])/dy|), in [0, 1], with L the
    algorithm's own loss (DQN's TD loss, DDPG's actor loss, A2C's loss) and y the output both
    terms see (Q-values, the actor's actions, the policy logits).

    Shapes: td (E,) = L, div_term (E,) = alpha E[clip D], q_all (E, B, ...) = y -> (E,);
    with E = 1, y may lack the member axis.
    Measured where both terms meet, so it costs two small backward passes, not two through
    the network. The graph is kept for the update's own backward pass.
    """
    g_td, = backward.grad(td, [q_all], retain_graph=True)
    g_div, = backward.grad(div_term, [q_all], retain_graph=True)
    e = td.shape[0]  # one member may see an output without a member axis (A2C's (B, A))
    n_td, n_div = g_td.reshape(e, -1).norm(dim=1), g_div.reshape(e, -1).norm(dim=1)
    return n_div / (n_td + n_div).clamp_min(1e-30)
