"""Pieces the ``divrepro`` commands share: the stderr console, progress bars, seed lists."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    ProgressColumn,
    Task,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.text import Text

from divrepro.core.errors import Interrupted, UserError
from divrepro.runs import SeedOutcome

# Options every sweep command takes (the ``divrepro sweep <section>`` commands share them).
Seeds = Annotated[int | None, typer.Option(help="Run seeds 0..N-1. [default: the section's]")]
Seed = Annotated[list[int] | None, typer.Option(help="Explicit seed; repeatable.")]
Budget = Annotated[str, typer.Option(help="Named budget: smoke or paper.")]
Steps = Annotated[int | None, typer.Option(help="Env (agent) steps per seed (overrides).")]
SharedRunsDir = Annotated[Path, typer.Option(help="Shared runs directory.")]
Workers = Annotated[int, typer.Option(help="Cells trained at once.")]
Launcher = Annotated[str, typer.Option(help="local (process pool) or ray.")]
Address = Annotated[str | None, typer.Option(
    help="Ray cluster address (ray launcher); default: start a local cluster.")]
CpusPerTask = Annotated[float, typer.Option(help="Ray CPUs per cell.")]
GpusPerTask = Annotated[float, typer.Option(help="Ray GPUs per cell.")]
CheckpointEvery = Annotated[int, typer.Option(help="Checkpoint every N env (agent) steps.")]
Device = Annotated[str, typer.Option(
    help="Networks on: cpu, cuda or auto (CUDA if torch sees a GPU).")]

console = Console(stderr=True)


class RateColumn(ProgressColumn):
    """Env steps per second (summed over the seeds trained together)."""

    def render(self, task: Task) -> Text:
        speed = task.finished_speed or task.speed
        return Text("-- steps/s" if speed is None else f"{speed:,.0f} steps/s", style="cyan")


def make_progress() -> Progress:
    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        RateColumn(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=console,
        disable=not console.is_terminal,
    )


def choose(flag: str, given: list[str] | None, allowed: Iterable[str],
           default: list[str]) -> list[str]:
    """A repeatable option's values (``default`` if none given), each one of ``allowed``."""
    allowed = list(allowed)
    values = given or default
    for v in values:
        if v not in allowed:
            raise UserError(f"unknown {flag} {v!r}; choose from {', '.join(allowed)}")
    return values


def check_budget(budget: str) -> None:
    from divrepro.sections.base import check_budget as check

    check(budget)


def check_steps(steps: int | None) -> None:
    if steps is not None and steps < 1:
        raise UserError(f"--steps must be at least 1, got {steps}")


Train = Callable[[str, str, Callable[[int], None], Callable[[str], None]], list[SeedOutcome]]


def train_cells(cells: list[tuple[str, str]], n_seeds: int, per_seed: Callable[[str], int],
                train: Train) -> list[tuple[str, str, list[SeedOutcome]]]:
    """Train (cell, method) pairs one after another under one progress display.

    ``train(cell, method, on_steps, log)`` runs one cell; Ctrl-C becomes a one-line
    "interrupted" exit (the cell has checkpointed); seeds already finished are reported.
    """
    results = []
    with make_progress() as progress:
        for cell, m in cells:
            total = per_seed(cell) * n_seeds
            bar = progress.add_task(f"{cell} {m}", total=total)
            try:
                out = train(cell, m, lambda k, bar=bar: progress.advance(bar, k),
                            lambda msg: progress.console.print(f"divrepro: {msg}"))
            except KeyboardInterrupt as err:
                raise Interrupted(f"{cell} {m}: {err or 'stopped'}; "
                                  "run the same command again to resume") from None
            progress.update(bar, completed=total)
            skipped = [o.seed for o in out if o.status == "skipped"]
            if skipped:
                progress.console.print(f"{cell} {m}: seeds {skipped} already finished, skipped")
            results.append((cell, m, out))
    return results


def resolve_seeds(seeds: int | None, seed: list[int] | None, default: int) -> list[int]:
    if seeds is not None and seed:
        raise UserError("give either --seeds N or --seed K (repeatable), not both")
    if seed:
        if any(s < 0 for s in seed):
            raise UserError("--seed values must be non-negative integers")
        return sorted(set(seed))
    n = default if seeds is None else seeds
    if n < 1:
        raise UserError(f"--seeds must be at least 1, got {n}")
    return list(range(n))


def gridworld_selection(
    size: list[int] | None, reward: str, method: list[str] | None, seeds: int | None,
    seed: list[int] | None, budget: str, steps: int | None, runs_dir: Path,
    obs: str = "scaled",
) -> tuple[list[str], list[str], list[int], dict[str, str]]:
    """Validate the gridworld filters; refuse conflicting run directories before any training.

    Returns (cells, methods, seeds, options).
    """
    from divrepro.sections.gridworld import OBS_ENCODINGS, SECTION

    cells = SECTION.select(size, reward)
    methods = choose("--method", method, SECTION.methods, list(SECTION.default_methods))
    check_budget(budget)
    check_steps(steps)
    if obs not in OBS_ENCODINGS:
        raise UserError(f"unknown --obs {obs!r}; choose scaled or raw")
    seed_list = resolve_seeds(seeds, seed, SECTION.default_seeds)
    options = {"obs": obs} if obs != "scaled" else {}
    SECTION.check_runs(runs_dir, [(c, m) for c in cells for m in methods], seed_list, budget,
                       steps, **options)
    return cells, methods, seed_list, options


def named_selection(
    section_name: str, flag: str, given: list[str] | None, method: list[str] | None,
    seeds: int | None, seed: list[int] | None, budget: str, steps: int | None,
    runs_dir: Path, device: str, options: dict[str, object] | None = None,
) -> tuple[list[tuple[str, str]], list[int]]:
    """Validate the filters of a section whose cells are names (MuJoCo tasks, Atari games)."""
    from divrepro.core.device import resolve_device
    from divrepro.sections import SECTIONS

    section = SECTIONS[section_name]
    names = choose(flag, given, section.cell_names,  # type: ignore[attr-defined]
                   list(section.default_cells))  # type: ignore[attr-defined]
    methods = choose("--method", method, section.methods, list(section.default_methods))
    check_budget(budget)
    check_steps(steps)
    seed_list = resolve_seeds(seeds, seed, section.default_seeds)
    resolve_device(device)
    cells = [(c, m) for c in names for m in methods]
    section.check_runs(runs_dir, cells, seed_list, budget, steps, **(options or {}))
    return cells, seed_list
