"""Verdicts per Table 1 cell and a test of the paper's central gridworld claim.

The rules were fixed before any full-budget result was seen (see REPRODUCE.md):
- reproduced: |ours - paper| <= 0.1, or the paper's value lies in our 95% bootstrap CI;
- partly: not reproduced, but the method's rank within its column (which of the three methods
  is best) agrees with the paper's, or for a baseline both are at or below Div-DQN (only a
  Div-DQN cell shown active, activity.py, can rank a baseline so);
- not: otherwise.
The claim "Div-DQN beats DQN and Noisy-DQN on the sparse grids" is tested per cell with a
bootstrap CI of the difference of means over seeds and a one-sided permutation test, and pooled
over the sparse cells with a permutation test of the per-cell differences' sign (stratified).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd

from divrepro.activity import INACTIVE, NOT_LOGGED, cell_activity
from divrepro.paper import TABLE1
from divrepro.report.load import Run, condition_label, condition_order
from divrepro.stats import (
    bootstrap_ci,
    bootstrap_diff_ci,
    last_episodes_mean,
    permutation_test,
    stratified_diff_ci,
)

TOLERANCE = 0.1


def gridworld_cells(runs: list[Run], reading: str) -> dict[tuple[str, int, str], list[Run]]:
    out: dict[tuple[str, int, str], list[Run]] = {}
    for run in runs:
        if run.section != "gridworld" or run.progress.empty or run.reading != reading:
            continue
        key = (run.spec["env"]["reward"], int(run.spec["env"]["size"]), run.method)
        out.setdefault(key, []).append(run)
    return out


def seed_values(runs: list[Run], reading: str = "scaled"
                ) -> dict[tuple[str, int, str], np.ndarray]:
    """Each seed's last-ten-episode average per (reward, size, method) cell of one reading."""
    return {k: np.array([last_episodes_mean(r.progress["return"].to_numpy()) for r in rs])
            for k, rs in gridworld_cells(runs, reading).items()}


def cell_active(runs: list[Run], reading: str = "scaled"
                ) -> dict[tuple[str, int, str], bool | None]:
    """Per cell: whether its diversity term was active (activity.py); None for a baseline."""
    return {k: cell_activity([r.active_share for r in rs])[1]
            for k, rs in gridworld_cells(runs, reading).items()}


def readings(runs: list[Run]) -> list[str]:
    """The gridworld conditions present, the latest round first (round 2's, bootstrap before
    terminal), then round 1's scaled reading, then the rest."""
    found = {r.reading for r in runs if r.section == "gridworld"}
    return sorted(found, key=condition_order) or ["scaled"]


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


def _verdict_if_tested(ours: np.ndarray, paper: float, column_ours: dict[str, float],
                       column_paper: dict[str, float], method: str, active: bool | None) -> str:
    """:func:`verdict`, except for a Div-DQN cell not shown to be active (activity.py)."""
    if method == "div-dqn" and active is not True:
        return INACTIVE if active is False else NOT_LOGGED
    return verdict(ours, paper, column_ours, column_paper, method)


def verdict_frame(runs: list[Run], reading: str = "scaled") -> pd.DataFrame:
    values = seed_values(runs, reading)
    active = cell_active(runs, reading)
    rows = []
    for (reward, size, method), paper in TABLE1.items():
        ours = values.get((reward, size, method))
        if ours is None or not len(ours):
            rows.append({"reward": reward, "size": size, "method": method, "n_seeds": 0,
                         "ours": np.nan, "ci_lo": np.nan, "ci_hi": np.nan, "paper": paper,
                         "verdict": "no runs"})
            continue
        # a Div-DQN cell that is not a test of the method cannot rank a baseline ("partly")
        div_tested = active.get((reward, size, "div-dqn")) is True
        col_ours = {m: values[(reward, size, m)].mean() for m in ("dqn", "noisy-dqn", "div-dqn")
                    if (reward, size, m) in values and (m != "div-dqn" or div_tested)}
        col_paper = {m: TABLE1[(reward, size, m)] for m in ("dqn", "noisy-dqn", "div-dqn")}
        lo, hi = bootstrap_ci(ours)
        rows.append({"reward": reward, "size": size, "method": method, "n_seeds": len(ours),
                     "ours": ours.mean(), "ci_lo": lo, "ci_hi": hi, "paper": paper,
                     "verdict": _verdict_if_tested(ours, paper, col_ours, col_paper, method,
                                                   active.get((reward, size, method)))})
    return pd.DataFrame(rows)


def claim_frame(runs: list[Run], reading: str = "scaled") -> pd.DataFrame:
    """Div-DQN minus each baseline, per cell: difference, 95% bootstrap CI, permutation p, and
    whether the Div-DQN cell was active (only active cells test the method)."""
    values = seed_values(runs, reading)
    active = cell_active(runs, reading)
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
                         "p_one_sided": permutation_test(div, other),
                         "div_active": active.get((reward, size, method))})
    return pd.DataFrame(rows)


