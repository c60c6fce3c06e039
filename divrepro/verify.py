"""``divrepro verify``: rerun committed runs from their own config.json and say what repeats.

Each finished run directory records everything that decides its result (config.json's
``run``). :func:`rebuild` turns that back into a section's cell, options and budget; the
rerun trains in a scratch directory through the same ``run_cell`` (a cell's seeds as one
ensemble, which gives each seed what it gives alone), and its ``run`` must equal the committed
one, fields added to the code since apart (:func:`spec_gaps`), or the run is reported as not
rebuilt. Then, per run: *identical* (progress.csv apart
from wall_time, and learner_sha256 where the committed run has one) or *different*; and per
cell, when any run differs: whether the rerun's mean last-ten return lies inside the committed
seeds' 95% bootstrap interval. The CPUs of both sides are printed beside (core/numerics.py).
"""

from __future__ import annotations

import csv
import gzip
import hashlib
import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from divrepro.core.errors import UserError
from divrepro.core.numerics import cpu_model, current_mode


@dataclass(frozen=True)
class Committed:
    """One committed run: its directory, config.json's ``run`` and ``meta``, its result."""

    path: Path
    run: dict[str, Any]
    meta: dict[str, Any]
    result: dict[str, Any]

    @property
    def key(self) -> tuple[str, str, str]:
        return self.run["section"], cell_of(self.run), self.run["method"]


def cell_of(run: dict[str, Any]) -> str:
    env = run["env"]
    if run["section"] == "gridworld":
        return f"{env['reward']}-{env['size']}"
    return env["task"] if run["section"] == "mujoco" else env["game"]


def spec_gaps(committed: dict[str, Any], rerun: dict[str, Any], at: str = ""
              ) -> tuple[list[str], list[str]]:
    """(fields that differ, fields only the rerun has) between two config.json ``run``s. A
    field only the rerun has was added to the code after the committed run (``precision``
    was, on 2026-12-15); it holds its default, so the two runs are still the same run."""
    differ, added = [], []
    for key in sorted(set(committed) | set(rerun)):
        where = f"{at}/{key}"
        if key not in committed:
            added.append(where)
        elif key not in rerun:
            differ.append(where)
        elif isinstance(committed[key], dict) and isinstance(rerun[key], dict):
            d, a = spec_gaps(committed[key], rerun[key], where)
            differ += d
            added += a
        elif committed[key] != rerun[key]:
            differ.append(where)
    return differ, added


def progress_digest(path: Path) -> str:
    """sha256 of a run's progress.csv (or .csv.gz) without its wall_time column."""
    gz = path / "progress.csv.gz"
    text = (gzip.decompress(gz.read_bytes()).decode() if gz.exists()
            else (path / "progress.csv").read_text())
    rows = list(csv.reader(io.StringIO(text)))
    keep = [i for i, name in enumerate(rows[0]) if name != "wall_time"]
    return hashlib.sha256("\n".join(",".join(r[i] for i in keep) for r in rows)
                          .encode()).hexdigest()


def find_committed(root: Path, cell: str | None = None, method: str | None = None,
                   seeds: list[int] | None = None, budget: str | None = None
                   ) -> list[Committed]:
    """The finished section runs below ``root`` that match the filters (tuning and side
    studies left out)."""
    if not Path(root).is_dir():
        raise UserError(f"results directory {root} does not exist")
    out = []
    for result in sorted(Path(root).rglob("result.json")):
        cfg = json.loads((result.parent / "config.json").read_text())
        run = cfg["run"]
        if "tune" in run or "study" in run or run.get("section") not in (
                "gridworld", "mujoco", "atari"):
            continue
        c = Committed(result.parent, run, cfg.get("meta") or {}, json.loads(result.read_text()))
        if ((cell and cell_of(run) != cell) or (method and run["method"] != method)
                or (seeds and int(run["seed"]) not in seeds)
                or (budget and run["budget"] != budget)):
            continue
        out.append(c)
    if not out:
        raise UserError(f"no finished section run in {root} matches the filters")
    return out


