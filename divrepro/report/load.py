"""Find and read finished runs under a runs directory (the contract in divrepro.runs)."""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from divrepro.core.errors import UserError
from divrepro.runs import PROGRESS_COLUMNS


@dataclass
class Run:
    path: Path
    spec: dict[str, Any]
    progress: pd.DataFrame
    result: dict[str, Any]

    @property
    def section(self) -> str:
        return self.spec["section"]

    @property
    def method(self) -> str:
        return self.spec["method"]

    @property
    def seed(self) -> int:
        return int(self.spec["seed"])

    @property
    def reading(self) -> str:
        """The gridworld's input reading (``scaled`` unless config.json records ``raw``)."""
        return self.spec.get("env", {}).get("obs", "scaled")

    @functools.cached_property
    def active_share(self) -> float | None:
        """The diversity term's active share over the exploration phase (activity.py)."""
        from divrepro.activity import active_share

        return active_share(self.progress, int(self.result.get("steps", 0)))

    def visits(self) -> np.ndarray | None:
        f = self.path / "visits.npy"
        if f.exists():
            return np.load(f)
        packed = self.path / "visits.npz"
        return np.load(packed)["visits"] if packed.exists() else None


def load_run(path: Path) -> Run:
    try:
        spec = json.loads((path / "config.json").read_text())["run"]
        result = json.loads((path / "result.json").read_text())
        csv = path / "progress.csv"
        progress = pd.read_csv(csv if csv.exists() else path / "progress.csv.gz")
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise UserError(f"malformed run directory {path}: {err}") from err
    missing = [c for c in PROGRESS_COLUMNS if c not in progress.columns]
    if missing:
        raise UserError(f"malformed {path / 'progress.csv'}: missing columns {missing}")
    return Run(path, spec, progress, result)


def find_runs(runs_dir: Path, tuning: bool = False) -> list[Run]:
    """Every finished run (a directory with result.json) below ``runs_dir``; tuning runs
    (``divrepro tune``, on tuning seeds) and side-study runs (``divrepro gap``) only with
    ``tuning``: no section table reports them."""
    runs_dir = Path(runs_dir)
    if not runs_dir.is_dir():
        raise UserError(f"runs directory {runs_dir} does not exist")
    runs = [r for r in (load_run(p.parent) for p in sorted(runs_dir.rglob("result.json")))
            if tuning or not ({"tune", "study"} & set(r.spec))]
    if not runs:
        raise UserError(
            f"no finished runs under {runs_dir}; run e.g. "
            f"'divrepro gridworld --budget smoke --runs-dir {runs_dir}' first"
        )
    return runs
