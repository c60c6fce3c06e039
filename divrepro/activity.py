"""When the diversity term counts as *active*: the rule, fixed before any tuning or evaluation
run (REPRODUCE.md, "When the diversity term is active").

A logged window (one episode of one run, core/diagnostics.py) is active when both hold:
- the diversity term's share of the loss gradient at the Q-values is at least
  :data:`GRAD_SHARE_MIN` (1%): with alpha at its floor, or D clipped everywhere, it is ~0;
- alpha sat at its floor in fewer than :data:`FLOOR_SHARE_MAX` (half) of the window's updates.

A run's *active share* is the share of its updates, within its exploration phase (the first
:data:`PHASE` = 30% of its env steps), that fall in active windows. A cell (a method on a
setting, over its seeds) is *active* when the median of its seeds' active shares is at least
:data:`CELL_ACTIVE_MIN` (0.5); otherwise it is "inactive: not a test of the method", and no
verdict on the paper's method is drawn from it. Nor is one drawn from a cell whose runs (all
or some) logged no diagnostics: "no diagnostics: not a test of the method".
"""

from __future__ import annotations

import numpy as np
import pandas as pd

GRAD_SHARE_MIN = 0.01
FLOOR_SHARE_MAX = 0.5
PHASE = 0.3
CELL_ACTIVE_MIN = 0.5
INACTIVE = "inactive: not a test of the method"
NOT_LOGGED = "no diagnostics: not a test of the method"


