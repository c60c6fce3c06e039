"""Table 1's two claims (finding and keeping the goal) on hand-made runs, worked by hand."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from divrepro.activity import INACTIVE, final_alpha, late_active_share, late_grad_share
from divrepro.report.claims import readings
from divrepro.report.load import Run, condition_label
from divrepro.report.two_claims import two_claims_frame, two_claims_markdown
from divrepro.stats import claim_verdict, first_success_fraction


def test_first_success_fraction_by_hand():
    steps = np.array([100, 200, 300, 400])
    assert first_success_fraction(steps, np.array([0, 1, 0, 1]), 1_000) == 0.2
    assert first_success_fraction(steps, np.zeros(4), 1_000) == 1.0  # never: censored at 1
    assert first_success_fraction(steps, np.array([0, 0, 0, 1]), 300) == 1.0  # past the budget
    assert first_success_fraction(np.array([]), np.array([]), 1_000) == 1.0


def test_claim_verdict_reads_the_interval_on_the_methods_side():
    assert claim_verdict(0.1, 0.3, 5, 5) == "supported"
    assert claim_verdict(-0.3, -0.1, 5, 5) == "contradicted"
    assert claim_verdict(-0.1, 0.3, 5, 5) == "undecided"
    # lower is better (finding): an interval below 0 supports
    assert claim_verdict(-0.3, -0.1, 5, 5, higher_is_better=False) == "supported"
    assert claim_verdict(0.1, 0.3, 5, 5, higher_is_better=False) == "contradicted"
    assert claim_verdict(0.1, 0.3, 4, 10) == "undecided: 4 seeds"


def _run(method: str, seed: int, first: int | None, last10: float, grad: float | None = None,
         alpha: float = 0.1, size: int = 50) -> Run:
    """20 episodes of 50 steps (budget 1,000); the goal first reached in episode ``first``
    (never if None), the last ten returns ``last10``; episodes 9-10 return 7.0, a value no
    statistic of the last ten may read."""
    success = np.zeros(20)
    if first is not None:
        success[first - 1] = 1
    returns = np.concatenate([success[:8], [7.0, 7.0], np.full(10, last10)])
    progress = pd.DataFrame({"step": np.arange(1, 21) * 50, "return": returns,
                             "success": success.astype(int), "alpha": alpha})
    if grad is not None:
        progress["updates"] = 10
        progress["grad_share"] = grad
        progress["alpha_floor_share"] = 0.0
    spec = {"section": "gridworld", "env": {"reward": "sparse", "size": size}, "method": method,
            "seed": seed, "agent": {"total_steps": 1_000}}
    return Run(Path("."), spec, progress, {"steps": 1_000})


def _cells(div_grad: float = 0.5) -> list[Run]:
    # Div-DQN finds the goal in episode 2 (F = 100 / 1000 = 0.1) and keeps nothing; DQN finds
    # it in episode 8 (F = 0.4) or never (F = 1) and keeps it
    return ([_run("div-dqn", k, 2, 0.0, div_grad) for k in range(5)]
            + [_run("dqn", k, 8 if k < 3 else None, 1.0) for k in range(5)])


def test_finding_and_keeping_are_separate_verdicts():
    (row,) = two_claims_frame(_cells()).to_dict("records")
    assert (row["found_div"], row["found_baseline"]) == (5, 3)
    assert row["finding_div"] == pytest.approx(0.1)
    assert row["finding_baseline"] == pytest.approx((3 * 0.4 + 2 * 1.0) / 5)
    assert row["finding_diff"] == pytest.approx(0.1 - 0.64)
    assert row["finding_verdict"] == "supported"  # sooner: the interval lies below 0
    assert (row["keeping_div"], row["keeping_baseline"]) == (0.0, 1.0)
    assert row["keeping_verdict"] == "contradicted"
    assert row["div_active_share"] == 1.0 and row["div_late_active_share"] == 1.0
    assert row["div_final_alpha"] == pytest.approx(0.1)
    md = two_claims_markdown(_cells())
    assert "| sparse | 50 | dqn | 5 / 5 | 5 / 3 | 0.10 / 0.64 | -0.54" in md


def test_an_inactive_div_cell_decides_neither_claim():
    (row,) = two_claims_frame(_cells(div_grad=0.001)).to_dict("records")
    assert row["finding_verdict"] == row["keeping_verdict"] == INACTIVE


def test_fewer_than_five_seeds_a_side_is_undecided():
    runs = [r for r in _cells() if r.seed < 4]
    (row,) = two_claims_frame(runs).to_dict("records")
    assert row["finding_verdict"] == row["keeping_verdict"] == "undecided: 4 seeds"


def test_late_activity_reads_only_the_last_tenth():
    # 20 windows over 1,000 steps: the last 10% are the windows ending at 950 and 1000
    p = pd.DataFrame({"step": np.arange(1, 21) * 50, "updates": 10,
                      "grad_share": [0.5] * 18 + [0.0, 0.02], "alpha_floor_share": 0.0,
                      "alpha": [0.1] * 19 + [0.0]})
    assert late_active_share(p, 1_000) == 0.5
    assert late_grad_share(p, 1_000) == pytest.approx(0.01)
    assert final_alpha(p) == 0.0
    assert late_active_share(p.drop(columns="grad_share"), 1_000) is None


def test_a_goal_reached_at_the_budgets_last_step_is_found():
    runs = _cells()
    late = runs[8]  # DQN seed 3, which never found it, now does at step 1,000 (F = 1)
    late.progress["success"] = 0
    late.progress.loc[19, "success"] = 1
    (row,) = two_claims_frame(runs).to_dict("records")
    assert row["found_baseline"] == 4  # seeds 0-2 (episode 8) and the late one


def test_a_partly_logged_div_cell_and_an_interval_touching_zero():
    from divrepro.activity import NOT_LOGGED

    runs = _cells()
    runs[0].progress.drop(columns=["updates", "grad_share", "alpha_floor_share"], inplace=True)
    (row,) = two_claims_frame(runs).to_dict("records")
    assert row["finding_verdict"] == row["keeping_verdict"] == NOT_LOGGED
    assert claim_verdict(-0.2, 0.0, 5, 5, higher_is_better=False) == "undecided"


def test_each_condition_has_its_own_heading_round_2_first():
    assert condition_label("scaled") == "scaled input"
    assert condition_label("raw-terminal") == "raw input, time-outs terminal"
    assert condition_label("scaled-round2") == (
        "scaled input, round 2 presets, time-outs bootstrapped")
    assert condition_label("scaled-terminal-round2") == (
        "scaled input, round 2 presets, time-outs terminal")
    round1 = _cells()
    round2 = [Run(r.path, {**r.spec, "preset": "round2-scaled"}, r.progress, r.result)
              for r in _cells()]
    terminal = [Run(r.path, {**r.spec, "preset": "round2-scaled-terminal",
                             "env": {**r.spec["env"], "timeout_terminal": True}},
                    r.progress, r.result) for r in _cells()]
    assert readings(round1 + terminal + round2) == [
        "scaled-round2", "scaled-terminal-round2", "scaled"]
    md = two_claims_markdown(round1 + round2)
    assert md.index("## scaled input, round 2 presets, time-outs bootstrapped") < md.index(
        "## scaled input\n")


def _as(runs: list[Run], preset: str, terminal: bool = False) -> list[Run]:
    env = {"timeout_terminal": True} if terminal else {}
    return [Run(r.path, {**r.spec, "preset": preset, "env": {**r.spec["env"], **env}},
                r.progress, r.result) for r in runs]


def test_the_two_conventions_side_by_side_with_the_papers_dqn_match():
    bootstrap = _as(_cells(), "round2-scaled")  # DQN keeps 1.0: not the paper's 0.3
    terminal = _as([_run("div-dqn", k, 2, 0.0, 0.5) for k in range(5)]
                   + [_run("dqn", k, 8 if k < 4 else None, 0.3) for k in range(5)],
                   "round2-scaled-terminal", terminal=True)
    assert "side by side" not in two_claims_markdown(bootstrap)  # one convention: no section
    md = two_claims_markdown(bootstrap + terminal)
    part = md[md.index("## The time-out conventions side by side"):]
    assert ("| sparse | 50 | dqn | 1.00 (3 / 5) | 0.30 * (4 / 5) | 0.300 |") in part
    assert "| sparse | 50 | div-dqn | 0.00 (5 / 5) | 0.00 (5 / 5) | 1.000 |" in part
    assert "| deceptive | 50 | dqn | - | - | 0.010 |" in part  # no runs there
    assert "time-outs bootstrapped: the paper's DQN matched in 0 of 1 cells" in part
    assert "time-outs terminal: the paper's DQN matched in 1 of 1 cells" in part
