"""Per-seed rows of REPRODUCE.md's "Freeway at 1M agent steps" tables, from exported runs.

    python scripts/freeway_rows.py results/freeway-1m

For each run: first point (the step of the first episode scoring), episodes scoring, mean
return over training, max, last-10 return, active share (divrepro.activity's rule), and the
diversity evidence over the logged windows of the first 30% of the run: the mean share of
updates at alpha's floor and cap, the median gradient share and D, and the mean share of KLs
clipped at c in that phase and after it.
"""

from __future__ import annotations

import sys

import numpy as np
import pandas as pd

from divrepro.activity import PHASE, logged_windows
from divrepro.report.load import Run, find_runs
from divrepro.report.scores import first_reward_step


def row(run: Run) -> dict[str, object]:
    progress, result = run.progress, run.result
    first = first_reward_step(run)
    out: dict[str, object] = {
        "method": run.method, "seed": run.seed,
        "precision": run.spec["agent"].get("precision", "fp32"),
        "first_point": None if np.isnan(first) else int(first),
        "scoring": f"{int((progress['return'] > 0).sum())}/{len(progress)}",
        "mean_return": round(float(progress["return"].mean()), 2),
        "max": float(progress["return"].max()), "last10": result["last10_return"],
        "steps_per_s": result["steps_per_s"],
        "wall_min": round(result["wall_time_s"] / 60, 1),
    }
    windows = logged_windows(progress)
    if run.active_share is None or windows is None:
        return out
    end = PHASE * int(result["steps"])
    early, late = windows[windows["step"] <= end], windows[windows["step"] > end]
    out.update({
        "active_share": round(run.active_share, 2),
        "cap_share": round(run.cap_share or 0.0, 2),
        "floor_share_mean": round(float(early["alpha_floor_share"].mean()), 2),
        "grad_share_median": round(float(early["grad_share"].median()), 3),
        "distance_median": round(float(early["distance_mean"].median()), 3),
        "clipped_early": round(float(early["clipped_share"].mean()), 2),
        "clipped_late": round(float(late["clipped_share"].mean()), 2),
        "alpha_median_early": round(float(early["alpha"].median()), 3),
    })
    return out


def main(root: str) -> None:
    runs = [r for r in find_runs(root) if r.section == "atari"]
    print(pd.DataFrame([row(r) for r in runs]).to_string(index=False))


if __name__ == "__main__":
    main(sys.argv[1])