def rebuild(run: dict[str, Any]) -> tuple[Any, str, Any, int]:
    """(section, cell, its options, steps per seed) that give config.json's ``run``."""
    from divrepro.sections import SECTIONS

    section, env, agent = SECTIONS[run["section"]], run["env"], run["agent"]
    if run["section"] == "gridworld":
        from divrepro.envs.gridworld import default_max_steps
        from divrepro.sections.gridworld import GridworldOptions

        limit = env["max_steps"]
        opts: Any = GridworldOptions(
            obs=env.get("obs", "scaled"), goal=tuple(env["goal"]) if "goal" in env else None,
            max_steps=None if limit == default_max_steps(env["size"]) else limit,
            timeout_terminal=bool(env.get("timeout_terminal", False)),
            preset="round2" if str(run.get("preset", "")).startswith("round2") else "round1")
        if opts.preset_name != run.get("preset", opts.preset_name):
            raise UserError(f"preset {run['preset']!r} does not match the run's input reading "
                            f"{opts.obs!r} and time-outs")
    elif run["section"] == "atari":
        from divrepro.sections.atari import AtariOptions

        dqn = "buffer_size" in agent
        opts = AtariOptions(buffer_size=agent["buffer_size"] if dqn else None,
                            prior_target=None if dqn else agent["prior_target"],
                            precision=agent["precision"],
                            # runs before the option had round 1's tie rule
                            prior_tie=None if dqn else agent.get("prior_tie", "middle"))
    else:
        from divrepro.paper import recorded_actions
        from divrepro.sections.mujoco import MujocoOptions

        opts = MujocoOptions(network=run.get("network", "round1"),
                             actions=recorded_actions(run["env"]["task"], agent))
    return section, cell_of(run), opts, int(agent["total_steps"])


def verify(root: Path, scratch: Path, cell: str | None = None, method: str | None = None,
           seeds: list[int] | None = None, budget: str | None = None,
           device: str = "cpu", log: Any = lambda msg: None) -> list[dict[str, Any]]:
    """Rerun every matching committed run into ``scratch``; one row per run (see module)."""
    from divrepro import runs as run_dirs
    from divrepro.sections.base import run_cell

    groups: dict[tuple[Any, ...], list[Committed]] = {}
    for c in find_committed(root, cell, method, seeds, budget):
        groups.setdefault((*c.key, c.run["budget"]), []).append(c)
    rows = []
    here = f"{cpu_model()} ({current_mode()})"
    for (_, cell_name, meth, bud), members in sorted(groups.items()):
        section, cell_, opts, steps = rebuild(members[0].run)
        wanted = sorted(int(c.run["seed"]) for c in members)
        log(f"verify {section.name} {cell_name} {meth} seeds {wanted}")
        out = run_cell(section, scratch, cell_, meth, wanted, bud, steps, options=opts,
                       device=device, log=log)
        by_seed = {o.seed: o.path for o in out}
        for c in sorted(members, key=lambda m: int(m.run["seed"])):
            new = by_seed[int(c.run["seed"])]
            differ, added = spec_gaps(c.run, json.loads((new / "config.json").read_text())["run"])
            rebuilt = not differ
            same_progress = progress_digest(new) == progress_digest(c.path)
            theirs = c.result.get("learner_sha256")
            same_learner = theirs is None or run_dirs.read_learner_digest(new) == theirs
            num = c.meta.get("numerics") or {}
            rows.append({
                "section": section.name, "cell": cell_name, "method": meth,
                "seed": int(c.run["seed"]), "rebuilt": rebuilt, "differ": differ,
                "added": added,
                "identical": rebuilt and same_progress and same_learner,
                "learner_compared": theirs is not None,
                "committed_last10": c.result.get("last10_return"),
                "rerun_last10": run_dirs.read_last10(new),
                "committed_cpu": (f"{num['cpu']} ({num.get('mode', '?')})" if num
                                  else "not recorded"),
                "rerun_cpu": here})
    return rows


def cell_verdicts(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per cell: runs identical, and whether the rerun's mean last-ten return lies inside the
    committed seeds' 95% bootstrap interval of the mean (stats.bootstrap_ci)."""
    from divrepro.stats import bootstrap_ci

    cells: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for r in rows:
        cells.setdefault((r["section"], r["cell"], r["method"]), []).append(r)
    out = []
    for (sec, cell, meth), rs in cells.items():
        old = [r["committed_last10"] for r in rs if r["committed_last10"] is not None]
        new = [r["rerun_last10"] for r in rs if r["rerun_last10"] is not None]
        lo, hi = bootstrap_ci(np.array(old)) if old else (float("nan"), float("nan"))
        mean_new = float(np.mean(new)) if new else float("nan")
        out.append({"section": sec, "cell": cell, "method": meth, "runs": len(rs),
                    "identical": sum(r["identical"] for r in rs),
                    "committed_mean": float(np.mean(old)) if old else float("nan"),
                    "committed_ci": (lo, hi), "rerun_mean": mean_new,
                    "within": bool(lo <= mean_new <= hi) if old and new else None})
    return out
