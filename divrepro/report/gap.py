"""The baseline-gap table (sections/gridworld_gap.py): DQN on sparse 50x50 under each variant."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from divrepro.report.load import Run, find_runs
from divrepro.runs import atomic_write_text
from divrepro.sections.gridworld_gap import STUDY, VARIANTS
from divrepro.stats import bootstrap_ci, last_episodes_mean


def first_success_step(run: Run) -> float:
    """The step of the run's first episode that reached the goal; NaN if none did."""
    hit = run.progress.loc[run.progress["success"] == 1, "step"]
    return float(hit.iloc[0]) if len(hit) else np.nan


def gap_frame(runs: list[Run]) -> pd.DataFrame:
    """One row per variant (in VARIANTS' order): seeds, the mean of the seeds' last-ten
    success with a 95% bootstrap interval, the seeds that ever reached the goal, and the
    median step of their first success."""
    by_variant: dict[str, list[Run]] = {}
    for run in runs:
        study = run.spec.get("study") or {}
        if study.get("name") == STUDY:
            by_variant.setdefault(study["variant"], []).append(run)
    rows = []
    for name, (change, _) in VARIANTS.items():
        group = sorted(by_variant.get(name, []), key=lambda r: r.seed)
        if not group:
            continue
        last10 = np.array([last_episodes_mean(r.progress["success"].to_numpy())
                           for r in group])
        first = np.array([first_success_step(r) for r in group])
        lo, hi = bootstrap_ci(last10)
        rows.append({"variant": name, "change": change, "n_seeds": len(group),
                     "seeds": f"{group[0].seed}-{group[-1].seed}",
                     "steps": int(group[0].result["steps"]),
                     "success_mean": last10.mean(), "ci_lo": lo, "ci_hi": hi,
                     "seeds_found_goal": int(np.isfinite(first).sum()),
                     "first_success_median": float(np.nanmedian(first))
                     if np.isfinite(first).any() else np.nan})
    return pd.DataFrame(rows)


def gap_markdown(df: pd.DataFrame) -> str:
    lines = ["| variant | what changes | seeds | last-ten success (95% CI) | seeds that found "
             "the goal | median step of first success |", "| --- | --- | --- | --- | --- | --- |"]
    for _, r in df.iterrows():
        first = "-" if np.isnan(r["first_success_median"]) else f"{r['first_success_median']:,.0f}"
        lines.append(f"| {r['variant']} | {r['change']} | {r['seeds']} | {r['success_mean']:.2f} "
                     f"({r['ci_lo']:.2f}, {r['ci_hi']:.2f}) | {r['seeds_found_goal']} of "
                     f"{r['n_seeds']} | {first} |")
    return "\n".join(lines) + "\n"


def write_gap(runs_dir: Path, out: Path) -> list[Path]:
    """tables/baseline_gap.{csv,md} from the study's runs under ``runs_dir``."""
    return write_gap_table(find_runs(runs_dir, tuning=True), out)[0]


def write_gap_table(runs: list[Run], out: Path) -> tuple[list[Path], str]:
    """tables/baseline_gap.{csv,md} from the study's runs among ``runs``, and the table's
    Markdown (no study runs: no files, "")."""
    df = gap_frame(runs)
    if df.empty:
        return [], ""
    tables = Path(out) / "tables"
    tables.mkdir(parents=True, exist_ok=True)
    budget = f"{int(df['steps'].iloc[0]):,} steps per seed" if len(df) else ""
    header = (f"# The baseline gap: DQN on sparse 50x50 ({budget}, DQN with its tuned "
              "preset)\n\n")
    csv, md = tables / "baseline_gap.csv", tables / "baseline_gap.md"
    atomic_write_text(csv, df.to_csv(index=False, float_format="%.4g"))
    table = gap_markdown(df)
    atomic_write_text(md, header + table)
    return [csv, md], table
