"""Table 1 as two claims per cell (issue 29's protocol, REPRODUCE.md "Table 1, round 2"):
*finding* the goal (how soon each seed first reaches it, censored at the budget) and *keeping*
it (the mean return of the last ten episodes, the paper's Table 1 statistic), Div-DQN against
each baseline, each with its own interval and verdict, the evidence beside them.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from divrepro.activity import (
    INACTIVE,
    NOT_LOGGED,
    final_alpha,
    late_active_share,
    late_grad_share,
)
from divrepro.report.claims import (
    cell_active,
    gridworld_cells,
    readings,
    verdict_frame,
)
from divrepro.report.load import Run, condition_label
from divrepro.stats import (
    bootstrap_diff_ci,
    claim_verdict,
    first_success_fraction,
    last_episodes_mean,
)

BASELINES = ("dqn", "noisy-dqn")


def finding(run: Run) -> float:
    """The run's first-success fraction F in (0, 1] (1.0: never reached the goal)."""
    p = run.progress
    return first_success_fraction(p["step"].to_numpy(), p["success"].to_numpy(),
                                  run.budget_steps)


def found(run: Run) -> bool:
    """Whether the run ever reached the goal (at the budget's last step too, where F is 1)."""
    return bool((run.progress["success"] > 0).any())


def keeping(run: Run) -> float:
    """The run's mean return over its last ten episodes (Table 1's entry for one seed)."""
    return last_episodes_mean(run.progress["return"].to_numpy())


def coverage(run: Run) -> float:
    """The share of the grid's cells the run ever entered (NaN without visit counts)."""
    visits = run.visits_sparse()
    if visits is None:
        return float("nan")
    return float(len(visits["cells"]) / int(visits["size"]) ** 2)


def _median(values: list[float | None]) -> float:
    known = [v for v in values if v is not None and v == v]
    return float(np.median(known)) if known else float("nan")


def _claim(div: np.ndarray, base: np.ndarray, higher_is_better: bool, tested: str | None
           ) -> tuple[float, float, float, str]:
    """(difference of means, CI lo, CI hi, verdict) of Div-DQN minus the baseline."""
    lo, hi = bootstrap_diff_ci(div, base)
    verdict = tested or claim_verdict(lo, hi, len(div), len(base), higher_is_better)
    return float(div.mean() - base.mean()), lo, hi, verdict


def two_claims_frame(runs: list[Run], reading: str = "scaled") -> pd.DataFrame:
    """One row per (reward, size, baseline) with both claims, their intervals and verdicts,
    and the evidence that Div-DQN's term ran (active share over the exploration phase is the
    rule; over the last 10%, alpha at the end and the late gradient share are shown)."""
    cells = gridworld_cells(runs, reading)
    active = cell_active(runs, reading)
    rows = []
    for reward, size, method in sorted(cells):
        if method != "div-dqn":
            continue
        div_runs = cells[(reward, size, method)]
        state = active.get((reward, size, method))
        tested = None if state is True else INACTIVE if state is False else NOT_LOGGED
        f_div = np.array([finding(r) for r in div_runs])
        hit_div = [found(r) for r in div_runs]
        k_div = np.array([keeping(r) for r in div_runs])
        for base in BASELINES:
            base_runs = cells.get((reward, size, base))
            if not base_runs:
                continue
            f_base = np.array([finding(r) for r in base_runs])
            hit_base = [found(r) for r in base_runs]
            k_base = np.array([keeping(r) for r in base_runs])
            f = _claim(f_div, f_base, False, tested)
            k = _claim(k_div, k_base, True, tested)
            rows.append({
                "reward": reward, "size": size, "baseline": base,
                "n_div": len(div_runs), "n_baseline": len(base_runs),
                "found_div": sum(hit_div), "found_baseline": sum(hit_base),
                "finding_div": f_div.mean(), "finding_baseline": f_base.mean(),
                "finding_diff": f[0], "finding_lo": f[1], "finding_hi": f[2],
                "finding_verdict": f[3],
                "keeping_div": k_div.mean(), "keeping_baseline": k_base.mean(),
                "keeping_diff": k[0], "keeping_lo": k[1], "keeping_hi": k[2],
                "keeping_verdict": k[3],
                "coverage_div": _median([coverage(r) for r in div_runs]),
                "coverage_baseline": _median([coverage(r) for r in base_runs]),
                "div_active_share": _median([r.active_share for r in div_runs]),
                "div_late_active_share": _median([late_active_share(
                    r.progress, r.budget_steps) for r in div_runs]),
                "div_final_alpha": _median([final_alpha(r.progress) for r in div_runs]),
                "div_late_grad_share": _median([late_grad_share(
                    r.progress, r.budget_steps) for r in div_runs]),
            })
    return pd.DataFrame(rows)


def _f(x: float, digits: int = 2) -> str:
    return "-" if x != x else f"{x:.{digits}f}"


