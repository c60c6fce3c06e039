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


def test_bootstrap_intervals():
    lo, hi = bootstrap_ci(np.array([1.0, 1.0, 1.0]))
    assert lo == hi == 1.0
    lo, hi = bootstrap_diff_ci(np.array([1.0, 0.8, 0.9]), np.array([0.0, 0.1, 0.0]))
    assert 0.6 < lo <= hi < 1.0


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
