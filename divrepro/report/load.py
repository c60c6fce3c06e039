"""Find and read finished runs under a runs directory (the contract in divrepro.runs)."""

from __future__ import annotations

import functools
import json
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from divrepro.core.errors import UserError
from divrepro.core.progress import PROGRESS_COLUMNS
from divrepro.paper import METHOD_LABELS, recorded_actions

# how a Div-A2C run of round 1's Eq. 9 reading is named wherever it is shown
ROUND1_PRIORS = " (round 1's P and tie rule)"
ENV_ACTIONS = "baselines-env-actions"  # Run.network of a superseded env-units run
# what a claim's title adds for a MuJoCo run's network (Baselines' network says nothing)
NETWORK_NOTES = {"round1": " (round 1's network)", "baselines": "",
                 ENV_ACTIONS: " (Baselines' network, the learner in env action units)"}


@dataclass
class Run:
    path: Path
    spec: dict[str, Any]
    progress: pd.DataFrame
    result: dict[str, Any]
    meta: dict[str, Any] = field(default_factory=dict)  # config.json's: versions, machine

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
        """The gridworld's condition, one table each: its input reading (``scaled`` unless
        config.json records ``raw``), with ``-terminal`` when time-outs were terminal states
        (``--timeouts terminal``), and ``-round2`` for a run of round 2's presets; runs
        of different conditions never share a cell."""
        env = self.spec.get("env", {})
        reading = env.get("obs", "scaled")
        reading = f"{reading}-terminal" if env.get("timeout_terminal") else reading
        return reading + ("-round2" if str(self.spec.get("preset", "")).startswith(
            "round2") else "")

    @property
    def network(self) -> str:
        """A MuJoCo run's DDPG network: ``baselines``, or ``round1`` for a run that records
        none (every run before 2026-12-18); ``baselines-env-actions`` for a baselines run
        whose learner worked in the env's action units on a task whose bounds are not +-1
        (it records no ``agent.actions``: round 2's first Pusher and Thrower cells), so it
        never shares a cell with a run in Baselines' [-1, 1] action space."""
        network = str(self.spec.get("network", "round1"))
        task = self.spec.get("env", {}).get("task")
        if network == "baselines" and recorded_actions(task, self.spec.get("agent", {})) == "env":
            return ENV_ACTIONS
        return network

    @property
    def prior_round(self) -> int:
        """Which reading of Eq. 9 a Div-A2C run trained under: 2 for round 2's P(pi') and tie
        rule (its config records ``prior_tie``), 1 for a run before (REPRODUCE.md, "Freeway,
        round 2")."""
        return 2 if "prior_tie" in self.spec.get("agent", {}) else 1

    @property
    def round1_priors(self) -> bool:
        """A Div-A2C run of round 1's P(pi') and tie rule (A2C's runs serve both rounds)."""
        return self.method.startswith("div-a2c") and self.prior_round == 1

    @property
    def label(self) -> str:
        """The method's name in tables and figures. A Div-A2C run of round 1's P(pi') and tie
        rule says so, and so never shares a row, an aggregate or a curve with round 2's; A2C's
        path did not change between the rounds, so its runs serve both."""
        label = METHOD_LABELS.get(self.method, self.method)
        return label + ROUND1_PRIORS if self.round1_priors else label

    @property
    def budget_steps(self) -> int:
        """The run's env-step budget (its config's ``total_steps``; result.json's ``steps``
        for a run that records no config of that shape)."""
        agent = self.spec.get("agent", {})
        return int(agent.get("total_steps") or self.result.get("steps", 0))

    @functools.cached_property
    def active_share(self) -> float | None:
        """The diversity term's active share over the exploration phase (activity.py)."""
        from divrepro.activity import active_share

        return active_share(self.progress, int(self.result.get("steps", 0)))

    @functools.cached_property
    def cap_share(self) -> float | None:
        """The share of the exploration phase's updates with alpha at its cap (activity.py)."""
        from divrepro.activity import cap_share

        return cap_share(self.progress, int(self.result.get("steps", 0)))

    def visits(self, max_side: int = 1024) -> np.ndarray | None:
        """The (side, side) visit counts: the whole grid, or for a grid wider than
        ``max_side`` cells its counts summed over square blocks of cells (for drawing)."""
        sparse = self.visits_sparse()
        if sparse is None:
            return None
        return bin_visits(int(sparse["size"]), sparse["cells"], sparse["counts"], max_side)

    def visits_sparse(self) -> dict[str, np.ndarray] | None:
        """The run's visits in the sparse form of visits.npz (size, cells, counts), read from
        that or from the older dense form (visits.npy, or a visits.npz holding ``visits``)."""
        packed = self.path / "visits.npz"
        if packed.exists():
            with np.load(packed) as f:
                if "cells" in f:
                    return {k: f[k] for k in ("size", "cells", "counts")}
                dense = f["visits"]
        elif (self.path / "visits.npy").exists():
            dense = np.load(self.path / "visits.npy")
        else:
            return None
        cells = np.flatnonzero(dense).astype(np.int64)
        return {"size": np.int64(dense.shape[0]), "cells": cells,
                "counts": dense.reshape(-1)[cells]}


