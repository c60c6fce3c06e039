"""``divrepro sweep``: whole sections, resumable, locked, local or on Ray."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from divrepro.cli_common import (
    check_budget,
    check_steps,
    choose,
    console,
    gridworld_selection,
    make_progress,
    resolve_seeds,
)
from divrepro.device import resolve_device
from divrepro.errors import UserError

sweep_app = typer.Typer(help="Run a whole section's grid: resumable, locked, parallel.",
                        no_args_is_help=True)


@sweep_app.command("gridworld")
def sweep_gridworld(
    size: Annotated[list[int] | None, typer.Option(
        help="Grid side length, repeatable. [default: 50, 100 and 200]")] = None,
    reward: Annotated[str, typer.Option(help="sparse, deceptive or both.")] = "both",
    method: Annotated[list[str] | None, typer.Option(
        help="Repeatable. [default: dqn, noisy-dqn, div-dqn]")] = None,
    seeds: Annotated[int | None, typer.Option(help="Run seeds 0..N-1. [default: 5]")] = None,
    seed: Annotated[list[int] | None, typer.Option(help="Explicit seed; repeatable.")] = None,
    budget: Annotated[str, typer.Option(help="Named budget: smoke or paper.")] = "paper",
    steps: Annotated[int | None, typer.Option(help="Env steps per seed (overrides).")] = None,
    runs_dir: Annotated[Path, typer.Option(help="Shared runs directory.")] = Path("runs"),
    workers: Annotated[int, typer.Option(help="Cells trained at once.")] = 2,
    launcher: Annotated[str, typer.Option(help="local (process pool) or ray.")] = "local",
    address: Annotated[str | None, typer.Option(
        help="Ray cluster address (ray launcher); default: start a local cluster.")] = None,
    cpus_per_task: Annotated[float, typer.Option(help="Ray CPUs per cell.")] = 1.0,
    gpus_per_task: Annotated[float, typer.Option(help="Ray GPUs per cell.")] = 0.0,
    checkpoint_every: Annotated[int, typer.Option(
        help="Checkpoint every N env steps.")] = 10_000,
) -> None:
    """Every cell of Table 1: finished runs skipped, partial ones resumed, in parallel."""
    from divrepro.sweep import gridworld_tasks

    check_sweep_args(launcher, workers, checkpoint_every)
    sizes, rewards, methods, seed_list = gridworld_selection(
        size, reward, method, seeds, seed, budget, steps, runs_dir)
    tasks = gridworld_tasks(sizes, rewards, methods, seed_list, budget, steps,
                            runs_dir.resolve(), checkpoint_every)

    run_sweep("gridworld", tasks, launcher, address, workers, cpus_per_task, gpus_per_task)


@sweep_app.command("mujoco")
def sweep_mujoco(
    task: Annotated[list[str] | None, typer.Option(
        help="Repeatable. [default: SparseHalfCheetah, SparseReacher]")] = None,
    method: Annotated[list[str] | None, typer.Option(
        help="Repeatable. [default: all four DDPG methods]")] = None,
    seeds: Annotated[int | None, typer.Option(help="Run seeds 0..N-1. [default: 3]")] = None,
    seed: Annotated[list[int] | None, typer.Option(help="Explicit seed; repeatable.")] = None,
    budget: Annotated[str, typer.Option(help="Named budget: smoke or paper.")] = "paper",
    steps: Annotated[int | None, typer.Option(help="Env steps per seed (overrides).")] = None,
    runs_dir: Annotated[Path, typer.Option(help="Shared runs directory.")] = Path("runs"),
    workers: Annotated[int, typer.Option(help="Cells trained at once.")] = 2,
    launcher: Annotated[str, typer.Option(help="local (process pool) or ray.")] = "local",
    address: Annotated[str | None, typer.Option(
        help="Ray cluster address (ray launcher); default: start a local cluster.")] = None,
    cpus_per_task: Annotated[float, typer.Option(help="Ray CPUs per cell.")] = 1.0,
    gpus_per_task: Annotated[float, typer.Option(help="Ray GPUs per cell.")] = 0.0,
    checkpoint_every: Annotated[int, typer.Option(
        help="Checkpoint every N env steps.")] = 10_000,
    device: Annotated[str, typer.Option(
        help="Networks on: cpu, cuda or auto (CUDA if torch sees a GPU).")] = "cpu",
) -> None:
    """Every (task, method) cell of Fig. 5 that exists: skipped, resumed or trained."""
    from divrepro import mujoco as mj
    from divrepro.ddpg import METHODS
    from divrepro.runs import check_writable
    from divrepro.sweep import mujoco_tasks

    tasks = choose("--task", task, mj.TASKS, ["SparseHalfCheetah", "SparseReacher"])
    methods = choose("--method", method, METHODS, list(METHODS))
    check_budget(budget)
    check_sweep_args(launcher, workers, checkpoint_every)
    check_steps(steps)
    seed_list = resolve_seeds(seeds, seed, 3)
    resolve_device(device)
    check_writable(runs_dir)
    run_sweep("mujoco", mujoco_tasks(tasks, methods, seed_list, budget, steps,
                                     runs_dir.resolve(), checkpoint_every, device),
              launcher, address, workers, cpus_per_task, gpus_per_task)


def check_sweep_args(launcher: str, workers: int, checkpoint_every: int) -> None:
    if launcher not in ("local", "ray"):
        raise UserError(f"unknown --launcher {launcher!r}; choose local or ray")
    if workers < 1 or checkpoint_every < 1:
        raise UserError("--workers and --checkpoint-every must be at least 1")


def run_sweep(section: str, tasks: list, launcher: str, address: str | None, workers: int,
              cpus_per_task: float, gpus_per_task: float) -> None:
    """One overall progress bar over every cell's env steps; a line per finished cell."""
    from divrepro.sweep import run_local, run_ray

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
