"""The section protocol: what a section of the paper declares, and the one way a cell runs.

A *cell* is one (setting, method) pair of a section: ``sparse-50`` / ``div-dqn`` of the
gridworld, ``SparseReacher`` / ``ddpg-ou`` of MuJoCo, ``Freeway`` / ``a2c`` of Atari. Each
section (gridworld.py, mujoco.py, atari.py) subclasses :class:`Section` once: its cells, its
budgets, its defaults, its options, its config and trainer for a cell. ``divrepro <section>``,
``divrepro sweep <section>`` (local or Ray), ``divrepro tune`` and ``divrepro bench <section>``
all go through it; :func:`train_group` is the one place runs are trained (:func:`run_cell` for
a cell's seeds, tuning.py for a grid's members).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Generic, TypeVar

import torch

from divrepro import runs
from divrepro.core.errors import UserError
from divrepro.core.trainer import Trainer
from divrepro.runs import SeedOutcome
from divrepro.runs.resume import finish_runs, run_seeds, train_resumable

BUDGETS = ("smoke", "paper")


def check_budget(budget: str) -> None:
    if budget not in BUDGETS:
        raise UserError(f"unknown --budget {budget!r}; choose from {', '.join(BUDGETS)}")


def learning_starts_for(total_steps: int) -> int:
    """Updates start after 1,000 steps (Baselines), or a quarter of a budget under 10,000."""
    return 1_000 if total_steps >= 10_000 else max(1, total_steps // 4)


def _stderr(msg: str) -> None:
    print(f"divrepro: {msg}", file=sys.stderr, flush=True)


@dataclass(frozen=True)
class NoOptions:
    """The options of a section that has none of its own (MuJoCo)."""


Opts = TypeVar("Opts")  # a section's options dataclass


class Section(Generic[Opts]):
    """One section of the paper. Subclasses fill in the class attributes and four methods.

    ``options_type`` is the section's frozen options dataclass (the gridworld's input reading
    and env changes, Atari's buffer size, prior target and precision): built and validated
    once by the CLI and passed, unchanged, to :meth:`config`, :meth:`env_spec` and
    :meth:`make_trainer` through :func:`run_cell`, the sweeps and tuning.
    """

    name: ClassVar[str]
    methods: ClassVar[tuple[str, ...]]
    default_methods: ClassVar[tuple[str, ...]]
    default_seeds: ClassVar[int]
    options_type: ClassVar[type] = NoOptions
    batch_seeds: ClassVar[bool] = True  # train a cell's seeds as one ensemble
    checkpoint_every: ClassVar[int] = 10_000

    def steps(self, budget: str, cell: str) -> int:
        """Env (agent) steps per seed of ``cell`` at a named budget."""
        raise NotImplementedError

    def config(self, cell: str, method: str, total_steps: int, opts: Opts) -> Any:
        """The learner config of a cell at ``total_steps`` steps per seed."""
        raise NotImplementedError

    def env_spec(self, cell: str, opts: Opts) -> dict[str, Any]:
        """What config.json's ``run.env`` records of the cell's environment."""
        raise NotImplementedError

    def make_trainer(self, cell: str, cfg: Any, seeds: list[int], device: torch.device,
                     opts: Opts, members: list[Any] | None = None,
                     member_cells: list[str] | None = None) -> Trainer:
        """The cell's trainer; ``members``: one config per seed when they differ (a tuning
        grid, core/members.py), where the section's learner allows it; ``member_cells``: one
        cell per seed when they differ (cells of one :meth:`merge_key`)."""
        raise NotImplementedError

    def merge_key(self, cell: str) -> str:
        """Cells of one key may train as members of one ensemble (:func:`run_members`): by
        default each cell only with itself."""
        return cell

    def check_cell(self, cell: str) -> None:
        """Raise UserError for a cell this section does not have."""

    def options(self, opts: Opts | None = None) -> Opts:
        """``opts``, or the defaults; TypeError for another section's options."""
        if opts is None:
            return self.options_type()
        if not isinstance(opts, self.options_type):
            raise TypeError(f"the {self.name} section takes {self.options_type.__name__}, "
                            f"not {type(opts).__name__}")
        return opts

    def member_bytes(self, cell: str, cfg: Any) -> int:
        """About how many bytes one seed of ``cell`` holds while it trains (0: unknown)."""
        return 0

    def check_memory(self, cell: str, cfg: Any, members: int) -> None:
        """Refuse, before anything allocates, an ensemble that would not fit in memory."""
        from divrepro.core.memory import check_fits

        check_fits(members, self.member_bytes(cell, cfg), f"{self.name} {cell} {cfg.method}")

    def write_extras(self, trainer: Trainer, k: int, path: Path) -> None:
        """Files a run adds beside progress.csv (the gridworld's visit counts)."""

    def resolve_steps(self, budget: str, cell: str, steps: int | None) -> int:
        check_budget(budget)
        if steps is not None and steps < 1:
            raise UserError(f"--steps must be at least 1, got {steps}")
        return steps if steps is not None else self.steps(budget, cell)

    def run_spec(self, cell: str, method: str, seed: int, budget: str, cfg: Any,
                 opts: Opts) -> dict[str, Any]:
        """Everything that determines a run's result: what config.json's ``run`` holds."""
        return {"section": self.name, "env": self.env_spec(cell, opts), "method": method,
                "seed": seed, "budget": budget, "agent": cfg.to_dict()}

    def paths_and_specs(self, runs_dir: Path, cell: str, method: str, seeds: list[int],
                        budget: str, steps: int | None, opts: Opts
                        ) -> tuple[Any, dict[int, Path], dict[int, dict[str, Any]]]:
        cfg = self.config(cell, method, self.resolve_steps(budget, cell, steps), opts)
        paths = {s: runs.seed_dir(runs_dir, self.name, cell, method, s) for s in seeds}
        specs = {s: self.run_spec(cell, method, s, budget, cfg, opts) for s in seeds}
        return cfg, paths, specs

    def check_runs(self, runs_dir: Path, cells: list[tuple[str, str]], seeds: list[int],
                   budget: str, steps: int | None, opts: Opts | None = None,
                   batch: bool = True) -> None:
        """Refuse, before anything trains, ensembles that would not fit in memory and run
        directories that hold another configuration."""
        opts = self.options(opts)
        together = len(seeds) if batch and self.batch_seeds else 1
        planned = []
        for cell, method in cells:  # memory first: it needs no run directory
            cfg = self.config(cell, method, self.resolve_steps(budget, cell, steps), opts)
            self.check_memory(cell, cfg, together)
        for cell, method in cells:  # (a million seeds' specs take minutes to build)
            _, paths, specs = self.paths_and_specs(runs_dir, cell, method, seeds, budget,
                                                   steps, opts)
            planned.append((paths, specs))
        runs.check_writable(runs_dir)
        for paths, specs in planned:
            for s in seeds:
                runs.run_status(paths[s], specs[s])