def claim_strata(runs: list[Run], base: str, reading: str, reward: str,
                 stat: Callable[[Run], float]) -> list[tuple[np.ndarray, np.ndarray]]:
    """(Div-DQN, baseline) per-seed values of ``stat`` for each size of the ``reward`` grids
    whose Div-DQN cell was shown active (a cell without diagnostics is left out)."""
    cells = gridworld_cells(runs, reading)
    active = cell_active(runs, reading)
    return [(np.array([stat(r) for r in cells[(reward, s, "div-dqn")]]),
             np.array([stat(r) for r in cells[(reward, s, base)]]))
            for s in sorted({k[1] for k in cells if k[0] == reward})
            if (reward, s, "div-dqn") in cells and (reward, s, base) in cells
            and active.get((reward, s, "div-dqn")) is True]


def sparse_strata(runs: list[Run], baseline: str, reading: str = "scaled", reward: str = "sparse"
                  ) -> list[tuple[np.ndarray, np.ndarray]]:
    """:func:`claim_strata` of each seed's last-ten-episode average (Table 1's statistic)."""
    return claim_strata(runs, baseline, reading, reward,
                        lambda r: last_episodes_mean(r.progress["return"].to_numpy()))


def stratified_permutation_p(strata: list[tuple[np.ndarray, np.ndarray]],
                             n_perm: int = 20_000) -> float | None:
    """Labels permuted within each stratum; statistic: the sum over strata of
    mean(Div-DQN) - mean(baseline). One-sided p-value, None without strata."""
    if not strata:
        return None
    rng = np.random.default_rng(0)
    observed = sum(a.mean() - b.mean() for a, b in strata)
    total = np.zeros(n_perm)
    for a, b in strata:  # every permutation of a stratum at once: (n_perm, n_a + n_b)
        pooled = rng.permuted(np.tile(np.concatenate([a, b]), (n_perm, 1)), axis=1)
        total += pooled[:, : len(a)].mean(axis=1) - pooled[:, len(a):].mean(axis=1)
    return float(np.mean(total >= observed - 1e-12))


def claims_markdown(runs: list[Run]) -> str:
    out = ["# Table 1 verdicts and the central claim", "",
           "Verdict rules (fixed in advance): *reproduced* if |ours - paper| <= 0.1 or the "
           "paper's value is inside our 95% bootstrap CI over seeds; *partly* if not, but the "
           "paper's ordering holds (Div-DQN best in its column, or a baseline not above "
           "Div-DQN, when that Div-DQN cell is a test of the method); *not* otherwise. "
           "A Div-DQN cell whose diversity term was inactive "
           f"(activity.py) gets '{INACTIVE}' instead, one without diagnostics "
           f"'{NOT_LOGGED}', and neither enters the pooled test.", ""]
    for reading in readings(runs):
        v = verdict_frame(runs, reading)
        c = claim_frame(runs, reading)
        out += [f"## {condition_label(reading)}", "",
                "| reward | size | method | seeds | ours (95% CI) | paper | verdict |",
                "|---|---|---|---|---|---|---|"]
        for _, r in v.iterrows():
            ours = "-" if r.n_seeds == 0 else f"{r.ours:.3f} ({r.ci_lo:.3f}, {r.ci_hi:.3f})"
            out.append(f"| {r.reward} | {r['size']} | {r.method} | {r.n_seeds} | {ours} | "
                       f"{r.paper:.3f} | {r.verdict} |")
        out += ["", f"### Div-DQN minus baseline ({condition_label(reading)})", "",
                "| reward | size | baseline | Div-DQN | baseline | difference (95% CI) | "
                "one-sided permutation p | Div-DQN term |", "|---|---|---|---|---|---|---|---|"]
        for _, r in c.iterrows():
            term = {True: "active", False: "inactive"}.get(r.div_active, "no diagnostics")
            out.append(f"| {r.reward} | {r['size']} | {r.baseline} | {r.div_mean:.3f} | "
                       f"{r.baseline_mean:.3f} | {r['diff']:+.3f} ({r.ci_lo:+.3f}, "
                       f"{r.ci_hi:+.3f}) | {r.p_one_sided:.3f} | {term} |")
        out += ["", "Pooled over the sparse grids with an active Div-DQN term (stratified "
                "permutation test, one-sided):"]
        for base in ("dqn", "noisy-dqn"):
            strata = sparse_strata(runs, base, reading)
            p = stratified_permutation_p(strata)
            if p is None:
                out.append(f"- Div-DQN > {base}: no active sparse cell")
                continue
            est, lo, hi = stratified_diff_ci(strata)
            out.append(f"- Div-DQN > {base}: mean difference over {len(strata)} sparse "
                       f"size(s) {est:+.3f} (95% CI {lo:+.3f}, {hi:+.3f}), p = {p:.4f}")
        out.append("")
    return "\n".join(out) + "\n"
