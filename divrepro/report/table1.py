"""Table 1 (gridworld): ours beside the paper's, as csv, markdown and LaTeX."""

from __future__ import annotations

import numpy as np
import pandas as pd

from divrepro.activity import CELL_ACTIVE_MIN, INACTIVE, NOT_LOGGED, cell_activity
from divrepro.paper import GRIDWORLD_SIZES, METHOD_LABELS, TABLE1, TABLE1_METHODS
from divrepro.report.load import Run, condition_label, condition_order
from divrepro.stats import last_episodes_mean, mean_sd

REWARD_ORDER = ("deceptive", "sparse")


def table1_frame(runs: list[Run]) -> pd.DataFrame:
    """One row per (reading, reward, size, method) cell: seeds, mean/sd/min/max of last-ten
    averages, and for a Div method the median active share of its seeds and whether the cell
    is active (activity.py).

    Cells of the paper's table with no runs are kept (under each reading that has runs, or
    ``scaled``), with NaN values and n_seeds 0.
    """
    values: dict[tuple[str, str, int, str], list[float]] = {}
    shares: dict[tuple[str, str, int, str], list[float | None]] = {}
    for run in runs:
        if run.section != "gridworld":
            continue
        key = (run.reading, run.spec["env"]["reward"], int(run.spec["env"]["size"]), run.method)
        ret = run.progress["return"].to_numpy()
        if len(ret):
            values.setdefault(key, []).append(last_episodes_mean(ret))
            shares.setdefault(key, []).append(run.active_share)
    readings = sorted({k[0] for k in values}, key=condition_order) or ["scaled"]
    keys = set(values) | {(r, *k) for r in readings for k in TABLE1}
    sizes = sorted({k[2] for k in keys} | set(GRIDWORLD_SIZES))
    methods = list(TABLE1_METHODS) + sorted({k[3] for k in keys} - set(TABLE1_METHODS))
    rows = []
    for reading in readings:
        for reward in REWARD_ORDER:
            for size in sizes:
                for method in methods:
                    key = (reading, reward, size, method)
                    if key not in keys:
                        continue
                    v = np.array(values.get(key, []))
                    mean, sd = mean_sd(v)
                    share, active = cell_activity(shares.get(key, []))
                    rows.append({
                        "reading": reading, "reward": reward, "size": size, "method": method,
                        "n_seeds": len(v),
                        "mean": mean, "sd": sd,
                        "min": v.min() if len(v) else np.nan,
                        "max": v.max() if len(v) else np.nan,
                        "paper": TABLE1.get((reward, size, method), np.nan),
                        "active_share": np.nan if share is None else share,
                        "active": active,
                    })
    return pd.DataFrame(rows)


def _cell(row: pd.Series) -> str:
    if row["n_seeds"] == 0:
        ours = "-"
    elif np.isnan(row["sd"]):
        ours = f"{row['mean']:.3f} (n=1)"
    else:
        ours = f"{row['mean']:.3f} ± {row['sd']:.3f} (n={row['n_seeds']})"
    paper = "-" if np.isnan(row["paper"]) else f"{row['paper']:.3f}"
    if row["active"] is False:
        ours += f" ({INACTIVE}; active share {row['active_share']:.2f})"
    elif row["active"] is True:
        ours += f" (active share {row['active_share']:.2f})"
    elif row["n_seeds"] and str(row["method"]).startswith("div-"):  # runs, some unlogged
        ours += f" ({NOT_LOGGED})"
    return f"{ours} [paper {paper}]"


def table1_markdown(df: pd.DataFrame) -> str:
    out = ["# Table 1: average return over the last ten episodes", "",
           "Ours: mean ± sd (the sample sd, ddof 1) over seeds of each seed's last-ten-episode "
           "average (n = seeds); the paper's value in brackets. '-' = no runs. A Div cell shows "
           "the median active share of its seeds (the share of exploration-phase updates in "
           f"which the diversity term was active, activity.py); below {CELL_ACTIVE_MIN} it is "
           f"marked '{INACTIVE}'; one whose runs (all or some) logged no diagnostics "
           f"'{NOT_LOGGED}'.",
           ""]
    for reading, reward in ((r, w) for r in df["reading"].unique() for w in REWARD_ORDER):
        part = df[(df.reward == reward) & (df.reading == reading)]
        if part.empty:
            continue
        sizes = sorted(part["size"].unique())
        out += [f"## {reward.capitalize()} reward, {condition_label(reading)}", "",
                "| method | " + " | ".join(f"{s}x{s}" for s in sizes) + " |",
                "|---" * (len(sizes) + 1) + "|"]
        for method in part["method"].unique():
            cells = []
            for s in sizes:
                r = part[(part["size"] == s) & (part.method == method)]
                cells.append(_cell(r.iloc[0]) if len(r) else "-")
            out.append(f"| {METHOD_LABELS.get(method, method)} | " + " | ".join(cells) + " |")
        out.append("")
    return "\n".join(out)


def table1_latex(df: pd.DataFrame) -> str:
    lines = ["% Table 1 reproduction: ours (mean $\\pm$ sd over seeds) / paper", ""]
    for reading, reward in ((r, w) for r in df["reading"].unique() for w in REWARD_ORDER):
        part = df[(df.reward == reward) & (df.reading == reading)]
        if part.empty:
            continue
        sizes = sorted(part["size"].unique())
        lines += [f"% {condition_label(reading)}",
                  "\\begin{tabular}{l" + "c" * len(sizes) + "}", "\\toprule",
                  f"\\multicolumn{{{len(sizes) + 1}}}{{c}}{{{reward.capitalize()} Reward}} \\\\",
                  "\\midrule",
                  " & " + " & ".join(f"${s}\\times{s}$" for s in sizes) + " \\\\", "\\midrule"]
        for method in part["method"].unique():
            cells = []
            for s in sizes:
                r = part[(part["size"] == s) & (part.method == method)]
                if not len(r) or r.iloc[0]["n_seeds"] == 0:
                    cells.append("-")
                    continue
                row = r.iloc[0]
                sd = "" if np.isnan(row["sd"]) else f" $\\pm$ {row['sd']:.3f}"
                paper = "-" if np.isnan(row["paper"]) else f"{row['paper']:.3f}"
                cells.append(f"{row['mean']:.3f}{sd} / {paper}")
            lines.append(f"{METHOD_LABELS.get(method, method)} & " + " & ".join(cells) + " \\\\")
        lines += ["\\bottomrule", "\\end{tabular}", ""]
    return "\n".join(lines)
