"""The one checkpoint/resume loop every section uses (gridworld, MuJoCo, and later Atari).

A trainer (DQNTrainer, DDPGTrainer) exposes ``step``, ``finished``, ``rows``, ``elapsed``,
``run(until, on_steps, should_stop)``, ``state_dict()`` and ``load_state_dict()``; the caller
holds the run directories' locks.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

from divrepro import checkpoint, runs


class Trainer(Protocol):
    step: int
    elapsed: float
    rows: list[list[dict[str, Any]]]

    @property
    def finished(self) -> bool: ...

    def run(self, until: int | None = None, on_steps: Callable[[int], None] | None = None,
            report_every: int = 1000, should_stop: Callable[[], bool] | None = None) -> None: ...

    def state_dict(self) -> dict[str, Any]: ...

    def load_state_dict(self, state: dict[str, Any]) -> None: ...


class StopFlag:
    """Turns SIGINT into a flag the loop checks between steps (main thread only)."""

    def __init__(self) -> None:
        self.stop = False
        self._previous: Any = None

    def __enter__(self) -> StopFlag:
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handle)
        return self

    def _handle(self, signum: int, frame: Any) -> None:
        self.stop = True

    def __exit__(self, *exc: object) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)


def train_resumable(
    trainer: Trainer,
    paths: list[Path],
    specs: list[dict[str, Any]],
    label: str,
    checkpoint_every: int,
    on_steps: Callable[[int], None] | None,
    log: Callable[[str], None],
) -> None:
    """Resume from the newest checkpoint all ``paths`` share (else start and write configs),
    train to the end with a checkpoint every ``checkpoint_every`` steps, and on Ctrl-C write a
    checkpoint and raise KeyboardInterrupt. ``on_steps(k)`` counts steps summed over seeds.
    """
    state = checkpoint.latest_common(paths, log)
    if state is not None:
        trainer.load_state_dict(state)
        log(f"{label}: resuming from step {trainer.step}")
    else:
        if any((p / checkpoint.CURRENT).exists() for p in paths):
            log(f"{label}: no usable common checkpoint, from scratch")
        for path, spec in zip(paths, specs):
            runs.write_config(path, spec)
    for path in paths:
        runs.append_history(path, "start" if trainer.step == 0 else "resume", trainer.step)
    n = len(paths)
    if on_steps is not None and trainer.step:
        on_steps(trainer.step * n)
    report = (lambda k: on_steps(k * n)) if on_steps is not None else None

    def save() -> None:
        full = trainer.state_dict()
        for k, path in enumerate(paths):
            checkpoint.save(path, checkpoint.split(full, k))

    with StopFlag() as flag:
        while not trainer.finished:
            until = (trainer.step // checkpoint_every + 1) * checkpoint_every
            trainer.run(until, on_steps=report, should_stop=lambda: flag.stop)
            if flag.stop:
                save()
                for path in paths:
                    runs.append_history(path, "interrupted", trainer.step)
                raise KeyboardInterrupt(f"checkpoint written at step {trainer.step}")
            if not trainer.finished:
                save()


def finish_runs(
    trainer: Trainer, paths: list[Path], total_steps: int, batched: int,
    extra: Callable[[int, Path], None] | None = None,
) -> None:
    """Write progress.csv, section extras and result.json (last), then drop the checkpoints."""
    for k, path in enumerate(paths):
        runs.write_progress(path, trainer.rows[k])
        if extra is not None:
            extra(k, path)
        runs.write_result(path, trainer.rows[k], {
            "steps": total_steps,
            "wall_time_s": round(trainer.elapsed, 2),
            "batched_seeds": batched,
            "steps_per_s": round(total_steps / max(trainer.elapsed, 1e-9), 1),
        })
        checkpoint.remove(path)
        runs.append_history(path, "finish", trainer.step)
