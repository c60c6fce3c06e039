"""``divrepro sweep``: whole sections, resumable, locked, local or on Ray."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from divrepro.cli.common import (
    Address,
    Budget,
    CheckpointEvery,
    CpusPerTask,
    Device,
    GpusPerTask,
    Launcher,
    Seed,
    Seeds,
    SharedRunsDir,
    Steps,
    Workers,
    console,
    gridworld_selection,
    make_progress,
    named_selection,
)
from divrepro.core.errors import UserError

sweep_app = typer.Typer(help="Run a whole section's grid: resumable, locked, parallel.",
                        no_args_is_help=True)


@sweep_app.command("gridworld")
def sweep_gridworld(
    size: Annotated[list[int] | None, typer.Option(
        help="Grid side length, repeatable. [default: 50, 100 and 200]")] = None,
    reward: Annotated[str, typer.Option(help="sparse, deceptive or both.")] = "both",
    method: Annotated[list[str] | None, typer.Option(
        help="Repeatable. [default: dqn, noisy-dqn, div-dqn]")] = None,
    seeds: Seeds = None,
    seed: Seed = None,
    budget: Budget = "paper",
    steps: Steps = None,
    runs_dir: SharedRunsDir = Path("runs"),
    workers: Workers = 2,
    launcher: Launcher = "local",
    address: Address = None,
    cpus_per_task: CpusPerTask = 1.0,
    gpus_per_task: GpusPerTask = 0.0,
    checkpoint_every: CheckpointEvery = 10_000,
) -> None:
    """Every cell of Table 1: finished runs skipped, partial ones resumed, in parallel."""
    from divrepro.runs.sweep import section_tasks

    check_sweep_args(launcher, workers, checkpoint_every)
    cells, methods, seed_list, options = gridworld_selection(
        size, reward, method, seeds, seed, budget, steps, runs_dir)
    tasks = section_tasks("gridworld", [(c, m) for c in cells for m in methods], seed_list,
                          budget, steps, runs_dir.resolve(), checkpoint_every, options=options)

    run_sweep("gridworld", tasks, launcher, address, workers, cpus_per_task, gpus_per_task)


@sweep_app.command("mujoco")
def sweep_mujoco(
    task: Annotated[list[str] | None, typer.Option(
        help="Repeatable. [default: SparseHalfCheetah, SparseReacher]")] = None,
    method: Annotated[list[str] | None, typer.Option(
        help="Repeatable. [default: all four DDPG methods]")] = None,
    seeds: Seeds = None,
    seed: Seed = None,
    budget: Budget = "paper",
    steps: Steps = None,
    runs_dir: SharedRunsDir = Path("runs"),
    workers: Workers = 2,
    launcher: Launcher = "local",
    address: Address = None,
    cpus_per_task: CpusPerTask = 1.0,
    gpus_per_task: GpusPerTask = 0.0,
    checkpoint_every: CheckpointEvery = 10_000,
    device: Device = "cpu",
) -> None:
    """Every (task, method) cell of Fig. 5 that exists: skipped, resumed or trained."""
    from divrepro.runs.sweep import section_tasks

    check_sweep_args(launcher, workers, checkpoint_every)
    cells, seed_list = named_selection("mujoco", "--task", task, method, seeds, seed, budget,
                                       steps, runs_dir, device)
    run_sweep("mujoco", section_tasks("mujoco", cells, seed_list, budget, steps,
                                      runs_dir.resolve(), checkpoint_every, device),
              launcher, address, workers, cpus_per_task, gpus_per_task)


@sweep_app.command("atari")
def sweep_atari(
    game: Annotated[list[str] | None, typer.Option(
        help="Repeatable, as `divrepro atari`. [default: Freeway]")] = None,
    method: Annotated[list[str] | None, typer.Option(
        help="Repeatable, as `divrepro atari`. [default: div-dqn-dis]")] = None,
    seeds: Seeds = None,
    seed: Seed = None,
    budget: Budget = "paper",
    steps: Steps = None,
    replay_size: Annotated[int | None, typer.Option(
        help="DQN replay capacity in transitions. [default: 1,000,000]")] = None,
    runs_dir: SharedRunsDir = Path("runs"),
    workers: Workers = 2,
    launcher: Launcher = "local",
    address: Address = None,
    cpus_per_task: CpusPerTask = 1.0,
    gpus_per_task: GpusPerTask = 0.0,
    checkpoint_every: CheckpointEvery = 250_000,
    device: Device = "cpu",
) -> None:
    """Every (game, method) cell of Figs. 3-4 asked for: skipped, resumed or trained."""
    from divrepro.runs.sweep import section_tasks

    if replay_size is not None and replay_size < 1_000:
        raise UserError(f"--replay-size must be at least 1000, got {replay_size}")
    check_sweep_args(launcher, workers, checkpoint_every)
    options = {} if replay_size is None else {"replay_size": replay_size}
    cells, seed_list = named_selection("atari", "--game", game, method, seeds, seed, budget,
                                       steps, runs_dir, device, options)
    run_sweep("atari", section_tasks("atari", cells, seed_list, budget, steps,
                                     runs_dir.resolve(), checkpoint_every, device, options),
              launcher, address, workers, cpus_per_task, gpus_per_task)


def check_sweep_args(launcher: str, workers: int, checkpoint_every: int) -> None:
    if launcher not in ("local", "ray"):
        raise UserError(f"unknown --launcher {launcher!r}; choose local or ray")
    if workers < 1 or checkpoint_every < 1:
        raise UserError("--workers and --checkpoint-every must be at least 1")


def run_sweep(section: str, tasks: list, launcher: str, address: str | None, workers: int,
              cpus_per_task: float, gpus_per_task: float) -> None:
    """One overall progress bar over every cell's env steps; a line per finished cell."""
    from divrepro.runs.sweep import run_local, run_ray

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

        if launcher == "local":
            results = run_local(tasks, workers, report)
        else:
            results = run_ray(tasks, address, workers, cpus_per_task, gpus_per_task, report)
    trained = sum(s == "trained" for r in results for _, s, _ in r["outcomes"])
    skipped = sum(s == "skipped" for r in results for _, s, _ in r["outcomes"])
    console.print(f"sweep finished: {trained} runs trained, {skipped} already finished")
