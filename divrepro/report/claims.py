"""Verdicts per Table 1 cell and a test of the paper's central gridworld claim.

The rules were fixed before any full-budget result was seen (see REPRODUCE.md):
- reproduced: |ours - paper| <= 0.1, or the paper's value lies in our 95% bootstrap CI;
- partly: not reproduced, but the method's rank within its column (which of the three methods
  is best) agrees with the paper's, or for a baseline both are at or below Div-DQN;
- not: otherwise.
The claim "Div-DQN beats DQN and Noisy-DQN on the sparse grids" is tested per cell with a
bootstrap CI of the difference of means over seeds and a one-sided permutation test, and pooled
over the sparse cells with a permutation test of the per-cell differences' sign (stratified).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from divrepro.paper import TABLE1
from divrepro.report.load import Run
from divrepro.stats import bootstrap_ci, bootstrap_diff_ci, permutation_test

TOLERANCE = 0.1


def seed_values(runs: list[Run]) -> dict[tuple[str, int, str], np.ndarray]:
    """Each seed's last-ten-episode average per (reward, size, method) cell."""
    out: dict[tuple[str, int, str], list[float]] = {}
    for run in runs:
        if run.section != "gridworld" or run.progress.empty:
            continue
        key = (run.spec["env"]["reward"], int(run.spec["env"]["size"]), run.method)
        out.setdefault(key, []).append(float(run.progress["return"].to_numpy()[-10:].mean()))
    return {k: np.array(v) for k, v in out.items()}


def verdict(
    ours: np.ndarray, paper: float, column_ours: dict[str, float],
    column_paper: dict[str, float], method: str,
) -> str:
    lo, hi = bootstrap_ci(ours)
    if abs(ours.mean() - paper) <= TOLERANCE or lo <= paper <= hi:
        return "reproduced"
    if method == "div-dqn":
        best_paper = max(column_paper, key=column_paper.get)
        best_ours = max(column_ours, key=column_ours.get)
        return "partly" if best_paper == best_ours == "div-dqn" else "not"
    if "div-dqn" in column_ours and column_ours[method] <= column_ours["div-dqn"]:
        return "partly"
    return "not"


def verdict_frame(runs: list[Run]) -> pd.DataFrame:
    values = seed_values(runs)
    rows = []
    for (reward, size, method), paper in TABLE1.items():
        ours = values.get((reward, size, method))
        if ours is None or not len(ours):
            rows.append({"reward": reward, "size": size, "method": method, "n_seeds": 0,
                         "ours": np.nan, "ci_lo": np.nan, "ci_hi": np.nan, "paper": paper,
                         "verdict": "no runs"})
            continue
        col_ours = {m: values[(reward, size, m)].mean() for m in ("dqn", "noisy-dqn", "div-dqn")
                    if (reward, size, m) in values}
        col_paper = {m: TABLE1[(reward, size, m)] for m in ("dqn", "noisy-dqn", "div-dqn")}
        lo, hi = bootstrap_ci(ours)
        rows.append({"reward": reward, "size": size, "method": method, "n_seeds": len(ours),
                     "ours": ours.mean(), "ci_lo": lo, "ci_hi": hi, "paper": paper,
                     "verdict": verdict(ours, paper, col_ours, col_paper, method)})
    return pd.DataFrame(rows)


def claim_frame(runs: list[Run]) -> pd.DataFrame:
    """Div-DQN minus each baseline, per cell: difference, 95% bootstrap CI, permutation p."""
    values = seed_values(runs)
    rows = []
    for (reward, size, method) in sorted(values):
        if method != "div-dqn":
            continue
        div = values[(reward, size, method)]
        for base in ("dqn", "noisy-dqn"):
            other = values.get((reward, size, base))
            if other is None:
                continue
            lo, hi = bootstrap_diff_ci(div, other)
            rows.append({"reward": reward, "size": size, "baseline": base,
                         "div_mean": div.mean(), "baseline_mean": other.mean(),
                         "diff": div.mean() - other.mean(), "ci_lo": lo, "ci_hi": hi,
                         "p_one_sided": permutation_test(div, other)})
    return pd.DataFrame(rows)


def pooled_sparse_p(runs: list[Run], baseline: str, n_perm: int = 20_000) -> float | None:
    """Stratified permutation test over the sparse cells: labels are permuted within each size.

    Statistic: the sum over sizes of mean(Div-DQN) - mean(baseline). One-sided p-value.
    """
    values = seed_values(runs)
    strata = [(values[("sparse", s, "div-dqn")], values[("sparse", s, baseline)])
              for s in sorted({k[1] for k in values if k[0] == "sparse"})
              if ("sparse", s, "div-dqn") in values and ("sparse", s, baseline) in values]
    if not strata:
        return None
    rng = np.random.default_rng(0)
    observed = sum(a.mean() - b.mean() for a, b in strata)
    count = 0
    for _ in range(n_perm):
        total = 0.0
        for a, b in strata:
            pooled = rng.permutation(np.concatenate([a, b]))
            total += pooled[: len(a)].mean() - pooled[len(a):].mean()
        count += total >= observed - 1e-12
    return float(count / n_perm)


def claims_markdown(runs: list[Run]) -> str:
    v = verdict_frame(runs)
    c = claim_frame(runs)
    out = ["# Table 1 verdicts and the central claim", "",
           "Verdict rules (fixed in advance): *reproduced* if |ours - paper| <= 0.1 or the "
           "paper's value is inside our 95% bootstrap CI over seeds; *partly* if not, but the "
           "paper's ordering holds (Div-DQN best in its column, or a baseline not above "
           "Div-DQN); *not* otherwise.", "",
           "| reward | size | method | seeds | ours (95% CI) | paper | verdict |",
           "|---|---|---|---|---|---|---|"]
    for _, r in v.iterrows():
        ours = "-" if r.n_seeds == 0 else f"{r.ours:.3f} ({r.ci_lo:.3f}, {r.ci_hi:.3f})"
        out.append(f"| {r.reward} | {r['size']} | {r.method} | {r.n_seeds} | {ours} | "
                   f"{r.paper:.3f} | {r.verdict} |")
    out += ["", "## Div-DQN minus baseline (last-ten-episode average)", "",
            "| reward | size | baseline | Div-DQN | baseline | difference (95% CI) | "
            "one-sided permutation p |", "|---|---|---|---|---|---|---|"]
    for _, r in c.iterrows():
        out.append(f"| {r.reward} | {r['size']} | {r.baseline} | {r.div_mean:.3f} | "
                   f"{r.baseline_mean:.3f} | {r['diff']:+.3f} ({r.ci_lo:+.3f}, {r.ci_hi:+.3f}) | "
                   f"{r.p_one_sided:.3f} |")
    out += ["", "Pooled over the sparse grids (stratified permutation test, one-sided):"]
    for base in ("dqn", "noisy-dqn"):
        p = pooled_sparse_p(runs, base)
        out.append(f"- Div-DQN > {base}: p = {'-' if p is None else f'{p:.4f}'}")
    return "\n".join(out) + "\n"