def train_group(
    section: Section[Opts], cell: str, cfg: Any, seeds: list[int], paths: list[Path],
    specs: list[dict[str, Any]], device: torch.device, opts: Opts, label: str,
    checkpoint_every: int, on_steps: Callable[[int], None] | None, log: Callable[[str], None],
    members: list[Any] | None = None, member_cells: list[str] | None = None,
) -> Trainer:
    """Train one group of runs whose locks the caller holds as one trainer (``members``: one
    config per run when they differ, a tuning grid's points or several methods;
    ``member_cells``: one cell per run when they differ), resuming from their common
    checkpoint, then write their run directories. Returns the closed trainer (its rows)."""
    if device.type == "cpu":
        torch.set_num_threads(1)
    extra = {} if member_cells is None else {"member_cells": member_cells}
    trainer = section.make_trainer(cell, cfg, seeds, device, opts, members=members, **extra)
    train_resumable(trainer, paths, specs, label, checkpoint_every, on_steps, log)
    finish_runs(trainer, paths, cfg.total_steps, len(seeds),
                extra=lambda k, path: section.write_extras(trainer, k, path))
    trainer.close()
    return trainer


def run_cell(
    section: Section[Opts], runs_dir: Path, cell: str, method: str, seeds: list[int], budget: str,
    steps: int | None = None, *, options: Opts | None = None, batch: bool | None = None,
    on_steps: Callable[[int], None] | None = None, checkpoint_every: int | None = None,
    wait_for_lock: bool = True, log: Callable[[str], None] = _stderr, device: str = "cpu",
) -> list[SeedOutcome]:
    """Train the unfinished seeds of one cell (together when the section batches) and write
    their run directories. ``options``: the section's options (its defaults if None).

    Finished runs are skipped; a directory with a different config raises UserError before
    anything is trained; a partial run resumes from its checkpoint; Ctrl-C writes a checkpoint
    and raises KeyboardInterrupt. Runs locked by another process are waited for
    (``wait_for_lock``) or reported "busy". ``on_steps(k)`` counts steps summed over seeds.
    """
    from divrepro.core.device import resolve_device

    section.check_cell(cell)
    opts = section.options(options)
    dev = resolve_device(device)
    every = checkpoint_every or section.checkpoint_every
    cfg, paths, specs = section.paths_and_specs(runs_dir, cell, method, seeds, budget, steps,
                                                opts)
    use_batch = section.batch_seeds if batch is None else batch and section.batch_seeds
    section.check_memory(cell, cfg, len(seeds) if use_batch else 1)

    def train(mine: list[int]) -> list[SeedOutcome]:
        trainer = train_group(section, cell, cfg, mine, [paths[s] for s in mine],
                              [specs[s] for s in mine], dev, opts,
                              f"{cell} {method} seeds {mine}", every, on_steps, log)
        return [SeedOutcome(s, "trained", runs.last_ten_average(trainer.rows[k]), paths[s])
                for k, s in enumerate(mine)]

    return run_seeds(seeds, paths, specs, train, batch=use_batch, wait_for_lock=wait_for_lock)


