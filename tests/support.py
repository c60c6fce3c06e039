"""Helpers the tests share (importable as ``support``: pytest puts tests/ on sys.path for its
conftest.py). They wrap the one public way to train a cell, sections.base.run_cell."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from divrepro.runs import SeedOutcome


def run_gridworld(runs_dir: Path, reward: str, size: int, method: str, seeds: list[int],
                  budget: str, steps: int | None = None, **kwargs: Any) -> list[SeedOutcome]:
    """run_cell on the gridworld cell ``<reward>-<size>``."""
    from divrepro.sections.base import run_cell
    from divrepro.sections.gridworld import SECTION, cell_name

    return run_cell(SECTION, runs_dir, cell_name(reward, size), method, seeds, budget, steps,
                    **kwargs)


def run_mujoco(runs_dir: Path, task: str, method: str, seeds: list[int], budget: str,
               steps: int | None = None, **kwargs: Any) -> list[SeedOutcome]:
    from divrepro.sections.base import run_cell
    from divrepro.sections.mujoco import SECTION

    kwargs.setdefault("log", lambda msg: None)
    return run_cell(SECTION, runs_dir, task, method, seeds, budget, steps, **kwargs)


def run_atari(runs_dir: Path, game: str, method: str, seeds: list[int], budget: str,
              steps: int | None = None, **kwargs: Any) -> list[SeedOutcome]:
    from divrepro.sections.atari import SECTION
    from divrepro.sections.base import run_cell

    kwargs.setdefault("log", lambda msg: None)
    kwargs.setdefault("device", "cpu")
    return run_cell(SECTION, runs_dir, game, method, seeds, budget, steps, **kwargs)


def atari_dqn_config(**fields: Any) -> Any:
    """The Nature DQN preset with ``fields`` changed."""
    from divrepro.algos.dqn import DQNConfig
    from divrepro.sections.atari import NATURE_DQN

    return DQNConfig(**{**NATURE_DQN, **fields})


def atari_config(method: str, budget: str, steps: int | None = None, **options: Any) -> Any:
    """Freeway's config of ``method`` at a budget; ``options``: AtariOptions fields."""
    from divrepro.sections.atari import SECTION, AtariOptions

    return SECTION.config("Freeway", method, SECTION.resolve_steps(budget, "Freeway", steps),
                          AtariOptions(**options))


def cli(*args: str, cwd: Path | None = None) -> tuple[int, str, str]:
    """``divrepro ARGS`` run by its own entry point in this process (no interpreter start-up,
    no torch import: the bad-input tests): (exit code, stdout, stderr)."""
    import contextlib
    import io
    import os
    import sys

    from divrepro.cli.app import main

    out, err = io.StringIO(), io.StringIO()
    argv, here = sys.argv, os.getcwd()
    sys.argv = ["divrepro", *args]
    code = 0
    try:
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                main()
            except SystemExit as exit_:
                code = exit_.code if isinstance(exit_.code, int) else int(exit_.code is not None)
    finally:
        sys.argv = argv
        os.chdir(here)
    return code, out.getvalue(), err.getvalue()
