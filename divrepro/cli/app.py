"""The ``divrepro`` command line."""

from __future__ import annotations

import functools
import inspect
import os
import sys
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from divrepro import __version__
from divrepro.cli.bench import bench_app
from divrepro.cli.common import (
    check_checkpoint_every,
    console,
    gridworld_selection,
    named_selection,
    train_cells,
    train_groups,
)
from divrepro.cli.gap import gap
from divrepro.cli.options import (
    ATARI_GAMES,
    ATARI_METHODS,
    GRID_CELLS,
    MUJOCO_METHODS,
    MUJOCO_OPTIONS,
    MUJOCO_TASKS,
    directory,
    existing_file,
    named_cells,
    run_options,
)
from divrepro.cli.sweep import (
    BUFFER_SIZE_HELP,
    PRECISION_HELP,
    PRIOR_TARGET_HELP,
    PRIOR_TIE_HELP,
    atari_options,
    sweep_app,
)
from divrepro.cli.tune import tune_app
from divrepro.cli.verify import verify
from divrepro.core.errors import Interrupted, UserError
from divrepro.runs import SeedOutcome

app = typer.Typer(
    help="Reproduce Hong et al. (NeurIPS 2018), Diversity-Driven Exploration for Deep RL.",
    no_args_is_help=True, rich_markup_mode=None,
    add_completion=False,
    pretty_exceptions_enable=False,
)

app.add_typer(bench_app, name="bench")
app.add_typer(sweep_app, name="sweep")
app.add_typer(tune_app, name="tune")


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
    numerics: Annotated[str, typer.Option(
        envvar="DIVREPRO_NUMERICS",
        help="native (each library's fastest path on this CPU) or portable (MKL, oneDNN and "
             "ATen capped at AVX2, so runs give the same bits on any x86-64 CPU with AVX2; "
             "REPRODUCE.md, 'Reproducible on any CPU'). Before the command: divrepro "
             "--numerics portable gridworld ...")] = "native",
) -> None:
    """Reproduce Hong et al. (NeurIPS 2018), Diversity-Driven Exploration for Deep RL."""
    from divrepro.core.numerics import apply_mode

    apply_mode(numerics)  # before any command loads torch


