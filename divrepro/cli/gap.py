"""``divrepro gap``: the baseline-gap study, DQN on sparse 50x50 under single changes."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace
from typing import Annotated

import typer

from divrepro.cli.common import (
    check_budget,
    check_checkpoint_every,
    check_steps,
    choose,
    console,
    resolve_seeds,
    train_cells,
)
from divrepro.cli.options import directory, run_options
from divrepro.runs import SeedOutcome


@run_options(10, 10_000, runs_help="Where run directories go (one folder per variant).")
def gap(
    run: SimpleNamespace,
    variant: Annotated[list[str] | None, typer.Option(
        help="Variant to run; repeatable. [default: all]")] = None,
    out: Annotated[Path, typer.Option(
        help="Where tables/baseline_gap.{csv,md} go.", parser=directory)] = Path("."),
) -> None:
    """What makes the gridworld's DQN strong or weak: single changes on sparse 50x50.

    Goal position, input reading, time limit, gamma 1 with time-outs terminal (DQN with its
    tuned preset)."""
    from divrepro.report.gap import write_gap
    from divrepro.sections.gridworld import SECTION
    from divrepro.sections.gridworld_gap import CELL, METHOD, VARIANTS, run_variant, variant_options

    names = choose("--variant", variant, VARIANTS, list(VARIANTS))
    check_budget(run.budget)
    check_steps(run.steps)
    check_checkpoint_every(run.checkpoint_every)
    seeds = resolve_seeds(run.seeds, run.seed, 10)
    for name in names:  # refuse conflicting run directories before anything trains
        SECTION.check_runs(run.runs_dir / name, [(CELL, METHOD)], seeds, run.budget,
                           run.steps, variant_options(name))

    def train(name: str, _method: str, on_steps: Callable[[int], None],
              log: Callable[[str], None]) -> list[SeedOutcome]:
        return run_variant(run.runs_dir, name, seeds, run.budget, run.steps, on_steps=on_steps,
                           checkpoint_every=run.checkpoint_every, log=log)

    train_cells([(n, METHOD) for n in names], len(seeds),
                lambda _n: SECTION.resolve_steps(run.budget, CELL, run.steps), train)
    for path in write_gap(run.runs_dir, out):
        console.print(f"wrote {path}")
