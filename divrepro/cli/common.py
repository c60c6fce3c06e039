"""Pieces the ``divrepro`` commands share: the stderr console, progress bars, seed lists."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from types import SimpleNamespace
from typing import Any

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


def check_checkpoint_every(every: int) -> None:
    if every < 1:
        raise UserError(f"--checkpoint-every must be at least 1, got {every}")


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


TrainMembers = Callable[[list[tuple[str, str, int]], Callable[[int], None],
                         Callable[[str], None]], list[tuple[str, str, SeedOutcome]]]


def train_groups(groups: list[list[tuple[str, str, int]]], per_seed: Callable[[str], int],
                 train: TrainMembers, jobs: int = 1,
                 job: Callable[..., list[tuple[str, str, SeedOutcome]]] | None = None
                 ) -> list[tuple[str, str, list[SeedOutcome]]]:
    """Train ensembles of (cell, method, seed) members (sections/base.plan_members) under one
    progress display; return each (cell, method)'s outcomes in seed order, in the order the
    groups first name them. ``train(members, on_steps, log)`` runs one in this process; with
    ``jobs`` > 1, ``job(members, queue, index)`` (a picklable function sending (index,
    steps) and (index, message) to ``queue``) runs up to ``jobs`` of them at once, each in a
    process of its own (one per core: each trains on one thread)."""
    out: dict[tuple[str, str], list[SeedOutcome]] = {}

    def label(members: list[tuple[str, str, int]]) -> str:
        return (f"{'+'.join(dict.fromkeys(c for c, _, _ in members))} "
                f"{'+'.join(dict.fromkeys(m for _, m, _ in members))}")

    def collect(progress: Progress, done: list[tuple[str, str, SeedOutcome]]) -> None:
        for cell, m, o in done:
            out.setdefault((cell, m), []).append(o)
            if o.status == "skipped":
                progress.console.print(f"{cell} {m}: seed {o.seed} already finished, skipped")

    with make_progress() as progress:
        bars = [progress.add_task(label(g), total=sum(per_seed(c) for c, _, _ in g))
                for g in groups]
        try:
            if jobs <= 1 or len(groups) <= 1 or job is None:
                for g, bar in zip(groups, bars):
                    collect(progress, train(g, lambda k, bar=bar: progress.advance(bar, k),
                                            lambda msg: progress.console.print(
                                                f"divrepro: {msg}")))
                    progress.update(bar, completed=progress.tasks[bar].total)
            else:
                _parallel(groups, bars, progress, jobs, job, collect)
        except KeyboardInterrupt as err:
            raise Interrupted(f"{err or 'stopped'}; run the same command again to resume "
                              "(every ensemble has checkpointed)") from None
    return [(c, m, sorted(o, key=lambda x: x.seed)) for (c, m), o in out.items()]


def _parallel(groups: list[list[tuple[str, str, int]]], bars: list[Any], progress: Progress,
              jobs: int, job: Callable[..., Any], collect: Callable[..., None]) -> None:
    """Run ``job`` for every group in a pool of ``jobs`` spawned processes, forwarding their
    progress and messages to the display."""
    import multiprocessing
    import queue as queues
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    ctx = multiprocessing.get_context("spawn")  # torch and fork do not mix
    with ctx.Manager() as manager, ProcessPoolExecutor(min(jobs, len(groups)),
                                                       mp_context=ctx) as pool:
        q = manager.Queue()
        pending = {pool.submit(job, g, q, i): i for i, g in enumerate(groups)}

        def drain() -> None:
            while True:
                try:
                    i, item = q.get_nowait()
                except queues.Empty:
                    return
                if isinstance(item, str):
                    progress.console.print(f"divrepro: {item}")
                else:
                    progress.advance(bars[i], item)

        while pending:
            finished, _ = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
            drain()
            for f in finished:
                i = pending.pop(f)
                collect(progress, f.result())  # re-raises a worker's error here
                progress.update(bars[i], completed=progress.tasks[bars[i]].total)
        drain()


def resolve_seeds(seeds: int | None, seed: list[int] | None, default: int) -> list[int]:
    """--seeds N (seeds 0..N-1) or the --seed values, each in 0..core/rng.MAX_SEED."""
    from divrepro.core.rng import MAX_SEED

    if seeds is not None and seed:
        raise UserError("give either --seeds N or --seed K (repeatable), not both")
    if seed:
        if any(not 0 <= s <= MAX_SEED for s in seed):
            raise UserError(f"--seed values must be integers from 0 to {MAX_SEED:,}")
        return sorted(set(seed))
    n = default if seeds is None else seeds
    if not 1 <= n <= MAX_SEED + 1:
        raise UserError(f"--seeds must be from 1 to {MAX_SEED + 1:,}, got {n}")
    return list(range(n))


CheckCells = Callable[[list[tuple[str, str]], Any], None]
TIMEOUTS = ("bootstrap", "terminal")


def timeouts_terminal(timeouts: str) -> bool:
    """``--timeouts``: True for ``terminal`` (a time-out is a terminal state)."""
    if timeouts not in TIMEOUTS:
        raise UserError(f"unknown --timeouts {timeouts!r}; choose bootstrap or terminal")
    return timeouts == "terminal"


def gridworld_selection(
    cells: SimpleNamespace, run: SimpleNamespace, batch: bool = True,
    check: CheckCells | None = None,
) -> tuple[list[str], list[str], list[int], Any]:
    """Validate the gridworld filters (options.GRID_CELLS, options.run_options) and build its
    options once; ``check(pairs, options)`` (a tuning grid's values) runs before any run
    directory is made; refuse conflicting run directories before any training.

    Returns (cells, methods, seeds, GridworldOptions).
    """
    from divrepro.sections.gridworld import SECTION, GridworldOptions

    names = SECTION.select(cells.size, cells.reward)
    methods = choose("--method", cells.method, SECTION.methods, list(SECTION.default_methods))
    check_budget(run.budget)
    check_steps(run.steps)
    opts = GridworldOptions(obs=cells.obs, timeout_terminal=timeouts_terminal(cells.timeouts),
                            preset=cells.preset)
    seed_list = resolve_seeds(run.seeds, run.seed, SECTION.default_seeds)
    if check is not None:
        check([(c, m) for c in names for m in methods], opts)
    SECTION.check_runs(run.runs_dir, [(c, m) for c in names for m in methods], seed_list,
                       run.budget, run.steps, opts, batch=batch)
    return names, methods, seed_list, opts


def named_selection(
    section_name: str, flag: str, cells: SimpleNamespace, run: SimpleNamespace,
    options: Any = None, check: CheckCells | None = None,
) -> tuple[list[tuple[str, str]], list[int]]:
    """Validate the filters of a section whose cells are names (MuJoCo tasks, Atari games):
    ``cells`` from options.named_cells, ``run`` from options.run_options, ``options`` the
    section's (its defaults if None)."""
    from divrepro.core.device import resolve_device
    from divrepro.sections import SECTIONS

    section = SECTIONS[section_name]
    names = choose(flag, cells.names, section.cell_names,  # type: ignore[attr-defined]
                   list(section.default_cells))  # type: ignore[attr-defined]
    methods = choose("--method", cells.method, section.methods, list(section.default_methods))
    check_budget(run.budget)
    check_steps(run.steps)
    seed_list = resolve_seeds(run.seeds, run.seed, section.default_seeds)
    resolve_device(cells.device)
    pairs = [(c, m) for c in names for m in methods]
    if check is not None:
        check(pairs, section.options(options))
    section.check_runs(run.runs_dir, pairs, seed_list, run.budget, run.steps, options)
    return pairs, seed_list
