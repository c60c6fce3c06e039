"""``divrepro sweep``: whole sections, resumable, locked, local or on Ray."""

from __future__ import annotations

import sys
from types import SimpleNamespace
from typing import Annotated, Any

import typer

from divrepro.cli.common import (
    check_checkpoint_every,
    console,
    gridworld_selection,
    make_progress,
    named_selection,
)
from divrepro.cli.options import (
    ATARI_GAMES,
    ATARI_METHODS,
    GRID_CELLS,
    LAUNCH,
    MUJOCO_METHODS,
    MUJOCO_OPTIONS,
    MUJOCO_TASKS,
    named_cells,
    run_options,
)
from divrepro.core.errors import UserError

PRIOR_TARGET_HELP = ("Div-A2C's prior pi' in Eq. (7): soft (its softmax policy, as the paper "
                     "writes the KL) or argmax (a one-hot of its greedy action, as the authors' "
                     "code); REPRODUCE.md says why soft is the default. [default: soft]")

PRIOR_TIE_HELP = ("Div-A2C's Eq. (9) when every prior has the same P(pi'), as on a sparse game "
                  "before any point: worst (each prior counts as the worst: weight 1, the term "
                  "pushes away from all) or middle (each counts as average: proactive weight 0, "
                  "reactive 0.5; round 1's). Recorded in config.json. [default: worst]")

BUFFER_SIZE_HELP = ("The DQN family's replay capacity in transitions (1M = about 7.1 GB); "
                    "--replay-size is an alias. [default: 1,000,000]")

PRECISION_HELP = ("fp32, or bf16: the networks' training passes under bfloat16 autocast "
                  "(weights and optimiser state stay float32; AMX on this CPU, tensor cores on "
                  "a GPU). [default: fp32]")

sweep_app = typer.Typer(help="Run a whole section's grid: resumable, locked, parallel.",
                        no_args_is_help=True, rich_markup_mode=None)
SHARED = "Shared runs directory."


@sweep_app.command("gridworld")
@LAUNCH
@run_options(10, 10_000, runs_help=SHARED)
@GRID_CELLS
def sweep_gridworld(cells: SimpleNamespace, run: SimpleNamespace,
                    launch: SimpleNamespace) -> None:
    """Every cell of Table 1: finished runs skipped, partial ones resumed, in parallel."""
    from divrepro.launch import section_tasks

    check_sweep_args(launch, run.checkpoint_every)
    names, methods, seed_list, opts = gridworld_selection(cells, run)
    tasks = section_tasks("gridworld", [(c, m) for c in names for m in methods], seed_list,
                          run.budget, run.steps, run.runs_dir.resolve(), run.checkpoint_every,
                          options=opts)
    run_sweep("gridworld", tasks, launch)


@sweep_app.command("mujoco")
@LAUNCH
@run_options(3, 10_000, runs_help=SHARED)
@named_cells("--task", MUJOCO_TASKS, MUJOCO_METHODS, device="cpu")
@MUJOCO_OPTIONS
def sweep_mujoco(cells: SimpleNamespace, run: SimpleNamespace, launch: SimpleNamespace,
                 section: SimpleNamespace) -> None:
    """Every (task, method) cell of Fig. 5 that exists: skipped, resumed or trained."""
    from divrepro.launch import section_tasks
    from divrepro.sections.mujoco import MujocoOptions

    check_sweep_args(launch, run.checkpoint_every)
    opts = MujocoOptions(**vars(section))
    pairs, seed_list = named_selection("mujoco", "--task", cells, run, opts)
    run_sweep("mujoco", section_tasks("mujoco", pairs, seed_list, run.budget, run.steps,
                                      run.runs_dir.resolve(), run.checkpoint_every, cells.device,
                                      opts), launch)


