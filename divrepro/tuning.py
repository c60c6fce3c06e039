"""``divrepro tune``: a grid of settings x tuning seeds, trained in as few ensembles as it can.

Grid points that may share an ensemble (core/members.py's MEMBER_FIELDS: the epsilon
schedule, Noisy-DQN's sigma_0, the diversity settings and DQN's learning rate) train as one
ensemble of points x seeds; points that differ in anything else train as one ensemble each,
one after another. Every member is an ordinary, resumable run directory:
``<runs-dir>/tune/<section>/<cell>/<method>/<setting>/seed-<k>/``, whose config.json holds the
member's whole configuration. Tuning seeds start at :data:`TUNING_SEED_START`, so they never
meet the evaluation seeds (0-999). The knobs are core/knobs.py's (the configs' field names).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from divrepro import runs
from divrepro.core.errors import UserError
from divrepro.core.knobs import Point, apply_point, grid_points, setting_name
from divrepro.core.members import ensemble_key
from divrepro.runs import locks
from divrepro.sections.base import Opts, Section, train_group

TUNING_SEED_START = 1000


def member_dir(runs_dir: Path, section: str, cell: str, method: str, point: Point,
               seed: int) -> Path:
    return runs.seed_dir(Path(runs_dir) / "tune", section, cell,
                         f"{method}/{setting_name(point)}", seed)


def tune_cell(
    section: Section[Opts], runs_dir: Path, cell: str, method: str,
    grid: dict[str, list[Any]] | list[Point],
    seeds: list[int], budget: str, steps: int | None = None, *, options: Opts | None = None,
    device: str = "cpu", checkpoint_every: int | None = None,
    on_steps: Callable[[int], None] | None = None, log: Callable[[str], None] = lambda m: None,
) -> list[tuple[Point, int, Path]]:
    """Train every (point, seed) member of the grid that has not finished; return them all.
    ``grid``: knob -> values (their product), or the points themselves
    (core/knobs.grid_points); ``options``: the section's options (its defaults if None);
    ``device``: where they train."""
    from divrepro.core.device import resolve_device

    if min(seeds) < TUNING_SEED_START:
        raise UserError(f"tuning seeds start at {TUNING_SEED_START} (0-999 are evaluation "
                        f"seeds); got {min(seeds)}")
    section.check_cell(cell)
    opts = section.options(options)
    dev = resolve_device(device)
    base = section.config(cell, method, section.resolve_steps(budget, cell, steps), opts)
    points = grid_points(grid) if isinstance(grid, dict) else list(grid)
    cfgs = [apply_point(base, p) for p in points]
    members = [(i, s) for i in range(len(points)) for s in seeds]
    paths = {m: member_dir(runs_dir, section.name, cell, method, points[m[0]], m[1])
             for m in members}
    specs = {m: {**section.run_spec(cell, method, m[1], budget, cfgs[m[0]], opts),
                 "tune": {"setting": points[m[0]]}} for m in members}
    status = {m: runs.run_status(paths[m], specs[m]) for m in members}  # refuses conflicts
    groups: dict[Any, list[tuple[int, int]]] = {}
    for m in members:
        if status[m] != "finished":
            groups.setdefault(ensemble_key(cfgs[m[0]]), []).append(m)
    every = checkpoint_every or section.checkpoint_every
    for group in groups.values():
        group_paths = [paths[m] for m in group]
        section.check_memory(cell, cfgs[group[0][0]], len(group))
        with locks.locked(group_paths, wait=True):
            train_group(section, cell, cfgs[group[0][0]], [s for _, s in group], group_paths,
                        [specs[m] for m in group], dev, opts,
                        f"tune {cell} {method}: {len(group)} members", every, on_steps, log,
                        members=[cfgs[i] for i, _ in group])
    return [(points[i], s, paths[(i, s)]) for i, s in members]
