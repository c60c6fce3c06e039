import numpy as np
import pytest

from divrepro.stats import (
    bootstrap_ci,
    bootstrap_diff_ci,
    curve_on_grid,
    median_iqr,
    permutation_test,
    running_last_k_mean,
)


def test_running_last_k_mean():
    out = running_last_k_mean(np.array([1.0, 0.0, 1.0, 1.0]), k=2)
    assert out.tolist() == pytest.approx([1.0, 0.5, 0.5, 1.0])


def test_curve_on_grid_is_a_step_function():
    out = curve_on_grid(np.array([10, 20]), np.array([1.0, 2.0]), np.array([0, 10, 15, 25]))
    assert np.isnan(out[0]) and out[1:].tolist() == [1.0, 1.0, 2.0]


def test_permutation_test_exact_by_hand():
    # a = [3, 4], b = [1, 2]: of the 6 splits only {3, 4} has a difference >= 2.
    assert permutation_test(np.array([3.0, 4.0]), np.array([1.0, 2.0])) == pytest.approx(1 / 6)
    assert permutation_test(np.array([1.0, 1.0]), np.array([1.0, 1.0])) == 1.0


def test_bootstrap_intervals_worked_out_exactly():
    lo, hi = bootstrap_ci(np.array([1.0, 1.0, 1.0]))
    assert lo == hi == 1.0
    # [0, 0, 0, 1]: a resample's mean is k/4 with k ~ Binomial(4, 1/4); P(k <= 2) = 0.949 and
    # P(k <= 3) = 0.996, so the 97.5% quantile is 3/4, and P(k = 0) = 0.316 puts the 2.5% at 0.
    assert bootstrap_ci(np.array([0.0, 0.0, 0.0, 1.0])) == (0.0, 0.75)
    # the difference with a constant group is the same interval, shifted
    assert bootstrap_diff_ci(np.array([0.0, 0.0, 0.0, 1.0]), np.full(4, 0.5)) == (-0.5, 0.25)


def test_permutation_test_monte_carlo_branch_against_exact_values():
    """20 values in two groups of 10: 184,756 splits, above the 20,000 of the exact branch."""
    b = np.zeros(10)
    one = np.r_[1.0, np.zeros(9)]  # p = P(the single 1 lands in a) = 10 / 20
    two = np.r_[1.0, 1.0, np.zeros(8)]  # p = C(18, 8) / C(20, 10) = 43,758 / 184,756
    assert permutation_test(one, b) == pytest.approx(0.5, abs=0.015)
    assert permutation_test(two, b) == pytest.approx(43_758 / 184_756, abs=0.015)
    assert permutation_test(two, b, n_perm=200_000) == pytest.approx(43_758 / 184_756)  # exact


def test_median_iqr_ignores_missing_seeds():
    med, lo, hi = median_iqr(np.array([[1.0, np.nan], [3.0, 2.0], [2.0, np.nan]]))
    assert med.tolist() == [2.0, 2.0] and lo[0] == 1.5 and hi[0] == 2.5


def test_stratified_diff_ci_by_hand():
    from divrepro.stats import stratified_diff_ci

    a1, b1 = np.array([1.0, 1.0]), np.array([0.0, 0.0])
    a2, b2 = np.array([0.5, 0.5]), np.array([0.5, 0.5])
    est, lo, hi = stratified_diff_ci([(a1, b1), (a2, b2)])
    assert est == 0.5 and lo == hi == 0.5  # no spread within groups: a point interval
    est, lo, hi = stratified_diff_ci([(np.array([0.0, 1.0]), np.array([0.0, 0.0]))])
    assert est == 0.5 and lo == 0.0 and hi == 1.0


def test_mean_sd_is_the_sample_sd_by_hand():
    from divrepro.stats import mean_sd

    mean, sd = mean_sd(np.array([1.0, 1.0, 1.0, 1.0, 0.0]))  # the cell the CLI printed as 0.400
    assert mean == pytest.approx(0.8) and sd == pytest.approx(0.4472136, abs=1e-7)
    assert mean_sd(np.array([0.5]))[0] == 0.5 and np.isnan(mean_sd(np.array([0.5]))[1])
    assert all(np.isnan(mean_sd(np.array([]))))


def test_last_episodes_mean_by_hand():
    from divrepro.stats import LAST_EPISODES, last_episodes_mean

    assert LAST_EPISODES == 10
    assert last_episodes_mean(list(range(1, 21))) == 15.5  # the mean of 11..20
    assert last_episodes_mean([1.0, 2.0, 3.0]) == 2.0  # fewer than ten: all of them
