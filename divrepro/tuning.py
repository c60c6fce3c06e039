"""``divrepro tune``: a grid of settings x tuning seeds, trained in as few ensembles as it can.

Grid points that may share an ensemble (core/members.py: they differ only in the epsilon
schedule, Noisy-DQN's sigma_0 and the diversity settings) train as one ensemble of points x
seeds; points that differ in anything else (the learning rate) train as one ensemble each,
one after another. Every member is an ordinary, resumable run directory:
``<runs-dir>/tune/<section>/<cell>/<method>/<setting>/seed-<k>/``, whose config.json holds the
member's whole configuration. Tuning seeds start at :data:`TUNING_SEED_START`, so they never
meet the evaluation seeds (0-999).
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch

from divrepro import runs
from divrepro.core.errors import UserError
from divrepro.core.members import ensemble_key
from divrepro.runs import locks
from divrepro.runs.resume import finish_runs, train_resumable
from divrepro.sections.base import Section

TUNING_SEED_START = 1000

# --grid name: (config field, "div." for a DiversityConfig field; the value's type). A knob
# applies to the methods whose config has its field (DQN's lr and epsilon, DDPG's noises).
KNOBS: dict[str, tuple[str, type]] = {
    "lr": ("lr", float),
    "actor_lr": ("actor_lr", float),
    "critic_lr": ("critic_lr", float),
    "ou_sigma": ("ou_sigma", float),
    "param_delta": ("param_delta", float),
    "eps_start": ("eps_start", float),
    "eps_final": ("eps_final", float),
    "eps_fraction": ("exploration_fraction", float),
    "sigma0": ("noisy_sigma0", float),
    "rule": ("div.rule", str),
    "alpha0": ("div.alpha_init", float),
    "alpha_min": ("div.alpha_min", float),
    "alpha_max": ("div.alpha_max", float),
    "delta": ("div.delta", float),
    "c": ("div.clip_c", float),
    "decay_fraction": ("div.decay_fraction", float),
}

Point = dict[str, Any]


def parse_grid(specs: list[str]) -> dict[str, list[Any]]:
    """``["delta=1e-5,1e-3", "c=0.01"]`` -> {"delta": [1e-05, 0.001], "c": [0.01]}."""
    grid: dict[str, list[Any]] = {}
    for spec in specs:
        name, sep, values = spec.partition("=")
        name = name.strip()
        if not sep or not values.strip():
            raise UserError(f"--grid wants name=v1,v2,... ; got {spec!r}")
        if name not in KNOBS:
            raise UserError(f"unknown --grid knob {name!r}; choose from {', '.join(KNOBS)}")
        if name in grid:
            raise UserError(f"--grid {name} given twice")
        kind = KNOBS[name][1]
        try:
            grid[name] = [kind(v.strip()) for v in values.split(",")]
        except ValueError as err:
            raise UserError(f"--grid {name}: {err}") from None
    return grid


def grid_points(grid: dict[str, list[Any]]) -> list[Point]:
    """Every combination, the first knob varying slowest; one empty point for an empty grid."""
    names = list(grid)
    return [dict(zip(names, values)) for values in itertools.product(*grid.values())]


def setting_name(point: Point) -> str:
    """The directory name of a grid point: ``delta=1e-05,c=0.001`` (``default`` if empty)."""
    return ",".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                    for k, v in point.items()) or "default"


def apply_point(cfg: Any, point: Point) -> Any:
    """``cfg`` with the point's knobs set (a new frozen config; validated by its own checks)."""
    top = {KNOBS[k][0]: v for k, v in point.items() if not KNOBS[k][0].startswith("div.")}
    fields = {f.name for f in dataclasses.fields(cfg)}
    foreign = [k for k in point if KNOBS[k][0] in top and KNOBS[k][0] not in fields]
    if foreign:
        raise UserError(f"{cfg.method} has no {', '.join(foreign)} to tune")
    div = {KNOBS[k][0][4:]: v for k, v in point.items() if KNOBS[k][0].startswith("div.")}
    if div:
        if cfg.diversity is None:
            raise UserError(f"{cfg.method} has no diversity term to tune "
                            f"({', '.join(k for k in point if KNOBS[k][0].startswith('div.'))})")
        top["div"] = dataclasses.replace(cfg.div, **div)
    try:
        return dataclasses.replace(cfg, **top)
    except ValueError as err:
        raise UserError(f"setting {setting_name(point)}: {err}") from None


def member_dir(runs_dir: Path, section: str, cell: str, method: str, point: Point,
               seed: int) -> Path:
    return runs.seed_dir(Path(runs_dir) / "tune", section, cell,
                         f"{method}/{setting_name(point)}", seed)


def tune_cell(
    section: Section, runs_dir: Path, cell: str, method: str, grid: dict[str, list[Any]],
    seeds: list[int], budget: str, steps: int | None = None, *,
    checkpoint_every: int | None = None, on_steps: Callable[[int], None] | None = None,
    log: Callable[[str], None] = lambda msg: None, **options: Any,
) -> list[tuple[Point, int, Path]]:
    """Train every (point, seed) member of the grid that has not finished; return them all."""
    if min(seeds) < TUNING_SEED_START:
        raise UserError(f"tuning seeds start at {TUNING_SEED_START} (0-999 are evaluation "
                        f"seeds); got {min(seeds)}")
    section.check_cell(cell)
    base = section.config(cell, method, section.resolve_steps(budget, cell, steps), **options)
    points = grid_points(grid)
    cfgs = [apply_point(base, p) for p in points]
    members = [(i, s) for i in range(len(points)) for s in seeds]
    paths = {m: member_dir(runs_dir, section.name, cell, method, points[m[0]], m[1])
             for m in members}
    specs = {m: {**section.run_spec(cell, method, m[1], budget, cfgs[m[0]], **options),
                 "tune": {"setting": points[m[0]]}} for m in members}
    status = {m: runs.run_status(paths[m], specs[m]) for m in members}  # refuses conflicts
    groups: dict[Any, list[tuple[int, int]]] = {}
    for m in members:
        if status[m] != "finished":
            groups.setdefault(ensemble_key(cfgs[m[0]]), []).append(m)
    torch.set_num_threads(1)
    every = checkpoint_every or section.checkpoint_every
    for group in groups.values():
        group_paths = [paths[m] for m in group]
        with locks.locked(group_paths, wait=True):
            trainer = section.make_trainer(cell, cfgs[group[0][0]], [s for _, s in group],
                                           torch.device("cpu"),
                                           members=[cfgs[i] for i, _ in group], **options)
            label = f"tune {cell} {method}: {len(group)} members"
            train_resumable(trainer, group_paths, [specs[m] for m in group], label, every,
                            on_steps, log)
            finish_runs(trainer, group_paths, cfgs[group[0][0]].total_steps, len(group),
                        extra=lambda k, path, t=trainer: section.write_extras(t, k, path))
            trainer.close()
    return [(points[i], s, paths[(i, s)]) for i, s in members]