@app.command()
@run_options(10, 10_000)
@GRID_CELLS
def gridworld(
    cells: SimpleNamespace,
    run: SimpleNamespace,
    batch: Annotated[bool, typer.Option(
        help="Train as ensembles: the seeds of both grids of a size, DQN and Div-DQN "
             "together (Noisy-DQN beside them), each member equal to its solo run.")] = True,
    jobs: Annotated[int, typer.Option(
        help="Ensembles trained at once, each in a process of its own (one core each); "
             "default: one per CPU core.")] = 0,
) -> None:
    """Table 1 / Fig. 2: DQN, Noisy-DQN and Div-DQN on the huge gridworld (Sec. 4.2)."""
    from divrepro.paper import TABLE1
    from divrepro.sections.base import member_job, plan_members, run_cell, run_members
    from divrepro.sections.gridworld import SECTION, parse_cell

    check_checkpoint_every(run.checkpoint_every)
    names, methods, seed_list, opts = gridworld_selection(cells, run, batch)
    pairs = [(c, m) for c in names for m in methods]
    per_seed = lambda c: SECTION.resolve_steps(run.budget, c, run.steps)  # noqa: E731

    if batch:  # the cells of one size and the methods of one network: one ensemble each
        def train_members(members: list[tuple[str, str, int]], on_steps: Callable[[int], None],
                          log: Callable[[str], None]) -> list[tuple[str, str, SeedOutcome]]:
            return run_members(SECTION, run.runs_dir, members, run.budget, run.steps,
                               options=opts, on_steps=on_steps,
                               checkpoint_every=run.checkpoint_every, log=log)

        groups = plan_members(SECTION, pairs, seed_list, run.budget, run.steps, opts)
        if jobs < 0:
            raise UserError(f"--jobs must be at least 1 (0: one per CPU core), got {jobs}")
        job = functools.partial(member_job, SECTION.name, run.runs_dir, run.budget, run.steps,
                                opts, run.checkpoint_every)
        trained = dict(((c, m), out) for c, m, out in train_groups(
            groups, per_seed, train_members, jobs or (os.cpu_count() or 1), job))
        done = [(c, m, trained[(c, m)]) for c, m in pairs]
    else:
        def train(c: str, m: str, on_steps: Callable[[int], None],
                  log: Callable[[str], None]) -> list[SeedOutcome]:
            return run_cell(SECTION, run.runs_dir, c, m, seed_list, run.budget, run.steps,
                            options=opts, batch=batch, on_steps=on_steps,
                            checkpoint_every=run.checkpoint_every, log=log)

        done = train_cells(pairs, len(seed_list), per_seed, train)
    results = [(*parse_cell(c), m, out) for c, m, out in done]

    from divrepro.envs.gridworld import default_max_steps
    from divrepro.stats import mean_sd

    table = Table(title="Average return over the last ten episodes: mean ± sd over seeds "
                        "(sample sd, ddof 1, as in the report)")
    for col in ("setting", "method", "seeds", "ours", "paper"):
        table.add_column(col)
    for r, s, m, outcomes in results:
        vals = [o.last10 for o in outcomes if o.last10 is not None]
        mean, sd = mean_sd(vals)
        ours = f"{mean:.3f}" + ("" if sd != sd else f" ± {sd:.3f}")
        if not vals:
            budget = SECTION.resolve_steps(run.budget, f"{r}-{s}", run.steps)
            ours = (f"- (no episode finished: the time limit is {default_max_steps(s):,} "
                    f"steps, the budget {budget:,})")
        paper = TABLE1.get((r, s, m))
        table.add_row(f"{r} {s}x{s}", m, f"{len(vals)} of {len(outcomes)}", ours,
                      "-" if paper is None else f"{paper:.3f}")
    Console().print(table)
    console.print(f"per-seed logs: {run.runs_dir}/gridworld/<setting>/<method>/seed-<k>/"
                  "progress.csv")


@app.command()
@run_options(3, 10_000)
@named_cells("--task", MUJOCO_TASKS, MUJOCO_METHODS, device="auto")
@MUJOCO_OPTIONS
def mujoco(cells: SimpleNamespace, run: SimpleNamespace, section: SimpleNamespace) -> None:
    """Fig. 5: DDPG with OU noise, parameter noise and Div-DDPG on MuJoCo tasks (Sec. 4.4)."""
    from divrepro.sections.mujoco import MujocoOptions

    train_named("mujoco", "--task", cells, run, "Average return over the last ten episodes",
                "{:.2f}", MujocoOptions(**vars(section)))


def train_named(section_name: str, flag: str, cells: SimpleNamespace, run: SimpleNamespace,
                title: str, fmt: str, options: object = None) -> None:
    """Train every (name, method) cell of a section whose cells are names; print last-10 means.
    ``options``: the section's options, built once (None: its defaults)."""
    from divrepro.sections import SECTIONS
    from divrepro.sections.base import run_cell

    section = SECTIONS[section_name]
    check_checkpoint_every(run.checkpoint_every)
    pairs, seed_list = named_selection(section_name, flag, cells, run, options)

    def train(name: str, m: str, on_steps: Callable[[int], None],
              log: Callable[[str], None]) -> list[SeedOutcome]:
        return run_cell(section, run.runs_dir, name, m, seed_list, run.budget, run.steps,
                        options=options, on_steps=on_steps,
                        checkpoint_every=run.checkpoint_every, device=cells.device, log=log)

    table = Table(title=title)
    for col in (flag.lstrip("-"), "method", "seeds", "mean last-10 return"):
        table.add_column(col)
    per_seed = lambda name: section.resolve_steps(run.budget, name, run.steps)  # noqa: E731
    for name, m, out in train_cells(pairs, len(seed_list), per_seed, train):
        vals = [o.last10 for o in out if o.last10 is not None]
        mean = fmt.format(sum(vals) / len(vals)) if vals else (
            "- (no episode finished within the budget)")
        table.add_row(name, m, f"{len(vals)} of {len(out)}", mean)
    Console().print(table)
    console.print(f"per-seed logs: {run.runs_dir}/{section_name}/<{flag.lstrip('-')}>/<method>/"
                  "seed-<k>/progress.csv")


