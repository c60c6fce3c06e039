"""Table 1 round 2's tuning choice (REPRODUCE.md, "Table 1, round 2"): one preset per method
and time-out convention, chosen over the tuning cells of every size together.

Per setting, over all its tuning runs (3 sizes x 3 seeds): the mean *keeping* score
(last-ten success), the share of runs that *found* the goal, their mean censored
first-success fraction, and the median active share of the diversity term. The choice: the
highest keeping score (to 3 decimals), among the settings with every run finished in every
cell, for a diversity method among active settings only (or the most active if none is); ties
to the higher found share, then the lower first-success fraction, then the directory name
that sorts first.

MuJoCo round 2 (REPRODUCE.md, "MuJoCo, round 2") chooses by the same rule over its two sparse
tasks, with one more step for a diversity method: among its active settings, those that carry
no flag first (``flagged``: one of the setting's tuning cells, a task's 3 seeds, has an actor
saturated or alpha pinned at its cap by activity.cell_flags).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from divrepro.activity import cell_activity, cell_flags, saturated_share
from divrepro.core.knobs import KNOBS
from divrepro.report.load import load_run
from divrepro.report.sensitivity import tuned_members
from divrepro.report.two_claims import finding


def pooled_frame(method_dirs: list[Path], flags: bool = False) -> pd.DataFrame:
    """One row per setting over every finished run under the ``<cell>/<method>/`` tuning
    directories given (one per cell): its knobs, ``runs``, ``cells``, ``keeping`` (mean
    last-ten success), ``per_seed`` (each run's, cells by size, " / " between them),
    ``found_share``, ``finding`` (mean first-success fraction), ``active_share`` (median over
    the runs), ``active``, and with ``flags`` (MuJoCo) ``flagged`` (activity.cell_flags on
    some cell's runs)."""
    rows: dict[str, dict[str, Any]] = {}
    for method_dir in method_dirs:
        for point, _seed, path in tuned_members(Path(method_dir)):
            if not (path / "result.json").exists():
                continue
            run = load_run(path)
            row = rows.setdefault(json.dumps(point, sort_keys=True),
                                  {"point": point, "keep": [], "find": [], "share": [],
                                   "cells": set(), "name": path.parent.name})
            row["keep"].append(float(run.result["last10_success"]))
            row.setdefault("per_cell", {}).setdefault(Path(method_dir).parent.name, []).append(
                float(run.result["last10_success"]))
            row["find"].append(finding(run))
            row.setdefault("found", []).append(bool((run.progress["success"] > 0).any()))
            row["share"].append(run.active_share)
            row["cells"].add(Path(method_dir).parent.name)
            if flags:
                shares = row.setdefault("flag_shares", {}).setdefault(
                    Path(method_dir).parent.name, ([], []))
                shares[0].append(saturated_share(run.progress, run.budget_steps))
                shares[1].append(run.cap_share)
    out = []
    for row in rows.values():
        median, active = cell_activity(row["share"])
        find = np.array(row["find"])
        per_cell = " / ".join(" ".join(f"{v:g}" for v in row["per_cell"][c])
                              for c in sorted(row["per_cell"], key=_cell_order))
        # the setting's directory name (the tie rule's last key)
        flagged = {"flagged": any(cell_flags(sat, cap)
                                  for sat, cap in row["flag_shares"].values())} if flags else {}
        out.append({**row["point"], "setting": row["name"],
                    "per_seed": per_cell,
                    "runs": len(row["keep"]), "cells": len(row["cells"]),
                    "keeping": float(np.mean(row["keep"])),
                    "found_share": float(np.mean(row["found"])), "finding": float(find.mean()),
                    "active_share": median, "active": active, **flagged})
    return pd.DataFrame(out)


def _cell_order(cell: str) -> tuple[int, str]:
    """Cells by size (sparse-50 before sparse-100), then name."""
    name, _, size = cell.rpartition("-")
    return (int(size), name) if size.isdigit() else (0, cell)


def choose_pooled(df: pd.DataFrame, diversity: bool) -> tuple[dict[str, Any], bool]:
    """The protocol's choice from :func:`pooled_frame`'s rows: (the setting's knobs, whether
    it was active)."""
    if df.empty:
        raise ValueError("no finished tuning run to choose from")
    # only settings with every run finished in every cell (a half-done grid chooses nothing
    # from its unfinished corner)
    rows = df[(df["runs"] == df["runs"].max()) & (df["cells"] == df["cells"].max())]
    if diversity and (rows["active"] == True).any():  # noqa: E712 (a column of objects)
        rows = rows[rows["active"] == True]  # noqa: E712
        if "flagged" in rows and (~rows["flagged"]).any():  # unflagged beats flagged
            rows = rows[~rows["flagged"]]
    elif diversity:
        if rows["active_share"].isna().all():
            raise ValueError("no tuning run of a diversity method logged its diagnostics")
        rows = rows[rows["active_share"] == rows["active_share"].max()]
    order = rows.assign(_keep=-rows["keeping"].round(3), _found=-rows["found_share"])
    best = order.sort_values(["_keep", "_found", "finding", "setting"], kind="stable").iloc[0]
    knobs = {k: best[k].item() if hasattr(best[k], "item") else best[k]
             for k in df.columns if k in KNOBS and pd.notna(best[k])}
    return knobs, bool(best["active"]) if diversity else True


def pooled_markdown(df: pd.DataFrame, title: str, chosen: dict[str, Any]) -> str:
    """The table of one method's settings, best first, the chosen one in bold (with a flags
    column where :func:`pooled_frame` computed them)."""
    flags = "flagged" in df.columns
    lines = [f"### {title}", "",
             "| setting | runs (cells) | keeping: last-ten success | per seed, by cell | "
             "found the goal | first-success fraction | active share |"
             + (" flagged |" if flags else ""),
             "|---|---|---|---|---|---|---|" + ("---|" if flags else "")]
    for _, r in df.sort_values(["keeping", "found_share"], ascending=False).iterrows():
        knobs = {k: r[k] for k in r.index if k in KNOBS and pd.notna(r[k])}
        mark = "**" if knobs == chosen else ""
        share = r["active_share"]
        share = "-" if share is None or share != share else f"{share:.2f}"
        lines.append(f"| {mark}{r['setting']}{mark} | {r['runs']} ({r['cells']}) | "
                     f"{r['keeping']:.3f} | {r['per_seed']} | {r['found_share']:.2f} | "
                     f"{r['finding']:.2f} | {share} |"
                     + ((" yes |" if r["flagged"] else " no |") if flags else ""))
    return "\n".join(lines) + "\n"
