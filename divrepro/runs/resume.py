"""The one checkpoint/resume loop every section uses (gridworld, MuJoCo and Atari).

A trainer is a core.trainer.Trainer (DQN, DDPG, A2C): ``step``, ``finished``, ``rows``,
``elapsed``, ``run(until, on_steps, should_stop)``, ``state_dict()`` and ``load_state_dict()``;
the caller holds the run directories' locks.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from divrepro import runs
from divrepro.core.errors import UserError
from divrepro.core.trainer import Trainer
from divrepro.runs import checkpoint, locks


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

    saved = [trainer.step] if state is not None else []  # the step of the last checkpoint

    def save() -> None:
        full = trainer.state_dict()
        for k, path in enumerate(paths):
            try:
                checkpoint.save(path, checkpoint.split(full, k))
            except OSError as err:  # a full disk: the previous checkpoint is still whole
                kept = (f"its checkpoint of step {saved[-1]:,} ({checkpoint.PREVIOUS}) survives"
                        " and the same command resumes from it" if saved else
                        "no earlier checkpoint exists, so the same command starts it again")
                raise UserError(f"{path}: cannot write the checkpoint of step "
                                f"{trainer.step:,} ({err.strerror or err}); {kept}") from None
        saved.append(trainer.step)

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
    """Write progress.csv, section extras and result.json (last), then drop the checkpoints.

    result.json records each seed's ``learner_sha256`` (checkpoint.tensor_digest), so two
    runs can be checked for bit-identical learners after their checkpoints are gone.
    """
    per_seed = trainer.seed_state()
    for k, path in enumerate(paths):
        try:
            _write_results(trainer, k, path, total_steps, batched, per_seed, extra)
        except OSError as err:
            raise UserError(f"{path}: cannot write its results ({err.strerror or err}); its "
                            "last checkpoint survives: free some room and run the same "
                            "command again") from None
        checkpoint.remove(path)
        runs.append_history(path, "finish", trainer.step)


def _write_results(trainer: Trainer, k: int, path: Path, total_steps: int, batched: int,
                   per_seed: dict[str, Any], extra: Callable[[int, Path], None] | None) -> None:
    """progress.csv, the section's extras and result.json (last) of seed index ``k``."""
    runs.write_progress(path, trainer.rows[k], trainer.columns)
    if extra is not None:
        extra(k, path)
    runs.write_result(path, trainer.rows[k], {
        "steps": total_steps,
        "wall_time_s": round(trainer.elapsed, 2),
        "batched_seeds": batched,
        "steps_per_s": round(total_steps / max(trainer.elapsed, 1e-9), 1),
        "learner_sha256": checkpoint.tensor_digest(per_seed, k),
    })


def run_seeds(
    seeds: list[int],
    paths: dict[int, Path],
    specs: dict[int, dict[str, Any]],
    train: Callable[[list[int]], list[runs.SeedOutcome]],
    batch: bool = True,
    wait_for_lock: bool = True,
) -> list[runs.SeedOutcome]:
    """Skip finished seeds, lock the rest, and ``train`` the ones this process holds.

    Seeds train together when ``batch``, else one at a time. A directory with a different
    config raises UserError before anything trains; one locked by another process is waited
    for (``wait_for_lock``) or reported "busy"; one finished meanwhile is skipped.
    """
    outcomes: dict[int, runs.SeedOutcome] = {}

    def finished(seed: int) -> bool:
        if runs.run_status(paths[seed], specs[seed]) == "finished":
            outcomes[seed] = runs.SeedOutcome(seed, "skipped", runs.read_last10(paths[seed]),
                                              paths[seed])
            return True
        return False

    todo = [s for s in seeds if not finished(s)]
    for group in ([todo] if batch and todo else [[s] for s in todo]):
        with locks.locked([paths[s] for s in group], wait=wait_for_lock) as got:
            for seed, ok in zip(group, got):
                if not ok:
                    outcomes[seed] = runs.SeedOutcome(seed, "busy", None, paths[seed])
            mine = [s for s, ok in zip(group, got) if ok and not finished(s)]
            if mine:
                outcomes.update({o.seed: o for o in train(mine)})
    return [outcomes[s] for s in seeds]