def plan_members(section: Section[Opts], pairs: list[tuple[str, str]], seeds: list[int],
                 budget: str, steps: int | None, opts: Opts | None = None
                 ) -> list[list[tuple[str, str, int]]]:
    """(cell, method) pairs and their seeds as ensembles of :func:`run_members`: one per
    merge key of the cells (:meth:`Section.merge_key`) and kind of method (the configs'
    ``member_kind``), members ordered by learning rate, then as the pairs are given."""
    opts = section.options(opts)
    groups: dict[tuple[str, str], list[tuple[float, int, tuple[str, str, int]]]] = {}
    for i, (cell, method) in enumerate(pairs):
        cfg = section.config(cell, method, section.resolve_steps(budget, cell, steps), opts)
        key = (section.merge_key(cell), cfg.member_kind)
        groups.setdefault(key, []).extend(
            (getattr(cfg, "lr", 0.0), i, (cell, method, s)) for s in seeds)
    return [[m for _, _, m in sorted(g, key=lambda t: (t[0], t[1]))] for g in groups.values()]


def run_members(
    section: Section[Opts], runs_dir: Path, members: list[tuple[str, str, int]], budget: str,
    steps: int | None = None, *, options: Opts | None = None,
    on_steps: Callable[[int], None] | None = None, checkpoint_every: int | None = None,
    wait_for_lock: bool = True, log: Callable[[str], None] = _stderr, device: str = "cpu",
) -> list[tuple[str, str, SeedOutcome]]:
    """Train (cell, method, seed) runs of several cells and methods as members of one
    ensemble, each exactly its solo run (core/members.py), and write their run directories
    as :func:`run_cell` would. The cells must share a :meth:`Section.merge_key` and the
    methods an ensemble (their configs' ``ensemble_methods``); ValueError otherwise.

    Why: on the 2-core machine an ensemble runs many times more member-steps a second than
    one seed (REPRODUCE.md, gridworld throughput), so Table 1's cells of one size train
    fastest as one or two ensembles. Members are trained in the order given (order them by
    learning rate: each run of one rate is one Adam call). Returns (cell, method, outcome)
    in that order; finished runs are skipped, partial ones resume from a checkpoint they
    share (else from scratch), locked ones are waited for or reported busy."""
    from divrepro.core.device import resolve_device
    from divrepro.core.members import check_members

    opts = section.options(options)
    dev = resolve_device(device)
    every = checkpoint_every or section.checkpoint_every
    if len({section.merge_key(c) for c, _, _ in members}) != 1:
        raise ValueError(f"cells {sorted({c for c, _, _ in members})} cannot share an ensemble")
    cfgs, paths, specs = {}, {}, {}
    for key, (cell, method, seed) in enumerate(members):
        section.check_cell(cell)
        cfg, p, sp = section.paths_and_specs(runs_dir, cell, method, [seed], budget, steps, opts)
        cfgs[key], paths[key], specs[key] = cfg, p[seed], sp[seed]
    check_members(list(cfgs.values()))
    section.check_memory(members[0][0], cfgs[0], len(members))

    def train(mine: list[int]) -> list[SeedOutcome]:
        group = [members[k] for k in mine]
        label = (f"{'+'.join(sorted({c for c, _, _ in group}))} "
                 f"{'+'.join(sorted({m for _, m, _ in group}))}: {len(group)} members")
        trainer = train_group(section, group[0][0], cfgs[mine[0]], [s for _, _, s in group],
                              [paths[k] for k in mine], [specs[k] for k in mine], dev, opts,
                              label, every, on_steps, log, members=[cfgs[k] for k in mine],
                              member_cells=[c for c, _, _ in group])
        return [SeedOutcome(k, "trained", runs.last_ten_average(trainer.rows[i]), paths[k])
                for i, k in enumerate(mine)]

    done = run_seeds(list(range(len(members))), paths, specs, train, batch=True,
                     wait_for_lock=wait_for_lock)
    return [(members[o.seed][0], members[o.seed][1],
             SeedOutcome(members[o.seed][2], o.status, o.last10, o.path)) for o in done]


def member_job(section_name: str, runs_dir: Path, budget: str, steps: int | None, opts: Any,
               checkpoint_every: int | None, members: list[tuple[str, str, int]], queue: Any,
               index: int) -> list[tuple[str, str, SeedOutcome]]:
    """:func:`run_members` in a worker process of the CLI's pool (cli/common.train_groups):
    progress and messages go to ``queue`` as (index, steps) and (index, text)."""
    from divrepro.sections import SECTIONS

    return run_members(SECTIONS[section_name], runs_dir, members, budget, steps, options=opts,
                       on_steps=lambda k: queue.put((index, k)),
                       checkpoint_every=checkpoint_every,
                       log=lambda msg: queue.put((index, msg)))
