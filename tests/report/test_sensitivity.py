"""The tuning choice rule (report/sensitivity.choose_setting), which picked every preset."""

import numpy as np
import pandas as pd
import pytest

from divrepro.report.sensitivity import choose_setting


def _frame(scores, active, shares):
    return pd.DataFrame({"clip_c": [0.01, 0.1, 1.0, 10.0], "alpha_init": [0.1, 0.1, 1.0, 1.0],
                         "score_mean": scores, "active": active, "active_share": shares})


def test_the_best_mean_wins_among_active_settings_only():
    df = _frame([0.2, 0.9, 0.5, np.nan], [True, False, True, None], [0.8, 0.1, 0.6, None])
    knobs, active = choose_setting(df, diversity=True)
    assert knobs == {"clip_c": 1.0, "alpha_init": 1.0} and active  # 0.9 is inactive
    knobs, active = choose_setting(df, diversity=False)  # a baseline: the best mean, 0.9
    assert knobs == {"clip_c": 0.1, "alpha_init": 0.1} and active


def test_none_active_the_most_active_then_the_best_and_ties_go_to_the_first_row():
    df = _frame([0.3, 0.7, 0.7, 0.1], [False] * 4, [0.2, 0.4, 0.4, 0.1])
    knobs, active = choose_setting(df, diversity=True)
    assert knobs == {"clip_c": 0.1, "alpha_init": 0.1} and not active  # rows 1 and 2 tie
    with pytest.raises(ValueError, match="no finished"):
        choose_setting(_frame([np.nan] * 4, [None] * 4, [None] * 4), diversity=True)


def _pooled(keeping, found, finding, active=None, shares=None):
    n = len(keeping)
    return pd.DataFrame({"lr": [1e-3 * (k + 1) for k in range(n)],
                         "setting": [f"lr={k}" for k in range(n)], "runs": 9, "cells": 3,
                         "keeping": keeping, "found_share": found, "finding": finding,
                         "active": active or [None] * n,
                         "active_share": shares or [None] * n})


def test_round2_choice_keeping_first_then_finding_then_sooner():
    from divrepro.report.pooled_tuning import choose_pooled

    # keeping decides (0.9 beats 0.8 though it finds less)
    assert choose_pooled(_pooled([0.8, 0.9], [1.0, 0.5], [0.1, 0.9]), False)[0] == {"lr": 0.002}
    # equal to 3 decimals: more runs found the goal wins
    assert choose_pooled(_pooled([0.9, 0.9004], [1.0, 0.5], [0.5, 0.1]), False)[0] == {
        "lr": 0.001}
    # and then the sooner (lower first-success fraction)
    assert choose_pooled(_pooled([0.9, 0.9], [1.0, 1.0], [0.5, 0.2]), False)[0] == {"lr": 0.002}
    # a diversity method: only active settings, whatever an inactive one scores
    knobs, active = choose_pooled(_pooled([1.0, 0.1], [1.0, 1.0], [0.1, 0.1], [False, True],
                                          [0.2, 0.9]), True)
    assert knobs == {"lr": 0.002} and active
    knobs, active = choose_pooled(_pooled([1.0, 0.1], [1.0, 1.0], [0.1, 0.1], [False, False],
                                          [0.2, 0.4]), True)
    assert knobs == {"lr": 0.002} and not active  # none active: the most active


def test_round2_choice_skips_unfinished_settings_and_needs_diagnostics():
    from divrepro.report.pooled_tuning import choose_pooled

    df = _pooled([1.0, 0.5], [1.0, 1.0], [0.1, 0.1])
    df.loc[0, ["runs", "cells"]] = [3, 1]  # half done: its 1.0 does not count
    assert choose_pooled(df, False)[0] == {"lr": 0.002}
    with pytest.raises(ValueError, match="diagnostics"):
        choose_pooled(_pooled([1.0, 0.5], [1.0, 1.0], [0.1, 0.1]), True)


def test_mujoco_choice_prefers_an_unflagged_active_setting():
    from divrepro.report.pooled_tuning import choose_pooled

    df = _pooled([1.0, 0.5, 0.2], [1.0, 1.0, 1.0], [0.1, 0.1, 0.1], [True, True, False],
                 [0.9, 0.9, 0.1]).assign(flagged=[True, False, False])
    # the best keeping is flagged and the inactive one never counts: the unflagged active one
    assert choose_pooled(df, True) == ({"lr": 0.002}, True)
    # every active setting flagged: the best of them, flag or not
    assert choose_pooled(df.assign(flagged=True), True) == ({"lr": 0.001}, True)
    # a baseline ignores flags (the protocol flags Div-DDPG's choice only)
    assert choose_pooled(df, False)[0] == {"lr": 0.001}


def test_mujoco_pooled_frame_flags_a_saturated_setting_and_the_cli_chooses(tmp_path):
    """On a copy of committed MuJoCo round 2 tuning runs (DDPG (OU), SparseReacher): a
    setting whose actor is saturated in all its runs is flagged, the others are not; `tune
    choose --section mujoco` writes the flags column."""
    import shutil
    from pathlib import Path

    from support import cli

    from divrepro.report.pooled_tuning import pooled_frame

    src = Path(__file__).parents[2] / "results/tune-mujoco-r2/tune/mujoco/SparseReacher/ddpg-ou"
    dst = tmp_path / "tune" / "mujoco" / "SparseReacher" / "ddpg-ou"
    for setting in ("ou_sigma=0.2", "ou_sigma=0.3"):
        shutil.copytree(src / setting, dst / setting)
    for run in (dst / "ou_sigma=0.3").glob("seed-*"):
        progress = pd.read_csv(run / "progress.csv.gz")
        progress["saturated_share"] = 1.0
        progress.to_csv(run / "progress.csv.gz", index=False)
    df = pooled_frame([dst], flags=True).set_index("setting")
    assert df.loc["ou_sigma=0.3", "flagged"] and not df.loc["ou_sigma=0.2", "flagged"]
    assert "flagged" not in pooled_frame([dst]).columns  # the gridworld's frame is unchanged
    code, _, err = cli("tune", "choose", "--runs-dir", str(tmp_path), "--section", "mujoco")
    assert code == 0, err
    assert "| flagged |" in (tmp_path / "tune" / "mujoco" / "pooled.md").read_text()
    # both keep 1.0 and find it in every run; 0.3 finds it sooner, and a baseline's choice
    # reads no flag (the protocol's flag step is Div-DDPG's)
    assert "ddpg-ou: {'ou_sigma': 0.3}" in err
    code, _, err = cli("tune", "choose", "--runs-dir", str(tmp_path), "--section", "atari")
    assert code == 2 and "unknown --section" in err
