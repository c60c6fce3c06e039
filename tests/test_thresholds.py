"""Every rule's thresholds pinned at their boundaries: a test per side of each comparison, so
that a `>=` turned `>` (or a constant moved) fails here."""

import numpy as np
import pandas as pd
import pytest

from divrepro import activity
from divrepro.report.claims import TOLERANCE, stratified_permutation_p, verdict
from divrepro.stats import MIN_SEEDS, claim_verdict


def test_window_activity_boundaries():
    g = activity.GRAD_SHARE_MIN
    f = activity.FLOOR_SHARE_MAX
    assert (g, f) == (0.01, 0.5)
    got = activity.window_active(np.array([g, np.nextafter(g, 0), 0.5, 0.5]),
                                 np.array([0.0, 0.0, np.nextafter(f, 0), f]))
    assert got.tolist() == [True, False, True, False]  # share >= 1%, floor share < half


def test_cell_activity_boundary_and_the_exploration_phase_edge():
    assert activity.CELL_ACTIVE_MIN == 0.5 and activity.PHASE == 0.3
    assert activity.cell_activity([0.5, 0.5, 0.5]) == (0.5, True)
    assert activity.cell_activity([0.49, 0.49, 0.9])[1] is False
    # a window ending exactly at 30% of the steps is in the phase; one step later is not
    p = pd.DataFrame({"step": [300, 301], "updates": [10, 10], "grad_share": [0.5, 0.0],
                      "alpha_floor_share": [0.0, 0.0]})
    assert activity.active_share(p, 1_000) == 1.0
    # the late window: strictly after 90% of the steps
    assert activity.late_active_share(p.assign(step=[900, 901]), 1_000) == 0.0


def test_flag_boundaries():
    assert activity.cell_flags([0.5], [0.5]) == ["actor saturated", "alpha pinned at its cap"]
    below = np.nextafter(0.5, 0)
    assert activity.cell_flags([below], [below]) == []


def test_verdict_tolerance_boundary():
    col_paper = {"dqn": 0.3, "noisy-dqn": 0.4, "div-dqn": 1.0}
    assert TOLERANCE == 0.1
    # a point interval 0.1 from the paper (|0.5 - 0.4| is 0.1 in floating point, to the last
    # bit below it): reproduced; 0.11 away: not (Div-DQN not best in its column either)
    assert verdict(np.full(3, 0.5), 0.4, {"div-dqn": 0.5}, col_paper, "div-dqn") == "reproduced"
    assert verdict(np.full(3, 0.5), 0.39, {"div-dqn": 0.5, "dqn": 0.9}, col_paper,
                   "div-dqn") == "not"


def test_claim_verdict_minimum_seeds_boundary():
    assert MIN_SEEDS == 5
    assert claim_verdict(0.1, 0.2, MIN_SEEDS, MIN_SEEDS) == "supported"
    assert claim_verdict(0.1, 0.2, MIN_SEEDS - 1, 10) == f"undecided: {MIN_SEEDS - 1} seeds"
    assert claim_verdict(0.0, 0.2, 5, 5) == "undecided"  # an interval touching 0 decides nothing


def test_stratified_permutation_p_by_hand():
    """One stratum, 2 v 2 seeds, complete separation: of the 6 splits, only the observed one
    reaches its difference, so p = 1/6; equal groups give p = 1; no strata, None."""
    a, b = np.array([1.0, 1.0]), np.array([0.0, 0.0])
    assert stratified_permutation_p([(a, b)]) == pytest.approx(1 / 6, abs=0.01)
    assert stratified_permutation_p([(a, a)]) == 1.0
    assert stratified_permutation_p([]) is None
    # two strata pooled: each 1/6, and both separated only in 1/36 of the joint permutations
    assert stratified_permutation_p([(a, b), (a, b)]) == pytest.approx(1 / 36, abs=0.005)
