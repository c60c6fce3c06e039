"""What ``divrepro tune`` writes beside its runs: a sensitivity table and figure.

One row per grid point: its knobs, the seeds finished, the mean and each seed's last-ten
success (the gridworld's score; last-ten return where there is none) and the median active
share of the diversity term (activity.py). The figure plots both against each knob.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from divrepro.activity import cell_activity  # noqa: E402
from divrepro.core.knobs import KNOBS, canonical_point  # noqa: E402
from divrepro.report.load import load_run  # noqa: E402


def member_score(path: Path) -> tuple[float | None, float | None]:
    """(last-ten score, active share) of one finished member run, (None, None) if unfinished."""
    if not (path / "result.json").exists():
        return None, None
    run = load_run(path)
    score = run.result.get("last10_success")
    if score is None:
        score = run.result.get("last10_return")
    return score, run.active_share


def tuned_members(method_dir: Path) -> list[tuple[dict[str, Any], int, Path]]:
    """Every member run under ``<runs-dir>/tune/<section>/<cell>/<method>/``, from all the
    ``divrepro tune`` calls that wrote there: (setting, seed, path); a setting's knobs by
    their field names, whatever name (alias) the run was tuned under. One setting and seed
    tuned under both spellings (``c=0.01`` and ``clip_c=0.01``) is one member: the first
    directory in sorted order."""
    out, seen = [], set()
    for cfg in sorted(Path(method_dir).glob("*/seed-*/config.json"),
                      key=lambda p: (p.parent.parent.name, int(p.parent.name[5:]))):
        run = json.loads(cfg.read_text())["run"]
        point = canonical_point(run["tune"]["setting"])
        key = (json.dumps(point, sort_keys=True), int(run["seed"]))
        if key not in seen:
            seen.add(key)
            out.append((point, int(run["seed"]), cfg.parent))
    return out


def sensitivity_frame(members: list[tuple[dict[str, Any], int, Path]]) -> pd.DataFrame:
    """One row per setting (in the order first seen) from (setting, seed, path) triples."""
    rows: dict[str, dict[str, Any]] = {}
    for point, _seed, path in members:
        key = json.dumps(point, sort_keys=True)
        row = rows.setdefault(key, {**point, "scores": [], "shares": []})
        score, share = member_score(path)
        if score is not None:
            row["scores"].append(score)
            row["shares"].append(share)
    out = []
    for row in rows.values():
        scores, shares = row.pop("scores"), row.pop("shares")
        median_share, active = cell_activity(shares)
        out.append({**row, "seeds": len(scores),
                    "score_mean": float(np.mean(scores)) if scores else None,
                    "score_per_seed": " ".join(f"{s:g}" for s in scores),
                    "active_share": median_share,
                    "active": active})
    return pd.DataFrame(out)


def choose_setting(df: pd.DataFrame, diversity: bool) -> tuple[dict[str, Any], bool]:
    """The tuning protocol's choice (REPRODUCE.md): the highest mean score; for a diversity
    method only among active settings when any is active. Ties: the first row (directory
    names in sorted order). Returns (the setting's knobs, whether it was active)."""
    rows = df[df["score_mean"].notna()]
    if rows.empty:
        raise ValueError("no finished tuning run to choose from")
    if diversity and (rows["active"] == True).any():  # noqa: E712 (a column of objects)
        rows = rows[rows["active"] == True]  # noqa: E712
    elif diversity:
        rows = rows[rows["active_share"] == rows["active_share"].max()]
    best = rows.iloc[int(np.argmax(rows["score_mean"].to_numpy()))]
    knobs = {k: best[k].item() if hasattr(best[k], "item") else best[k]  # plain Python values
             for k in df.columns if k in KNOBS and pd.notna(best[k])}
    return knobs, bool(best["active"]) if diversity else True


def write_sensitivity(df: pd.DataFrame, knobs: list[str], out_dir: Path, title: str
                      ) -> list[Path]:
    """``sensitivity.csv`` and ``sensitivity.png`` (one panel per knob) in ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    csv = out_dir / "sensitivity.csv"
    df.to_csv(csv, index=False)
    if not knobs:
        return [csv]
    fig, axes = plt.subplots(1, len(knobs), figsize=(4.2 * len(knobs), 3.4), squeeze=False)
    for ax, knob in zip(axes[0], knobs):
        values = sorted(df[knob].dropna().unique(), key=str)
        x = np.arange(len(values))
        for col, marker, label in (("score_mean", "o", "last-10 score"),
                                   ("active_share", "s", "active share")):
            if df[col].isna().all():
                continue
            part = df[df[knob].notna()]
            pos = [x[values.index(v)] for v in part[knob]]
            ax.scatter(pos, part[col], marker=marker, label=label, alpha=0.7)
        ax.set_xticks(x, [f"{v:g}" if isinstance(v, float) else str(v) for v in values])
        ax.set_xlabel(knob)
        ax.set_ylim(-0.05, 1.05)
        ax.legend(fontsize=7)
    fig.suptitle(f"{title}: each point is one setting (mean over its seeds)", fontsize=9)
    fig.tight_layout()
    png = out_dir / "sensitivity.png"
    fig.savefig(png, dpi=100)
    plt.close(fig)
    return [csv, png]
