"""The progress schema: the columns of every run's progress.csv (one row per episode).

It sits beside the trainer base (core/trainer.py), which fills the rows, and below the run
directories (runs/) and the report, which write and read them; it imports nothing heavier than
the standard library, so the report can read runs without loading torch.
"""

from __future__ import annotations

PROGRESS_COLUMNS = (
    "step", "episode", "return", "length", "success", "epsilon", "alpha", "distance", "wall_time",
)
# the diversity term's evidence per logged window (core/diagnostics.DiversityWindow)
DIAGNOSTIC_COLUMNS = ("updates", "distance_mean", "alpha_floor_share", "alpha_cap_share",
                      "clipped_share", "grad_share")


def with_diagnostics(columns: tuple[str, ...]) -> tuple[str, ...]:
    """A progress.csv's columns with the diagnostics inserted before the last (wall_time)."""
    return (*columns[:-1], *DIAGNOSTIC_COLUMNS, columns[-1])
