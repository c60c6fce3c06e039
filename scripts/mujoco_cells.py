"""Per-cell rows of a MuJoCo results directory, for REPRODUCE.md's tables: each (task,
method) cell's seeds, final scores and the evidence that the term ran as intended.

    python scripts/mujoco_cells.py results/mujoco-r2 [--steps 1000000]

Per cell, medians over seeds of each seed's exploration-phase (first 30%) or last-10% mean:
the active share (activity.py's rule), the gradient share, alpha at its floor and at its cap,
the clipped share, the saturated share; and per seed the last-ten return (or success), the
seeds that found a sparse reward, alpha at the end, and the half-cheetah's back / humanoid's
episode length where logged."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from divrepro.activity import (
    active_share,
    cap_share,
    final_alpha,
    late_grad_share,
    saturated_share,
)
from divrepro.report.load import find_runs
from divrepro.report.scores import ends_on_back, first_reward_step, last_ten_mean


def _window_mean(p: pd.DataFrame, col: str, steps: int, first: bool) -> float:
    """Mean of ``col`` over the episodes of the first or the last 100K steps."""
    keep = p["step"] <= 100_000 if first else p["step"] > steps - 100_000
    return float(pd.to_numeric(p.loc[keep, col], errors="coerce").mean())


def _windows(p: list[pd.DataFrame], col: str, steps: int, digits: int) -> str:
    """"first / last": the mean over seeds of each seed's first- and last-100K means."""
    return " / ".join(f"{np.nanmean([_window_mean(x, col, steps, w) for x in p]):.{digits}f}"
                      for w in (True, False))


def _phase_mean(p: pd.DataFrame, col: str, steps: int, late: bool = False) -> float:
    if col not in p:
        return np.nan
    keep = p["step"] > 0.9 * steps if late else p["step"] <= 0.3 * steps
    return float(pd.to_numeric(p.loc[keep, col], errors="coerce").mean())


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("runs_dir", type=Path)
    ap.add_argument("--steps", type=int, default=None, help="only runs of this budget")
    args = ap.parse_args()
    cells: dict[tuple[str, int, str], list] = {}
    for r in find_runs(args.runs_dir):
        steps = int(r.result.get("steps", 0))
        if r.section == "mujoco" and (args.steps is None or steps == args.steps):
            cells.setdefault((r.spec["env"]["task"], steps, r.method), []).append(r)
    for (task, steps, method), runs in sorted(cells.items()):
        runs.sort(key=lambda r: r.seed)
        med = lambda xs: np.nanmedian([np.nan if x is None else x for x in xs])  # noqa: E731
        sparse = task.startswith("Sparse")
        score = [r.result["last10_success" if sparse else "last10_return"] for r in runs]
        line = [f"{task} {steps:,} {method}: {len(runs)} seeds",
                "last-ten " + ("success" if sparse else "return") + " "
                + " ".join(f"{v:.2f}" if sparse else f"{v:.0f}" for v in score)
                + f" (mean {np.mean(score):.3g})"]
        if sparse:
            first = [first_reward_step(r) for r in runs]
            line.append(f"found {sum(f == f for f in first)} of {len(runs)}, median first "
                        f"{np.nanmedian(first) if any(f == f for f in first) else np.nan:.0f}")
        p = [r.progress for r in runs]
        if not sparse:
            line.append("return first / last 100K " + _windows(p, "return", steps, 0))
        line.append(f"saturated {med([saturated_share(x, steps) for x in p]):.2f} / "
                    f"{med([_phase_mean(x, 'saturated_share', steps, True) for x in p]):.2f}")
        if "div" in method:
            line += [f"active {med([active_share(x, steps) for x in p]):.2f}",
                     f"grad {med([_phase_mean(x, 'grad_share', steps) for x in p]):.2f} / "
                     f"{med([late_grad_share(x, steps) for x in p]):.2f}",
                     f"floor {med([_phase_mean(x, 'alpha_floor_share', steps) for x in p]):.2f}",
                     f"cap {med([cap_share(x, steps) for x in p]):.2f}",
                     f"clipped {med([_phase_mean(x, 'clipped_share', steps) for x in p]):.2f}",
                     f"D {med([_phase_mean(x, 'distance_mean', steps) for x in p]):.2f}",
                     "alpha end " + " ".join(f"{final_alpha(x):.3g}" for x in p)]
        backs = [ends_on_back(r) for r in runs]
        if any(b is not None for b in backs):
            line.append(f"on back {int(np.nansum([b or 0 for b in backs]))} of "
                        f"{sum(b is not None for b in backs)}")
        if task == "Humanoid":
            line.append(f"length {med([last_ten_mean(r, 'length') for r in runs]):.0f}, height "
                        f"{med([last_ten_mean(r, 'torso_height') for r in runs]):.2f}, lean "
                        f"{med([last_ten_mean(r, 'torso_lean') for r in runs]):.2f}")
            line.append("first / last 100K: " + ", ".join(
                f"{col} {_windows(p, col, steps, d)}"
                for col, d in (("length", 0), ("torso_height", 2), ("torso_lean", 2))))
        # one wall time per process: a cell split across the cores has one per half
        walls = dict.fromkeys(f"{r.result.get('wall_time_s', 0):.0f}" for r in runs)
        line.append("wall " + " / ".join(walls) + " s")
        print("; ".join(line))


if __name__ == "__main__":
    main()
