"""The ``divrepro`` command line."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from divrepro import __version__
from divrepro.cli.bench import bench_app
from divrepro.cli.common import (
    console,
    gridworld_selection,
    named_selection,
    train_cells,
)
from divrepro.cli.sweep import sweep_app
from divrepro.core.errors import Interrupted, UserError
from divrepro.runs import SeedOutcome

app = typer.Typer(
    help="Reproduce Hong et al. (NeurIPS 2018), Diversity-Driven Exploration for Deep RL.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

app.add_typer(bench_app, name="bench")
app.add_typer(sweep_app, name="sweep")


def version_callback(value: bool) -> None:
    if value:
        print(f"divrepro {__version__}")
        raise typer.Exit()


@app.callback()
def root(
    version: Annotated[
        bool, typer.Option("--version", callback=version_callback, is_eager=True,
                           help="Show the version and exit.")
    ] = False,
) -> None:
    """Reproduce Hong et al. (NeurIPS 2018), Diversity-Driven Exploration for Deep RL."""


@app.command()
def gridworld(
    size: Annotated[list[int] | None, typer.Option(
        help="Grid side length, repeatable. [default: 50, 100 and 200]")] = None,
    reward: Annotated[str, typer.Option(help="sparse, deceptive or both.")] = "both",
    method: Annotated[list[str] | None, typer.Option(
        help="dqn, noisy-dqn, div-dqn or div-dqn-linear; repeatable. "
             "[default: dqn, noisy-dqn, div-dqn]")] = None,
    seeds: Annotated[int | None, typer.Option(
        help="Run seeds 0..N-1. [default: 5]")] = None,
    seed: Annotated[list[int] | None, typer.Option(
        help="Run this seed; repeatable (instead of --seeds).")] = None,
    budget: Annotated[str, typer.Option(help="Named budget: smoke or paper.")] = "paper",
    steps: Annotated[int | None, typer.Option(
        help="Env steps per seed; overrides the budget's.")] = None,
    runs_dir: Annotated[Path, typer.Option(help="Where run directories go.")] = Path("runs"),
    batch: Annotated[bool, typer.Option(
        help="Train the seeds of a cell together as one ensemble.")] = True,
    checkpoint_every: Annotated[int, typer.Option(
        help="Checkpoint every N env steps; a rerun resumes from the last one.")] = 10_000,
    obs: Annotated[str, typer.Option(
        help="Network input: scaled (coordinates in [-1, 1]) or raw (0..size-1; ablation).")
    ] = "scaled",
) -> None:
    """Table 1 / Fig. 2: DQN, Noisy-DQN and Div-DQN on the huge gridworld (Sec. 4.2)."""
    from divrepro.paper import TABLE1
    from divrepro.sections.base import run_cell
    from divrepro.sections.gridworld import SECTION, parse_cell

    if checkpoint_every < 1:
        raise UserError(f"--checkpoint-every must be at least 1, got {checkpoint_every}")
    cells, methods, seed_list, options = gridworld_selection(
        size, reward, method, seeds, seed, budget, steps, runs_dir, obs)

    def train(c: str, m: str, on_steps: Callable[[int], None],
              log: Callable[[str], None]) -> list[SeedOutcome]:
        return run_cell(SECTION, runs_dir, c, m, seed_list, budget, steps, batch=batch,
                        on_steps=on_steps, checkpoint_every=checkpoint_every, log=log, **options)

    done = train_cells([(c, m) for c in cells for m in methods], len(seed_list),
                       lambda c: SECTION.resolve_steps(budget, c, steps), train)
    results = [(*parse_cell(c), m, out) for c, m, out in done]

    table = Table(title="Average return over the last ten episodes (mean over seeds)")
    for col in ("setting", "method", "seeds", "ours", "paper"):
        table.add_column(col)
    import numpy as np

    for r, s, m, outcomes in results:
        vals = [o.last10 for o in outcomes if o.last10 is not None]
        ours = f"{np.mean(vals):.3f} ± {np.std(vals):.3f}" if vals else "-"
        paper = TABLE1.get((r, s, m))
        table.add_row(f"{r} {s}x{s}", m, str(len(vals)), ours,
                      "-" if paper is None else f"{paper:.3f}")
    Console().print(table)


@app.command()
def mujoco(
    task: Annotated[list[str] | None, typer.Option(
        help="HalfCheetah, Humanoid, Pusher, Thrower, Striker, SparseReacher or "
             "SparseHalfCheetah; repeatable. [default: SparseHalfCheetah, SparseReacher]")] = None,
    method: Annotated[list[str] | None, typer.Option(
        help="ddpg-ou, ddpg-param, ddpg-div-linear or ddpg-div-dis; repeatable. "
             "[default: all four]")] = None,
    seeds: Annotated[int | None, typer.Option(help="Run seeds 0..N-1. [default: 3]")] = None,
    seed: Annotated[list[int] | None, typer.Option(help="Explicit seed; repeatable.")] = None,
    budget: Annotated[str, typer.Option(help="Named budget: smoke or paper.")] = "paper",
    steps: Annotated[int | None, typer.Option(help="Env steps per seed (overrides).")] = None,
    runs_dir: Annotated[Path, typer.Option(help="Where run directories go.")] = Path("runs"),
    checkpoint_every: Annotated[int, typer.Option(
        help="Checkpoint every N env steps; a rerun resumes from the last one.")] = 10_000,
    device: Annotated[str, typer.Option(
        help="Where the networks run: auto (CUDA if torch sees a GPU), cpu or cuda.")] = "auto",
) -> None:
    """Fig. 5: DDPG with OU noise, parameter noise and Div-DDPG on MuJoCo tasks (Sec. 4.4)."""
    from divrepro.sections import mujoco as mj

    cells, seed_list = named_selection("mujoco", "--task", task, method, seeds, seed, budget,
                                       steps, runs_dir, device)
    table = Table(title="Average return over the last ten episodes")
    for col in ("task", "method", "seeds", "mean last-10 return"):
        table.add_column(col)

    def train(t: str, m: str, on_steps: Callable[[int], None],
              log: Callable[[str], None]) -> list[SeedOutcome]:
        return mj.run_cell(runs_dir, t, m, seed_list, budget, steps, on_steps=on_steps,
                           checkpoint_every=checkpoint_every, device=device, log=log)

    per_seed = lambda t: mj.SECTION.resolve_steps(budget, t, steps)  # noqa: E731
    for t, m, out in train_cells(cells, len(seed_list), per_seed, train):
        vals = [o.last10 for o in out if o.last10 is not None]
        mean = f"{sum(vals) / len(vals):.2f}" if vals else "-"
        table.add_row(t, m, str(len(vals)), mean)
    Console().print(table)


@app.command()
def report(
    runs_dir: Annotated[list[Path] | None, typer.Option(
        help="Runs directory to read; repeatable (the runs of all are combined). "
             "[default: runs]")] = None,
    out: Annotated[Path, typer.Option(help="Report directory to write.")] = Path("report"),
    pages: Annotated[bool, typer.Option(
        help="Also write index.html and README.md (--no-pages: only tables/ and figures/).")
    ] = True,
) -> None:
    """Tables and figures of every section found: Table 1, Figs. 2-5 layouts, final scores, IQM."""
    from divrepro.report.build import build_report

    written = build_report(runs_dir or [Path("runs")], out, pages)
    where = f" (open {out / 'index.html'})" if pages else ""
    console.print(f"wrote {len(written)} files to {out}/{where}")


@app.command()
def export(
    runs_dir: Annotated[Path, typer.Option(help="Runs directory to read.")] = Path("runs"),
    out: Annotated[Path, typer.Option(help="Where the compact copy goes.")] = Path("results"),
) -> None:
    """Copy finished runs in compact form (gzipped CSV, compressed visits) for committing."""
    from divrepro.report.export import export_runs

    n = export_runs(runs_dir, out)
    console.print(f"exported {n} runs to {out}/")


@app.command()
def atari(
    game: Annotated[list[str] | None, typer.Option(
        help="Freeway, Venture, MontezumaRevenge, Alien, Qbert, Frostbite, Enduro or BankHeist; "
             "repeatable. [default: Freeway]")] = None,
    method: Annotated[list[str] | None, typer.Option(
        help="dqn, noisy-dqn, curiosity-dqn, div-dqn-linear, div-dqn-dis, a2c, noisy-a2c, "
             "curiosity-a2c, div-a2c-pro or div-a2c-rea; repeatable. [default: div-dqn-dis]")
    ] = None,
    seeds: Annotated[int | None, typer.Option(help="Run seeds 0..N-1. [default: 3]")] = None,
    seed: Annotated[list[int] | None, typer.Option(help="Explicit seed; repeatable.")] = None,
    budget: Annotated[str, typer.Option(
        help="Named budget: smoke (500 agent steps) or paper (10M agent steps = 40M frames)."
    )] = "paper",
    steps: Annotated[int | None, typer.Option(help="Agent steps per seed (overrides).")] = None,
    device: Annotated[str, typer.Option(
        help="Where the networks run: auto (CUDA if torch sees a GPU), cpu or cuda.")] = "auto",
    replay_size: Annotated[int | None, typer.Option(
        help="DQN replay capacity in transitions (1M = about 7.1 GB). [default: 1,000,000]")
    ] = None,
    runs_dir: Annotated[Path, typer.Option(help="Where run directories go.")] = Path("runs"),
    checkpoint_every: Annotated[int, typer.Option(
        help="Checkpoint every N agent steps; a rerun resumes from the last one.")] = 250_000,
) -> None:
    """Figs. 3 and 4: the DQN and A2C families on the Atari games (Sec. 4.3)."""
    from divrepro.sections import atari as ar

    if replay_size is not None and replay_size < 1_000:
        raise UserError(f"--replay-size must be at least 1000, got {replay_size}")
    if checkpoint_every < 1:
        raise UserError(f"--checkpoint-every must be at least 1, got {checkpoint_every}")
    options = {} if replay_size is None else {"replay_size": replay_size}
    cells, seed_list = named_selection("atari", "--game", game, method, seeds, seed, budget,
                                       steps, runs_dir, device, options)
    table = Table(title="Average (unclipped) return over the last ten training episodes")
    for col in ("game", "method", "seeds", "mean last-10 return"):
        table.add_column(col)

    def train(g: str, m: str, on_steps: Callable[[int], None],
              log: Callable[[str], None]) -> list[SeedOutcome]:
        return ar.run_cell(runs_dir, g, m, seed_list, budget, steps, on_steps=on_steps,
                           checkpoint_every=checkpoint_every, device=device,
                           replay_size=replay_size, log=log)

    per_seed = ar.SECTION.resolve_steps(budget, "Freeway", steps)
    for g, m, out in train_cells(cells, len(seed_list), lambda g: per_seed, train):
        vals = [o.last10 for o in out if o.last10 is not None]
        mean = f"{sum(vals) / len(vals):.1f}" if vals else "- (no episode ended)"
        table.add_row(g, m, str(len(out)), mean)
    Console().print(table)


def main() -> None:
    """Entry point: every user error is one line on stderr and a non-zero exit."""
    try:
        code = app(standalone_mode=False)
    except Interrupted as err:
        print(f"divrepro: interrupted: {err}", file=sys.stderr)
        sys.exit(130)
    except UserError as err:
        print(f"divrepro: error: {err}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt as err:
        detail = f" ({err})" if str(err) else ""
        print(f"divrepro: interrupted{detail}; run the same command again to resume",
              file=sys.stderr)
        sys.exit(130)
    except Exception as err:
        # Typer may vendor its own click, so recognise click's errors by shape, not class.
        if type(err).__name__ == "Abort":
            print("divrepro: interrupted", file=sys.stderr)
            sys.exit(130)
        if hasattr(err, "format_message") and hasattr(err, "exit_code"):
            message = " ".join(err.format_message().split())
            print(f"divrepro: error: {message}", file=sys.stderr)
            sys.exit(err.exit_code or 2)
        raise
    sys.exit(code if isinstance(code, int) else 0)


if __name__ == "__main__":
    main()
