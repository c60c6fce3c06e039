"""The baseline gap: what makes the gridworld's DQN strong or weak at 50x50 (REPRODUCE.md).

Our DQN solves sparse 50x50 (Table 1: 1.000 over seeds 0-9) where the paper's scores 0.3. Each
variant below changes one or two things against our Table 1 DQN cell (scaled coordinates, goal
in the bottom-right corner, time limit 4N = 200, gamma 0.99, a time-out bootstrapped as a
truncation) and trains DQN with its tuned preset on the same seeds, so the table says which
choices decide the baseline. Runs go to ``<runs-dir>/<variant>/gridworld/sparse-50/dqn/`` and
their config.json records ``study: baseline-gap`` and the variant; no Table 1 reads them.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the report reads VARIANTS without loading torch
    from divrepro.runs import SeedOutcome
    from divrepro.sections.gridworld import GridworldOptions

STUDY = "baseline-gap"
CELL = "sparse-50"
METHOD = "dqn"

# name -> (what changes against Table 1's DQN cell, the gridworld options that change it)
VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    "table1": ("none: Table 1's DQN cell (scaled input, goal (49, 49), limit 200, gamma 0.99)",
               {}),
    "raw-input": ("raw coordinates 0..49 as input (the paper's literal reading)", {"obs": "raw"}),
    "goal-49-25": ("goal at (49, 25), the middle of the far wall", {"goal": (49, 25)}),
    "goal-37-37": ("goal at (37, 37), inside the grid", {"goal": (37, 37)}),
    "limit-1000": ("time limit 1,000 steps (20N) instead of 200", {"max_steps": 1000}),
    "timeout-terminal": ("a time-out is a terminal state (no bootstrap)",
                         {"timeout_terminal": True}),
    "baselines-2018": ("gamma 1 and time-outs terminal, as OpenAI Baselines (2018) ran DQN",
                       {"gamma": 1.0, "timeout_terminal": True}),
    "raw-baselines-2018": ("raw input, gamma 1 and time-outs terminal",
                           {"obs": "raw", "gamma": 1.0, "timeout_terminal": True}),
}


def variant_options(name: str) -> GridworldOptions:
    """The gridworld options of a variant, its ``study`` included."""
    from divrepro.sections.gridworld import GridworldOptions

    if name not in VARIANTS:
        raise KeyError(f"unknown variant {name!r}; choose from {', '.join(VARIANTS)}")
    # the study measured round 1's DQN (its preset), whatever a later round tunes
    return GridworldOptions(**VARIANTS[name][1], study=(STUDY, name), preset="round1")


def run_variant(runs_dir: Path, name: str, seeds: list[int], budget: str,
                steps: int | None = None, *, on_steps: Callable[[int], None] | None = None,
                checkpoint_every: int | None = None,
                log: Callable[[str], None] = lambda msg: None) -> list[SeedOutcome]:
    """Train (or skip, when finished) one variant's DQN runs on sparse 50x50."""
    from divrepro.sections.base import run_cell
    from divrepro.sections.gridworld import SECTION

    return run_cell(SECTION, Path(runs_dir) / name, CELL, METHOD, seeds, budget, steps,
                    options=variant_options(name), on_steps=on_steps,
                    checkpoint_every=checkpoint_every, log=log)


def run_gap(runs_dir: Path, names: list[str], seeds: list[int], budget: str,
            steps: int | None = None, log: Callable[[str], None] = print,
            checkpoint_every: int | None = None) -> dict[str, list[SeedOutcome]]:
    """Every named variant in turn; each is resumable on its own."""
    out = {}
    for name in names:
        log(f"baseline gap: {name} ({VARIANTS[name][0]})")
        out[name] = run_variant(runs_dir, name, seeds, budget, steps, log=log,
                                checkpoint_every=checkpoint_every)
    return out
