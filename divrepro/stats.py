"""Statistics over seeds: pure numpy functions with small, hand-checkable behaviour."""

from __future__ import annotations

import itertools

import numpy as np

LAST_EPISODES = 10  # the paper's evaluation: the last ten training episodes (Sec. 4.2)


def last_episodes_mean(values: np.ndarray | list[float]) -> float:
    """Mean of the last :data:`LAST_EPISODES` values (returns or successes), or of all when
    fewer: (n,) -> float. The one home of "last ten" (runs' result.json, the report)."""
    return float(np.mean(np.asarray(values, dtype=np.float64)[-LAST_EPISODES:]))


def first_success_fraction(steps: np.ndarray, success: np.ndarray, budget: int) -> float:
    """When a run first reached the goal, as a fraction of its budget: the env step at the end
    of its first successful episode / budget, censored at 1.0 for a run that never succeeded
    (issue 29's *finding* statistic). Shapes: steps (n,) increasing, success (n,) -> float."""
    hit = np.flatnonzero(np.asarray(success, dtype=np.float64) > 0)
    if not len(hit) or budget <= 0:
        return 1.0
    return float(min(np.asarray(steps, dtype=np.float64)[hit[0]] / budget, 1.0))


MIN_SEEDS = 5  # a claim is decided only with at least this many seeds a side


def claim_verdict(lo: float, hi: float, n_a: int, n_b: int, higher_is_better: bool = True
                  ) -> str:
    """A pre-registered two-sided rule on the CI (lo, hi) of mean(method) - mean(baseline):
    ``supported`` when the CI excludes 0 on the method's side, ``contradicted`` when on the
    baseline's, ``undecided`` otherwise; ``undecided: n seeds`` with fewer than
    :data:`MIN_SEEDS` seeds on either side (n the smaller count)."""
    if min(n_a, n_b) < MIN_SEEDS:
        return f"undecided: {min(n_a, n_b)} seeds"
    better, worse = (lo > 0, hi < 0) if higher_is_better else (hi < 0, lo > 0)
    return "supported" if better else "contradicted" if worse else "undecided"


def mean_sd(values: np.ndarray) -> tuple[float, float]:
    """Mean and sample standard deviation (ddof 1, NaN for fewer than two values) of (n,):
    the one convention of every table, the CLI's closing tables and the report's alike."""
    v = np.asarray(values, dtype=np.float64)
    if len(v) == 0:
        return float("nan"), float("nan")
    return float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else float("nan")


def running_last_k_mean(returns: np.ndarray, k: int = LAST_EPISODES) -> np.ndarray:
    """Mean of the last ``k`` episode returns at each episode: (n,) -> (n,)."""
    r = np.asarray(returns, dtype=np.float64)
    c = np.concatenate([[0.0], np.cumsum(r)])
    idx = np.arange(1, len(r) + 1)
    lo = np.maximum(0, idx - k)
    return (c[idx] - c[lo]) / (idx - lo)


def curve_on_grid(steps: np.ndarray, values: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Step-function value at each grid point: the last value logged at or before it (NaN if none).

    Shapes: steps (n,) increasing, values (n,), grid (g,) -> (g,).
    """
    pos = np.searchsorted(np.asarray(steps), np.asarray(grid), side="right") - 1
    out = np.full(len(grid), np.nan)
    ok = pos >= 0
    out[ok] = np.asarray(values, dtype=np.float64)[pos[ok]]
    return out


def bootstrap_ci(
    values: np.ndarray, n_boot: int = 10_000, level: float = 0.95, seed: int = 0
) -> tuple[float, float]:
    """Percentile bootstrap confidence interval of the mean: (n,) -> (lo, hi)."""
    v = np.asarray(values, dtype=np.float64)
    rng = np.random.default_rng(seed)
    means = v[rng.integers(0, len(v), size=(n_boot, len(v)))].mean(axis=1)
    tail = (1.0 - level) / 2.0
    return float(np.quantile(means, tail)), float(np.quantile(means, 1.0 - tail))


def bootstrap_diff_ci(
    a: np.ndarray, b: np.ndarray, n_boot: int = 10_000, level: float = 0.95, seed: int = 0
) -> tuple[float, float]:
    """Percentile bootstrap CI of mean(a) - mean(b), resampling each group's seeds."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    rng = np.random.default_rng(seed)
    ma = a[rng.integers(0, len(a), size=(n_boot, len(a)))].mean(axis=1)
    mb = b[rng.integers(0, len(b), size=(n_boot, len(b)))].mean(axis=1)
    tail = (1.0 - level) / 2.0
    d = ma - mb
    return float(np.quantile(d, tail)), float(np.quantile(d, 1.0 - tail))


def stratified_diff_ci(
    strata: list[tuple[np.ndarray, np.ndarray]], n_boot: int = 10_000, level: float = 0.95,
    seed: int = 0,
) -> tuple[float, float, float]:
    """The mean over strata of mean(a) - mean(b), with a percentile bootstrap CI that
    resamples seeds within each group of each stratum: [((n_a,), (n_b,)), ...] ->
    (estimate, lo, hi)."""
    rng = np.random.default_rng(seed)
    est = float(np.mean([a.mean() - b.mean() for a, b in strata]))
    boots = np.zeros(n_boot)
    for a, b in strata:
        boots += (rng.choice(a, (n_boot, len(a))).mean(1) - rng.choice(b, (n_boot, len(b))).mean(1))
    boots /= len(strata)
    tail = (1 - level) / 2
    return est, float(np.quantile(boots, tail)), float(np.quantile(boots, 1 - tail))


def permutation_test(a: np.ndarray, b: np.ndarray, n_perm: int = 20_000, seed: int = 0) -> float:
    """One-sided p-value for mean(a) > mean(b) by permuting group labels.

    Exact (every split enumerated) when there are at most 20,000 splits, else Monte Carlo.
    """
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    pooled = np.concatenate([a, b])
    n, na = len(pooled), len(a)
    observed = a.mean() - b.mean()
    n_splits = _n_choose_k(n, na)
    if n_splits <= n_perm:
        diffs = []
        total = pooled.sum()
        for idx in itertools.combinations(range(n), na):
            sa = pooled[list(idx)].sum()
            diffs.append(sa / na - (total - sa) / (n - na))
        diffs_arr = np.array(diffs)
    else:
        rng = np.random.default_rng(seed)
        perms = np.argsort(rng.random((n_perm, n)), axis=1)
        sa = pooled[perms[:, :na]].mean(axis=1)
        sb = pooled[perms[:, na:]].mean(axis=1)
        diffs_arr = sa - sb
    return float(np.mean(diffs_arr >= observed - 1e-12))


def _n_choose_k(n: int, k: int) -> int:
    from math import comb

    return comb(n, k)


def median_iqr(curves: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Median, 25th and 75th percentile over seeds: (seeds, g) -> three (g,) arrays."""
    with np.errstate(all="ignore"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return (np.nanmedian(curves, axis=0), np.nanpercentile(curves, 25, axis=0),
                    np.nanpercentile(curves, 75, axis=0))