def two_claims_markdown(runs: list[Run]) -> str:
    out = ["# Table 1 as two claims: finding the goal and keeping it", "",
           "*Finding*: each seed's first-success fraction F (env step at the end of its first "
           "episode that reaches the goal / budget; 1.0 if it never does), mean over seeds, lower "
           "is sooner; 'found' counts the seeds that ever reached the goal (one first reaching it "
           "at the budget's last step has F = 1 and is found). *Keeping*: each seed's mean return "
           "over its last ten episodes (the paper's Table 1 statistic). Each is Div-DQN minus the "
           "baseline with a 95% bootstrap CI: *supported* when the CI is on Div-DQN's side of 0, "
           "*contradicted* when on the baseline's, *undecided* otherwise or with fewer than 5 "
           "seeds a side (REPRODUCE.md, 'Table 1, round 2'). Beside them: the median share of the "
           "grid each method visited, and Div-DQN's median active share over the exploration phase "
           "(the rule) and the last 10% of training, its alpha at the end and its gradient "
           "share over the last 10%.", ""]
    for reading in readings(runs):
        df = two_claims_frame(runs, reading)
        if df.empty:
            continue
        out += [f"## {condition_label(reading)}", "",
                "| reward | size | baseline | seeds | found (Div / base) | F (Div / base) | "
                "F diff (95% CI) | finding | last ten (Div / base) | diff (95% CI) | keeping | "
                "coverage (Div / base) | active share (explore / last 10%) | final alpha | "
                "late grad share |", "|" + "---|" * 15]
        for _, r in df.iterrows():
            out.append(
                f"| {r.reward} | {r['size']} | {r.baseline} | {r.n_div} / {r.n_baseline} | "
                f"{r.found_div} / {r.found_baseline} | {_f(r.finding_div)} / "
                f"{_f(r.finding_baseline)} | {r.finding_diff:+.2f} ({r.finding_lo:+.2f}, "
                f"{r.finding_hi:+.2f}) | {r.finding_verdict} | {_f(r.keeping_div, 3)} / "
                f"{_f(r.keeping_baseline, 3)} | {r.keeping_diff:+.3f} ({r.keeping_lo:+.3f}, "
                f"{r.keeping_hi:+.3f}) | {r.keeping_verdict} | {_f(r.coverage_div)} / "
                f"{_f(r.coverage_baseline)} | {_f(r.div_active_share)} / "
                f"{_f(r.div_late_active_share)} | {_f(r.div_final_alpha, 3)} | "
                f"{_f(r.div_late_grad_share, 3)} |")
        matched, cells = dqn_matches(verdict_frame(runs, reading))
        out += ["", f"DQN against the paper's Table 1 ({condition_label(reading)}): "
                f"{matched} of {cells} cells within 0.1 of "
                "the paper's value or with it inside our 95% CI (which time-out convention the "
                "paper's DQN numbers match).", ""]
    return "\n".join(out + conventions_side_by_side(runs)) + "\n"


def conventions_side_by_side(runs: list[Run]) -> list[str]:
    """Markdown lines: round 2's two time-out conventions cell by cell, each method's mean
    last-ten return (with the seeds that found the goal) beside the paper's value, and per
    convention how many DQN cells match the paper's; no lines unless both conventions ran."""
    conditions = [r for r in readings(runs) if r.endswith("round2")]
    if len(conditions) < 2:
        return []
    frames = {c: verdict_frame(runs, c).set_index(["reward", "size", "method"])
              for c in conditions}
    hits = {c: {(r, s, m): sum(found(run) for run in rs)
                for (r, s, m), rs in gridworld_cells(runs, c).items()} for c in conditions}
    out = ["## The time-out conventions side by side (round 2)", "",
           "Each method's mean last-ten return over its seeds (seeds that ever found the goal / "
           "seeds) under each convention, and the paper's Table 1 value. A DQN entry marked * "
           "matches the paper's (within 0.1 or inside our 95% CI).", "",
           "| reward | size | method | " + " | ".join(condition_label(c) for c in conditions)
           + " | paper |", "|" + "---|" * (4 + len(conditions))]
    first = frames[conditions[0]]
    for key in first.index:
        cells = []
        for c in conditions:
            row = frames[c].loc[key]
            mark = " *" if key[2] == "dqn" and row["verdict"] == "reproduced" else ""
            cells.append("-" if row["n_seeds"] == 0 else
                         f"{row['ours']:.2f}{mark} ({hits[c].get(key, 0)} / {row['n_seeds']})")
        out.append(f"| {key[0]} | {key[1]} | {key[2]} | " + " | ".join(cells)
                   + f" | {first.loc[key]['paper']:.3f} |")
    out.append("")
    for c in conditions:
        matched, cells = dqn_matches(frames[c].reset_index())
        out.append(f"- {condition_label(c)}: the paper's DQN matched in {matched} of {cells} "
                   "cells.")
    return out + [""]


def dqn_matches(verdicts: pd.DataFrame) -> tuple[int, int]:
    """(DQN cells whose verdict is 'reproduced', DQN cells with runs) of a verdict_frame."""
    dqn = verdicts[(verdicts["method"] == "dqn") & (verdicts["n_seeds"] > 0)]
    return int((dqn["verdict"] == "reproduced").sum()), len(dqn)