@sweep_app.command("atari")
@LAUNCH
@run_options(3, 250_000, unit="agent", runs_help=SHARED)
@named_cells("--game", ATARI_GAMES, ATARI_METHODS, device="cpu")
def sweep_atari(
    cells: SimpleNamespace,
    run: SimpleNamespace,
    launch: SimpleNamespace,
    buffer_size: Annotated[int | None, typer.Option(
        "--buffer-size", "--replay-size", help=BUFFER_SIZE_HELP)] = None,
    prior_target: Annotated[str | None, typer.Option(help=PRIOR_TARGET_HELP)] = None,
    precision: Annotated[str | None, typer.Option(help=PRECISION_HELP)] = None,
    prior_tie: Annotated[str | None, typer.Option(help=PRIOR_TIE_HELP)] = None,
) -> None:
    """Every (game, method) cell of Figs. 3-4 asked for: skipped, resumed or trained."""
    from divrepro.launch import section_tasks

    check_sweep_args(launch, run.checkpoint_every)
    options = atari_options(buffer_size, prior_target, precision, cells.device, prior_tie)
    pairs, seed_list = named_selection("atari", "--game", cells, run, options)
    run_sweep("atari", section_tasks("atari", pairs, seed_list, run.budget, run.steps,
                                     run.runs_dir.resolve(), run.checkpoint_every, cells.device,
                                     options), launch)


def atari_options(buffer_size: int | None, prior_target: str | None,
                  precision: str | None = None, device: str = "cpu",
                  prior_tie: str | None = None) -> Any:
    """``divrepro atari``'s --buffer-size, --prior-target, --prior-tie and --precision as the
    section's
    AtariOptions (validated there, once). ``device`` (--device) only decides whether bf16
    warns."""
    from divrepro.core.device import resolve_device
    from divrepro.core.precision import cpu_has_native_bf16
    from divrepro.sections.atari import AtariOptions

    opts = AtariOptions(buffer_size=buffer_size, prior_target=prior_target, precision=precision,
                        prior_tie=prior_tie)
    on_cpu = device == "cpu" or (device == "auto" and resolve_device("auto").type == "cpu")
    if precision == "bf16" and on_cpu and not cpu_has_native_bf16():
        print("divrepro: warning: this CPU has no bf16 instructions (avx512_bf16 or AMX), so "
              "--precision bf16 runs several times slower than fp32 on it; it pays on a GPU "
              "or a CPU with them", file=sys.stderr)
    return opts


def check_sweep_args(launch: SimpleNamespace, checkpoint_every: int) -> None:
    if launch.launcher not in ("local", "ray"):
        raise UserError(f"unknown --launcher {launch.launcher!r}; choose local or ray")
    check_checkpoint_every(checkpoint_every)
    if launch.workers < 1:
        raise UserError(f"--workers must be at least 1, got {launch.workers}")
    if not launch.cpus_per_task > 0 or not launch.gpus_per_task >= 0:
        raise UserError(f"--cpus-per-task must be positive and --gpus-per-task at least 0, "
                        f"got {launch.cpus_per_task} and {launch.gpus_per_task}")


def run_sweep(section: str, tasks: list, launch: SimpleNamespace) -> None:
    """One overall progress bar over every cell's env steps; a line per finished cell."""
    from divrepro.launch import run_local, run_ray

    per_task = {t.name: 0 for t in tasks}
    totals = {t.name: t.total_steps() for t in tasks}
    with make_progress() as progress:
        bar = progress.add_task(f"sweep {section} ({len(tasks)} cells)", total=sum(totals.values()))

        def report(kind: str, payload: object) -> None:
            if kind == "steps":
                name, k = payload  # type: ignore[misc]
                per_task[name] += k
            elif kind == "done":
                task = payload["task"]  # type: ignore[index]
                name = f"{task['cell']} {task['method']}"
                statuses = sorted({s for _, s, _ in payload["outcomes"]})  # type: ignore[index]
                if "busy" not in statuses:
                    per_task[name] = totals[name]
                progress.console.print(f"{name}: {', '.join(statuses)}")
            elif kind == "busy":
                progress.console.print(f"waiting for cells another process holds: {payload}")
            progress.update(bar, completed=sum(per_task.values()))

        if launch.launcher == "local":
            results = run_local(tasks, launch.workers, report)
        else:
            results = run_ray(tasks, launch.address, launch.workers, launch.cpus_per_task,
                              launch.gpus_per_task, report)
    trained = sum(s == "trained" for r in results for _, s, _ in r["outcomes"])
    skipped = sum(s == "skipped" for r in results for _, s, _ in r["outcomes"])
    console.print(f"sweep finished: {trained} runs trained, {skipped} already finished")