def window_active(grad_share: np.ndarray, floor_share: np.ndarray) -> np.ndarray:
    """Each window's verdict: (W,), (W,) -> (W,) bool. A missing value (NaN) is not active."""
    g = np.asarray(grad_share, dtype=np.float64)
    f = np.asarray(floor_share, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        return (g >= GRAD_SHARE_MIN) & (f < FLOOR_SHARE_MAX)


def active_share(progress: pd.DataFrame, total_steps: int, phase: float = PHASE) -> float | None:
    """Share of the exploration phase's updates that fall in active windows, or None when the
    run logged no diagnostics (a baseline, or a run older than the diagnostics).

    A window is counted in the phase when it ends within it (``step <= phase * total_steps``);
    if no window ends there (one long first episode), the first window is used.
    """
    return _weighted_active(_phase_windows(progress, total_steps, phase))


def _weighted_active(windows: pd.DataFrame | None) -> float | None:
    """The share of ``windows``' updates that fall in active windows (None without
    diagnostics): the measure of :func:`active_share` and :func:`late_active_share`."""
    if windows is None or "grad_share" not in windows.columns:
        return None
    updates = windows["updates"].to_numpy(dtype=np.float64)
    active = window_active(pd.to_numeric(windows["grad_share"], errors="coerce"),
                           pd.to_numeric(windows["alpha_floor_share"], errors="coerce"))
    return float((updates * active).sum() / updates.sum())


def cap_share(progress: pd.DataFrame, total_steps: int, phase: float = PHASE) -> float | None:
    """Share of the exploration phase's updates with alpha at its cap (None without
    diagnostics). Not part of the rule: a term at its cap is on, but it may swamp the loss it
    is added to, so the report shows this beside the active share."""
    in_phase = _phase_windows(progress, total_steps, phase)
    if in_phase is None or "alpha_cap_share" not in in_phase.columns:
        return None
    updates = in_phase["updates"].to_numpy(dtype=np.float64)
    cap = pd.to_numeric(in_phase["alpha_cap_share"], errors="coerce").fillna(0.0).to_numpy()
    return float((updates * cap).sum() / updates.sum())


SATURATED_MIN = 0.5  # a DDPG cell's actor counts as saturated at this median share (below)
PINNED_MIN = 0.5  # ... and a Div cell's alpha as pinned at its cap at this median share


def saturated_share(progress: pd.DataFrame, total_steps: int, phase: float = PHASE
                    ) -> float | None:
    """The mean over the exploration phase's episodes of ``saturated_share`` (the share of
    the actor's action dimensions at its tanh bound, |a| > 0.99 a_max, algos/ddpg_trainer.py);
    None for a run that logs none. Not part of the activity rule: a saturated actor (or an
    alpha pinned at its cap, :func:`cap_share`) is flagged beside a verdict (REPRODUCE.md,
    "MuJoCo, round 2")."""
    if "saturated_share" not in progress.columns or not len(progress):
        return None
    rows = progress[progress["step"] <= phase * total_steps]
    rows = progress.iloc[:1] if rows.empty else rows
    shares = pd.to_numeric(rows["saturated_share"], errors="coerce").dropna()
    return None if shares.empty else float(shares.mean())


def cell_flags(saturated: list[float | None], capped: list[float | None]) -> list[str]:
    """A cell's flags from its seeds' exploration-phase shares: "actor saturated" when the
    median saturated share is at least SATURATED_MIN, "alpha pinned at its cap" when the
    median cap share is at least PINNED_MIN (seeds without the column are left out)."""
    flags = []
    known = [s for s in saturated if s is not None]
    if known and np.median(known) >= SATURATED_MIN:
        flags.append("actor saturated")
    known = [c for c in capped if c is not None]
    if known and np.median(known) >= PINNED_MIN:
        flags.append("alpha pinned at its cap")
    return flags


LATE = 0.1  # the end of training: the last 10% of env steps, where the goal is to be kept


def late_windows(progress: pd.DataFrame, total_steps: int, last: float = LATE
                 ) -> pd.DataFrame | None:
    """The windows with updates that end in the last ``last`` share of the run's env steps
    (None without diagnostics or without such a window)."""
    rows = logged_windows(progress)
    if rows is None:
        return None
    late = rows[rows["step"] > (1.0 - last) * total_steps]
    return None if late.empty else late


def late_active_share(progress: pd.DataFrame, total_steps: int, last: float = LATE
                      ) -> float | None:
    """:func:`active_share`'s measure over the last ``last`` of training instead of the
    exploration phase: is the term still pushing when the goal should be held?"""
    return _weighted_active(late_windows(progress, total_steps, last))


def late_grad_share(progress: pd.DataFrame, total_steps: int, last: float = LATE
                    ) -> float | None:
    """Median over the last ``last`` of training's windows of the term's gradient share."""
    late = late_windows(progress, total_steps, last)
    if late is None or "grad_share" not in late.columns:
        return None
    shares = pd.to_numeric(late["grad_share"], errors="coerce").dropna()
    return None if shares.empty else float(shares.median())


def final_alpha(progress: pd.DataFrame) -> float | None:
    """alpha in the run's last logged row (None for a run that logs none)."""
    if "alpha" not in progress.columns:
        return None
    alpha = pd.to_numeric(progress["alpha"], errors="coerce").dropna()
    return None if alpha.empty else float(alpha.iloc[-1])


def logged_windows(progress: pd.DataFrame) -> pd.DataFrame | None:
    """The rows that close a diagnostics window (one with updates); None without any."""
    if "updates" not in progress.columns:
        return None
    rows = progress[pd.to_numeric(progress["updates"], errors="coerce").fillna(0) > 0]
    return None if rows.empty else rows


def _phase_windows(progress: pd.DataFrame, total_steps: int, phase: float
                   ) -> pd.DataFrame | None:
    """The windows with updates that end within the exploration phase (the first such window
    if none does); None for a run without diagnostics."""
    rows = logged_windows(progress)
    if rows is None:
        return None
    in_phase = rows[rows["step"] <= phase * total_steps]
    return rows.iloc[:1] if in_phase.empty else in_phase


def cell_activity(shares: list[float | None]) -> tuple[float | None, bool | None]:
    """(median active share over seeds, whether the cell is active); (None, None) without
    diagnostics.

    A cell some of whose seeds logged no diagnostics gets the median of those that did and
    activity None (unknown): the logged seeds must not decide for the others.
    """
    known = [s for s in shares if s is not None]
    if not known:
        return None, None
    median = float(np.median(known))
    if len(known) < len(shares):
        return median, None
    return median, median >= CELL_ACTIVE_MIN
