"""``divrepro export``: a compact copy of finished runs, small enough to commit.

Keeps config.json and result.json, gzips progress.csv and stores visits as compressed sparse npz
(the cells visited and their counts);
``divrepro report`` reads either form.
"""

from __future__ import annotations

import gzip
import shutil
from pathlib import Path

from divrepro.report.load import find_runs
from divrepro.runs import atomic_save_npz, atomic_write_bytes


def export_runs(runs_dir: Path, out: Path) -> int:
    """Copy every finished run below ``runs_dir`` (tuning runs and their sensitivity tables
    and figures, and `divrepro tune choose`'s pooled tables, included) to the same relative
    path below ``out``."""
    runs = find_runs(runs_dir, tuning=True)
    tables = [p for pattern in ("sensitivity.csv", "sensitivity.png", "pooled.md", "pooled_*.csv")
              for p in Path(runs_dir).rglob(pattern)]
    for table in tables:
        dest = Path(out) / table.relative_to(runs_dir)
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(table, dest)
    for run in runs:
        dest = Path(out) / run.path.relative_to(runs_dir)
        dest.mkdir(parents=True, exist_ok=True)
        for name in ("config.json", "result.json"):
            shutil.copyfile(run.path / name, dest / name)
        csv = run.path / "progress.csv"
        if csv.exists():
            atomic_write_bytes(dest / "progress.csv.gz", gzip.compress(csv.read_bytes(), 9,
                                                                       mtime=0))
        visits = run.visits_sparse()
        if visits is not None:
            atomic_save_npz(dest / "visits.npz", **visits)
    return len(runs)
