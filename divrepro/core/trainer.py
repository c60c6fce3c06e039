"""The trainer base every learner's training loop builds on (DQN, DDPG, A2C).

It owns what the resume loop (runs/resume.py) relies on: the step counter, the budget,
``finished``, the per-seed progress rows, progress reporting, wall time, and the outer shape of
a checkpoint. A subclass writes :meth:`advance` (one env step, or one rollout, of every seed)
and the state of its own parts (:meth:`seed_state` / :meth:`shared_state`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, ClassVar

from divrepro.core.precision import flush_denormals
from divrepro.core.progress import PROGRESS_COLUMNS

StepCallback = Callable[[int], None]


class Trainer:
    """E = len(seeds) seeds trained in lockstep up to ``total_steps``, resumably.

    A checkpoint is ``{"shared": ..., "per_seed": ...}``; every ``per_seed`` leaf has the seeds
    on its first axis (arrays, tensors, lists), so runs/checkpoint.py can keep one file per seed.
    """

    columns: ClassVar[tuple[str, ...]] = PROGRESS_COLUMNS
    # train with denormal floats flushed to zero (core/precision.py): set by the learners
    # where it was measured to pay and shown to leave the committed results unchanged
    flush_denormal_floats: ClassVar[bool] = False

    def __init__(self, seeds: list[int], total_steps: int) -> None:
        self.seeds, self.total_steps = list(seeds), total_steps
        self.rows: list[list[dict[str, Any]]] = [[] for _ in self.seeds]
        self.step, self.elapsed = 0, 0.0
        self._started = time.perf_counter()

    @property
    def finished(self) -> bool:
        return self.step >= self.total_steps

    def wall(self) -> float:
        """Seconds of training so far, across resumes (what progress.csv's wall_time holds)."""
        return time.perf_counter() - self._started

    def advance(self) -> None:
        """One env step of every seed (or one rollout); must move ``self.step`` forward."""
        raise NotImplementedError

    def run(self, until: int | None = None, on_steps: StepCallback | None = None,
            report_every: int = 1000, should_stop: Callable[[], bool] | None = None) -> None:
        """Train up to step ``until`` (default: the budget), or until ``should_stop()``.

        ``on_steps(k)`` is called about every ``report_every`` steps with the new step count.
        """
        end = self.total_steps if until is None else min(until, self.total_steps)
        self._started = time.perf_counter() - self.elapsed
        reported = self.step
        with flush_denormals(self.flush_denormal_floats):
            while self.step < end:
                self.advance()
                if on_steps is not None and self.step - reported >= report_every:
                    on_steps(self.step - reported)
                    reported = self.step
                if should_stop is not None and should_stop():
                    break
        self.elapsed = time.perf_counter() - self._started
        if on_steps is not None and self.step > reported:
            on_steps(self.step - reported)

    def seed_state(self) -> dict[str, Any]:
        """The subclass's per-seed state (seeds on the first axis of every leaf)."""
        return {}

    def shared_state(self) -> dict[str, Any]:
        return {}

    def load_seed_state(self, per_seed: dict[str, Any], shared: dict[str, Any]) -> None:
        """Restore what :meth:`seed_state` and :meth:`shared_state` returned."""

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue: {"shared": ..., "per_seed": ...}."""
        shared = {"step": self.step, "elapsed": self.elapsed, "seeds": list(self.seeds),
                  **self.shared_state()}
        return {"shared": shared,
                "per_seed": {"rows": [list(r) for r in self.rows], **self.seed_state()}}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        shared, per_seed = state["shared"], state["per_seed"]
        if list(shared["seeds"]) != self.seeds:
            raise ValueError(f"checkpoint holds seeds {shared['seeds']}, not {self.seeds}")
        self.load_seed_state(per_seed, shared)
        self.rows = [list(r) for r in per_seed["rows"]]
        self.step, self.elapsed = int(shared["step"]), float(shared["elapsed"])

    def close(self) -> None:
        """Release the envs (subclasses that hold any)."""