def condition_label(reading: str) -> str:
    """A gridworld condition (:attr:`Run.reading`) in words, as every table heads it:
    ``scaled-terminal-round2`` -> "scaled input, round 2 presets, time-outs terminal"."""
    obs, *rest = reading.split("-")
    words = [f"{obs} input"]
    if "round2" in rest:
        words.append("round 2 presets, time-outs " + ("terminal" if "terminal" in rest
                                                       else "bootstrapped"))
    elif "terminal" in rest:
        words.append("time-outs terminal")
    return ", ".join(words)


def condition_order(reading: str) -> tuple[bool, bool, str]:
    """The sort key every table orders gridworld conditions by: the latest round first (round
    2's, bootstrap before terminal), then round 1's scaled reading, then the rest."""
    return (not reading.endswith("round2"), reading != "scaled", reading)


def is_section_run(run: Run) -> bool:
    """A run a section's tables report: not a tuning run (``divrepro tune``) nor a side-study
    run (``divrepro gap``)."""
    return not ({"tune", "study"} & set(run.spec))


def no_runs_error(runs_dir: Path) -> UserError:
    return UserError(f"no finished runs under {runs_dir}; run e.g. "
                     f"'divrepro gridworld --budget smoke --runs-dir {runs_dir}' first")


def bin_visits(size: int, cells: np.ndarray, counts: np.ndarray, max_side: int) -> np.ndarray:
    """Sparse counts (flat ids row * size + col) as a dense (side, side) int64 array, where
    side = ceil(size / b) and b = ceil(size / max_side) cells per block on each axis."""
    block = -(-size // max_side) if size > max_side else 1
    side = -(-size // block)
    rows, cols = np.divmod(np.asarray(cells, dtype=np.int64), size)
    out = np.zeros((side, side), dtype=np.int64)
    np.add.at(out, (rows // block, cols // block), np.asarray(counts, dtype=np.int64))
    return out


def load_run(path: Path) -> Run:
    try:
        config = json.loads((path / "config.json").read_text())
        spec, meta = config["run"], config.get("meta") or {}
        result = json.loads((path / "result.json").read_text())
        csv = path / "progress.csv"
        progress = pd.read_csv(csv if csv.exists() else path / "progress.csv.gz")
    except (OSError, EOFError, zlib.error, ValueError, KeyError, TypeError) as err:
        # EOFError, zlib.error: a truncated or damaged progress.csv.gz
        raise UserError(f"malformed run directory {path}: {err}") from err
    missing = [c for c in PROGRESS_COLUMNS if c not in progress.columns]
    if missing:
        raise UserError(f"malformed {path / 'progress.csv'}: missing columns {missing}")
    return Run(path, spec, progress, result, meta)


def find_runs(runs_dir: Path, tuning: bool = False) -> list[Run]:
    """Every finished run (a directory with result.json) below ``runs_dir``; tuning runs
    (``divrepro tune``, on tuning seeds) and side-study runs (``divrepro gap``) only with
    ``tuning``: no section table reports them."""
    runs_dir = Path(runs_dir)
    if not runs_dir.is_dir():
        raise UserError(f"runs directory {runs_dir} does not exist")
    runs = [r for r in (load_run(p.parent) for p in sorted(runs_dir.rglob("result.json")))
            if tuning or is_section_run(r)]
    if not runs:
        raise no_runs_error(runs_dir)
    return runs