@app.command()
def report(
    runs_dir: Annotated[list[Path] | None, typer.Option(
        parser=directory, help="Runs directory to read; repeatable (the runs of all are combined). "
             "[default: runs]")] = None,
    out: Annotated[Path, typer.Option(help="Report directory to write.",
                                      parser=directory)] = Path("report"),
    pages: Annotated[bool, typer.Option(
        help="Also write index.html and README.md (--no-pages: only tables/ and figures/).")
    ] = True,
    references: Annotated[Path | None, typer.Option(
        parser=existing_file, help="JSON of scripts/reference_returns.py: the do-nothing policy's "
                               "mean return is drawn on the MuJoCo panels of its tasks and "
                               "each dense claim counts the seeds above it.")] = None,
) -> None:
    """Tables and figures of every section found: Table 1, Figs. 2-5 layouts, final scores, IQM."""
    from divrepro.report.build import build_report

    written = build_report(runs_dir or [Path("runs")], out, pages, references=references)
    where = f" (open {out / 'index.html'})" if pages else ""
    console.print(f"wrote {len(written)} files to {out}/{where}")


@app.command()
def export(
    runs_dir: Annotated[Path, typer.Option(help="Runs directory to read.",
                                           parser=directory)] = Path("runs"),
    out: Annotated[Path, typer.Option(help="Where the compact copy goes.",
                                      parser=directory)] = Path("results"),
) -> None:
    """Copy finished runs in compact form (gzipped CSV, compressed visits) for committing."""
    from divrepro.report.export import export_runs

    n = export_runs(runs_dir, out)
    console.print(f"exported {n} runs to {out}/")


@app.command()
@run_options(3, 250_000, unit="agent")
@named_cells("--game", ATARI_GAMES, ATARI_METHODS, device="auto")
def atari(
    cells: SimpleNamespace,
    run: SimpleNamespace,
    buffer_size: Annotated[int | None, typer.Option(
        "--buffer-size", "--replay-size", help=BUFFER_SIZE_HELP)] = None,
    prior_target: Annotated[str | None, typer.Option(help=PRIOR_TARGET_HELP)] = None,
    precision: Annotated[str | None, typer.Option(help=PRECISION_HELP)] = None,
    prior_tie: Annotated[str | None, typer.Option(help=PRIOR_TIE_HELP)] = None,
) -> None:
    """Figs. 3 and 4: the DQN and A2C families on the Atari games (Sec. 4.3)."""
    train_named("atari", "--game", cells, run,
                "Average (unclipped) return over the last ten training episodes", "{:.1f}",
                atari_options(buffer_size, prior_target, precision, cells.device, prior_tie))


def full_summaries(group: typer.Typer) -> None:
    """Each command's line in ``--help`` is its docstring's whole first paragraph: click would
    cut it at the first period ("Table 1 / Fig.") or after 45 characters."""
    for info in group.registered_commands:
        doc = info.callback.__doc__ if info.callback is not None else None
        if info.short_help is None and doc:
            info.short_help = " ".join(inspect.cleandoc(doc).split("\n\n")[0].split())
    for sub in group.registered_groups:
        if sub.typer_instance is not None:
            full_summaries(sub.typer_instance)


app.command()(verify)
app.command()(gap)
full_summaries(app)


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
    if code == 130:  # Typer turns a Ctrl-C it catches into exit code 130, silently
        print("divrepro: interrupted; every file already written is complete (each is written "
              "whole or not at all); run the same command again to finish", file=sys.stderr)
    sys.exit(code if isinstance(code, int) else 0)


if __name__ == "__main__":
    main()
