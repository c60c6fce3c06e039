"""Per-seed rows of REPRODUCE.md's "Freeway at 1M agent steps" tables, from exported runs.

    python scripts/freeway_rows.py results/freeway-1m

For each run: first point (the step of the first episode scoring), episodes scoring, mean
return over training, max, last-10 return, active share (divrepro.activity's rule), and the
diversity evidence over the logged windows of the first 30% of the run: the mean share of
updates at alpha's floor and cap, the median gradient share and D, and the mean share of KLs
clipped at c in that phase and after it.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pandas as pd

from divrepro.activity import PHASE, active_share, cap_share


def row(run: Path) -> dict[str, object]:
    progress = pd.read_csv(run / "progress.csv.gz")
    result = json.loads((run / "result.json").read_text())
    config = json.loads((run / "config.json").read_text())
    total = int(result["steps"])
    scoring = progress[progress["return"] > 0]
    out: dict[str, object] = {
        "method": run.parent.name, "seed": run.name.removeprefix("seed-"),
        "precision": config["run"]["agent"].get("precision", "fp32"),
        "first_point": int(scoring["step"].iloc[0]) if len(scoring) else None,
        "scoring": f"{len(scoring)}/{len(progress)}",
        "mean_return": round(float(progress["return"].mean()), 2),
        "max": float(progress["return"].max()), "last10": result["last10_return"],
        "steps_per_s": result["steps_per_s"],
        "wall_min": round(result["wall_time_s"] / 60, 1),
    }
    share = active_share(progress, total)
    if share is None:
        return out
    windows = progress[pd.to_numeric(progress["updates"], errors="coerce").fillna(0) > 0]
    early = windows[windows["step"] <= PHASE * total]
    late = windows[windows["step"] > PHASE * total]
    out.update({
        "active_share": round(share, 2),
        "cap_share": round(cap_share(progress, total) or 0.0, 2),
        "floor_share_mean": round(float(early["alpha_floor_share"].mean()), 2),
        "grad_share_median": round(float(early["grad_share"].median()), 3),
        "distance_median": round(float(early["distance_mean"].median()), 3),
        "clipped_early": round(float(early["clipped_share"].mean()), 2),
        "clipped_late": round(float(late["clipped_share"].mean()), 2),
        "alpha_median_early": round(float(early["alpha"].median()), 3),
    })
    return out


def main(root: str) -> None:
    runs = sorted(p.parent for p in Path(root).glob("atari/*/*/seed-*/result.json"))
    print(pd.DataFrame([row(r) for r in runs]).to_string(index=False))


if __name__ == "__main__":
    main(sys.argv[1])
