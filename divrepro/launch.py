"""Whole-section sweeps: expand a section's grid into tasks and run them on a launcher.

A task is one cell (its seeds batched) and is idempotent: finished runs are skipped, partial
ones resume from their checkpoints and locked ones are left to their owner. So a sweep can be
rerun, run twice at once, or have a worker killed under it, and each run is trained once.

Launchers: ``local`` (a process pool on this machine) and ``ray`` (one Ray task per cell,
retried by Ray when its worker dies). Both need every worker to see the same runs directory:
on a cluster, put it on a shared filesystem (NFS, Lustre, a mounted bucket with POSIX locks).
"""

from __future__ import annotations

import multiprocessing as mp
import queue as queue_mod
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from divrepro.core.errors import UserError


@dataclass(frozen=True)
class Task:
    section: str  # "gridworld", "mujoco" or "atari"
    cell: str  # "<reward>-<size>" for the gridworld, the task or game name otherwise
    method: str
    seeds: tuple[int, ...]
    budget: str
    steps: int | None
    runs_dir: str
    checkpoint_every: int
    device: str = "cpu"
    options: Any = None  # the section's options (sections/<section>.py), None: its defaults

    @property
    def name(self) -> str:
        return f"{self.cell} {self.method}"

    def total_steps(self) -> int:
        from divrepro.sections import SECTIONS

        section = SECTIONS[self.section]
        return section.resolve_steps(self.budget, self.cell, self.steps) * len(self.seeds)


def section_tasks(section: str, cells: list[tuple[str, str]], seeds: list[int], budget: str,
                  steps: int | None, runs_dir: Path, checkpoint_every: int,
                  device: str = "cpu", options: Any = None) -> list[Task]:
    """One task per (cell, method) of a section, all seeds of a cell in it."""
    return [Task(section, c, m, tuple(seeds), budget, steps, str(runs_dir), checkpoint_every,
                 device, options) for c, m in cells]


def run_task(task: Task, wait_for_lock: bool, progress: Any = None) -> dict[str, Any]:
    """Run one task in this process; returns {"task", "outcomes": [(seed, status, last10)]}."""
    from divrepro.sections import SECTIONS
    from divrepro.sections.base import run_cell

    on_steps = None
    if progress is not None:
        def on_steps(k: int) -> None:
            progress.put((task.name, k))

    outcomes = run_cell(SECTIONS[task.section], Path(task.runs_dir), task.cell, task.method,
                        list(task.seeds), task.budget, task.steps, on_steps=on_steps,
                        options=task.options, checkpoint_every=task.checkpoint_every,
                        wait_for_lock=wait_for_lock, log=lambda msg: None, device=task.device)
    return {"task": dict(vars(task)),
            "outcomes": [(o.seed, o.status, o.last10) for o in outcomes]}


Report = Callable[[str, Any], None]


def _drain(q: Any, report: Report) -> None:
    while True:
        try:
            report("steps", q.get_nowait())
        except (queue_mod.Empty, Exception):
            return


def run_local(tasks: list[Task], workers: int, report: Report) -> list[dict[str, Any]]:
    """Run tasks on a pool of ``workers`` processes (spawned, so torch starts clean)."""
    ctx = mp.get_context("spawn")
    results: list[dict[str, Any]] = []
    with ctx.Manager() as manager, ProcessPoolExecutor(workers, mp_context=ctx) as pool:
        q = manager.Queue()
        for wait_for_lock in (False, True):
            futures = {pool.submit(run_task, t, wait_for_lock, q): t for t in tasks}
            busy: list[Task] = []
            while futures:
                done, _ = wait(list(futures), timeout=0.5, return_when=FIRST_COMPLETED)
                _drain(q, report)
                for fut in done:
                    task = futures.pop(fut)
                    res = fut.result()
                    if any(status == "busy" for _, status, _ in res["outcomes"]):
                        busy.append(task)
                    results.append(res)
                    report("done", res)
            _drain(q, report)
            tasks = busy
            if not tasks:
                break
            report("busy", [t.name for t in tasks])
    return results


def run_ray(
    tasks: list[Task], address: str | None, workers: int, cpus_per_task: float,
    gpus_per_task: float, report: Report,
) -> list[dict[str, Any]]:
    """One Ray task per cell; a task whose worker dies is retried and resumes its checkpoint."""
    try:
        import ray
    except ImportError as err:
        raise UserError("the ray launcher needs ray: pip install 'ray>=2.9'") from err
    from divrepro.core.numerics import child_env

    # the workers get this process's numerics switches (--numerics), set before torch loads
    runtime_env = {"env_vars": child_env()}
    if address:
        ray.init(address=address, ignore_reinit_error=True, log_to_driver=False,
                 runtime_env=runtime_env)
    else:
        ray.init(num_cpus=workers, include_dashboard=False, ignore_reinit_error=True,
                 log_to_driver=False, _node_ip_address="127.0.0.1", runtime_env=runtime_env)
    remote = ray.remote(num_cpus=cpus_per_task, num_gpus=gpus_per_task, max_retries=5)(
        run_task)
    results: list[dict[str, Any]] = []
    try:
        for wait_for_lock in (False, True):
            pending = {remote.remote(t, wait_for_lock): t for t in tasks}
            busy: list[Task] = []
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1)
                for ref in done:
                    task = pending.pop(ref)
                    res = ray.get(ref)
                    if any(status == "busy" for _, status, _ in res["outcomes"]):
                        busy.append(task)
                    results.append(res)
                    report("done", res)
            tasks = busy
            if not tasks:
                break
            report("busy", [t.name for t in tasks])
    finally:
        ray.shutdown()
    return results
