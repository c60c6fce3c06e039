"""The report's verdicts on hand-made runs: the rules, and inactive Div cells set apart."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from divrepro.activity import INACTIVE, NOT_LOGGED
from divrepro.report.claims import claim_frame, sparse_strata, verdict, verdict_frame
from divrepro.report.load import Run
from divrepro.report.summary import gridworld_claims
from divrepro.report.table1 import table1_frame, table1_markdown
from divrepro.stats import bootstrap_ci


def _run(method: str, reward: str, size: int, seed: int, last10: float,
         grad_share: float | None = None, obs: str = "scaled") -> Run:
    env = {"reward": reward, "size": size, **({"obs": obs} if obs != "scaled" else {})}
    # five earlier episodes far off the last ten: a report reading more than the last ten
    # episodes gets another value
    returns = np.concatenate([np.full(5, 99.0), np.full(10, last10)])
    progress = pd.DataFrame({"step": np.arange(1, 16) * 100, "return": returns,
                             "success": (returns >= 1.0).astype(int)})
    if grad_share is not None:
        progress["updates"] = 100
        progress["grad_share"] = grad_share
        progress["alpha_floor_share"] = 0.0
    return Run(Path("."), {"section": "gridworld", "env": env, "method": method, "seed": seed},
               progress, {"steps": 1_000})


def _cell(method, last10s, grad_share=None, reward="sparse", size=50, obs="scaled"):
    return [_run(method, reward, size, k, v, grad_share, obs) for k, v in enumerate(last10s)]


def test_verdict_rules_by_hand():
    col_paper = {"dqn": 0.3, "noisy-dqn": 0.4, "div-dqn": 1.0}
    ours = np.array([0.95, 1.0, 1.0])
    assert verdict(ours, 1.0, {"div-dqn": 0.98}, col_paper, "div-dqn") == "reproduced"
    far = np.array([0.5, 0.5, 0.5])
    # not within 0.1 and a point interval: partly only if Div-DQN is best in both columns
    assert verdict(far, 1.0, {"div-dqn": 0.5, "dqn": 0.2}, col_paper, "div-dqn") == "partly"
    assert verdict(far, 1.0, {"div-dqn": 0.5, "dqn": 0.9}, col_paper, "div-dqn") == "not"
    # a baseline far from the paper but not above Div-DQN: partly
    assert verdict(far, 0.0, {"div-dqn": 0.6, "dqn": 0.5}, col_paper, "dqn") == "partly"
    assert verdict(far, 0.0, {"div-dqn": 0.4, "dqn": 0.5}, col_paper, "dqn") == "not"


def test_inactive_div_cells_get_no_verdict_and_leave_the_pooled_test():
    runs = (_cell("dqn", [0.3, 0.3, 0.3]) + _cell("noisy-dqn", [0.4, 0.4, 0.4])
            + _cell("div-dqn", [1.0, 1.0, 1.0], grad_share=0.001))  # below the 1% threshold
    v = verdict_frame(runs).set_index(["reward", "size", "method"])
    assert v.loc[("sparse", 50, "div-dqn"), "verdict"] == INACTIVE
    assert v.loc[("sparse", 50, "dqn"), "verdict"] == "reproduced"
    assert sparse_strata(runs, "dqn") == []
    # a baseline far from the paper, below an inactive Div-DQN cell: "not", since the paper's
    # ordering cannot be checked against a cell that did not test the method; "partly" once
    # that cell is active
    low = (_cell("dqn", [0.0, 0.0, 0.0]) + _cell("noisy-dqn", [0.4, 0.4, 0.4])
           + _cell("div-dqn", [1.0, 1.0, 1.0], grad_share=0.001))
    def dqn_verdict(cells: list) -> str:
        return verdict_frame(cells).set_index(["reward", "size", "method"]).loc[
            ("sparse", 50, "dqn"), "verdict"]
    assert dqn_verdict(low) == "not"
    assert dqn_verdict(low[:6] + _cell("div-dqn", [1.0, 1.0, 1.0], grad_share=0.5)) == "partly"
    active = runs[:6] + _cell("div-dqn", [1.0, 1.0, 1.0], grad_share=0.5)
    assert verdict_frame(active).set_index(["reward", "size", "method"]).loc[
        ("sparse", 50, "div-dqn"), "verdict"] == "reproduced"
    assert len(sparse_strata(active, "dqn")) == 1


def test_div_cells_without_diagnostics_get_no_verdict_and_leave_the_pooled_test():
    """A Div-DQN cell far above its baselines, but with no diagnostics in some or all of its
    seeds, is no test of the method: no Table 1 verdict, no stratum, no pooled claim."""
    base = (_cell("dqn", [0.0, 0.1, 0.0, 0.1, 0.0])
            + _cell("noisy-dqn", [0.1, 0.0, 0.1, 0.0, 0.1]))
    unlogged = _cell("div-dqn", [1.0, 0.9, 1.0, 0.9, 1.0])
    partly = unlogged[:2] + [_run("div-dqn", "sparse", 50, k, 1.0, 0.5) for k in range(2, 5)]
    for div in (unlogged, partly):
        runs = base + div
        v = verdict_frame(runs).set_index(["reward", "size", "method"])
        assert v.loc[("sparse", 50, "div-dqn"), "verdict"] == NOT_LOGGED
        assert sparse_strata(runs, "dqn") == [] and sparse_strata(runs, "noisy-dqn") == []
        sparse = [c for c in gridworld_claims(runs) if "sparse" in c.claim]
        assert sparse and all(c.verdict.startswith("not a test") for c in sparse)
        assert f"({NOT_LOGGED})" in table1_markdown(table1_frame(runs))
    # a cell with no runs at all is '-', not "no diagnostics"
    assert f"({NOT_LOGGED})" not in table1_markdown(table1_frame(base))
    # the same cell with every seed logged and active is a test, and here supports the claim
    logged = base + [_run("div-dqn", "sparse", 50, k, v, 0.5)
                     for k, v in enumerate([1.0, 0.9, 1.0, 0.9, 1.0])]
    assert len(sparse_strata(logged, "dqn")) == 1
    assert all(c.verdict == "supported" for c in gridworld_claims(logged) if "keeps the sparse"
               in c.claim)


def test_table1_keeps_the_readings_apart_with_active_shares():
    runs = (_cell("div-dqn", [1.0, 0.0], grad_share=0.5)
            + _cell("div-dqn", [0.0, 0.0], grad_share=0.0, obs="raw"))
    df = table1_frame(runs).set_index(["reading", "reward", "size", "method"])
    scaled = df.loc[("scaled", "sparse", 50, "div-dqn")]
    raw = df.loc[("raw", "sparse", 50, "div-dqn")]
    assert scaled["n_seeds"] == 2 and scaled["mean"] == 0.5 and scaled["active_share"] == 1.0
    assert raw["mean"] == 0.0 and raw["active"] == False  # noqa: E712


def test_verdict_by_interval_no_runs_and_the_claim_frame_by_hand():
    col_paper = {"dqn": 0.3, "noisy-dqn": 0.4, "div-dqn": 1.0}
    spread = np.array([0.0, 1.0, 0.0, 1.0, 1.0])  # mean 0.6, 0.4 from the paper's 1.0
    lo, hi = bootstrap_ci(spread)
    assert hi >= 1.0  # the paper's value is inside our interval: reproduced, by the interval
    assert verdict(spread, 1.0, {"div-dqn": 0.6}, col_paper, "div-dqn") == "reproduced"
    tight = np.array([0.6, 0.6, 0.6, 0.6, 0.6])  # the same mean without spread: not
    assert verdict(tight, 1.0, {"div-dqn": 0.6, "dqn": 0.9}, col_paper, "div-dqn") == "not"
    runs = (_cell("dqn", [0.0, 0.2]) + _cell("noisy-dqn", [0.5, 0.5])
            + _cell("div-dqn", [1.0, 0.6], grad_share=0.5))
    v = verdict_frame(runs).set_index(["reward", "size", "method"])
    assert v.loc[("sparse", 100, "dqn"), "verdict"] == "no runs"
    assert v.loc[("sparse", 50, "div-dqn"), "n_seeds"] == 2
    c = claim_frame(runs).set_index("baseline")
    assert c.loc["dqn", "diff"] == pytest.approx(0.7) and c.loc["noisy-dqn", "diff"] == (
        pytest.approx(0.3))
    assert c.loc["dqn", "p_one_sided"] == pytest.approx(1 / 6)  # only {1.0, 0.6} beats 0.7
    assert bool(c.loc["dqn", "div_active"]) is True


def test_mujoco_scores_give_div_cells_their_median_active_share():
    """Three Div-DDPG seeds with shares 1, 1 and 0 (median 1.0), two seeds of a second Div
    method both inactive (0.0), a baseline with no diagnostics ('-')."""
    from divrepro.report.scores import final_scores, scores_markdown

    def run(method: str, seed: int, grad_share: float | None) -> Run:
        progress = pd.DataFrame({"step": np.arange(1, 11) * 100, "return": np.ones(10)})
        if grad_share is not None:
            progress["updates"], progress["grad_share"] = 100, grad_share
            progress["alpha_floor_share"] = 0.0
        spec = {"section": "mujoco", "env": {"task": "SparseReacher"}, "method": method,
                "seed": seed}
        return Run(Path("."), spec, progress, {"steps": 1_000, "last10_return": 1.0})

    runs = ([run("ddpg-div-dis", k, s) for k, s in enumerate([0.5, 0.5, 0.0])]
            + [run("ddpg-div-linear", k, 0.001) for k in range(2)] + [run("ddpg-ou", 0, None)])
    df = final_scores(runs, "mujoco").set_index("method")
    assert df.loc["ddpg-div-dis", "active_share"] == 1.0
    assert df.loc["ddpg-div-linear", "active_share"] == 0.0
    assert np.isnan(df.loc["ddpg-ou", "active_share"])
    md = scores_markdown(final_scores(runs, "mujoco"), "mujoco")
    assert "| 1.00 |" in md and "0.00 (inactive: not a test) |" in md
    assert md.splitlines()[-1].endswith("| - | - | 1 of 1 (100) |")  # OU: no active share,
    # no torso log; its first episode (ending at step 100) already had a reward


def _ddpg_run(task: str, method: str, seed: int, steps: int, success: float = 0.0,
              grad_share: float | None = None, on_back: float | None = None) -> Run:
    progress = pd.DataFrame({"step": np.arange(1, 11) * steps // 10, "return": np.ones(10)})
    if grad_share is not None:
        progress["updates"], progress["grad_share"] = 100, grad_share
        progress["alpha_floor_share"] = 0.0
    if on_back is not None:
        progress["on_back_share"] = on_back
    spec = {"section": "mujoco", "env": {"task": task}, "method": method, "seed": seed}
    return Run(Path("."), spec, progress,
               {"steps": steps, "last10_return": 1.0, "last10_success": success})


def test_mujoco_scores_keep_budgets_apart_and_count_seeds_ending_on_their_back():
    """Two 1M seeds (one ends on its back) and one 20K seed of one cell: two rows."""
    from divrepro.report.scores import final_scores, scores_markdown

    runs = [_ddpg_run("HalfCheetah", "ddpg-ou", 0, 1_000_000, on_back=0.9),
            _ddpg_run("HalfCheetah", "ddpg-ou", 1, 1_000_000, on_back=0.1),
            _ddpg_run("HalfCheetah", "ddpg-ou", 0, 20_000)]
    df = final_scores(runs, "mujoco").set_index("steps")
    assert list(df["seeds"]) == [1, 2]
    assert (df.loc[1_000_000, "on_back"], df.loc[1_000_000, "on_back_logged"]) == (1, 2)
    assert df.loc[20_000, "on_back_logged"] == 0
    md = scores_markdown(final_scores(runs, "mujoco"), "mujoco")
    # ... | on their back | episode length | torso height / lean | finding the reward |
    assert md.splitlines()[-2].endswith("| - | - | - | - |")
    assert md.splitlines()[-1].endswith("| 1 of 2 | - | - | - |")  # dense: no reward search


def test_first_reward_step_on_a_sparse_task_by_hand():
    from divrepro.report.scores import final_scores, scores_markdown

    runs = [_ddpg_run("SparseReacher", "ddpg-ou", k, 1_000) for k in range(3)]
    runs[0].progress["return"] = [0, 0, 3, 0, 1, 0, 0, 0, 0, 0]  # first reward ends at 300
    runs[1].progress["return"] = [0, 0, 0, 0, 0, 0, 0, 2, 0, 0]  # at 800
    runs[2].progress["return"] = 0.0  # never
    df = final_scores(runs, "mujoco")
    assert (df.loc[0, "found"], df.loc[0, "first_reward"]) == (2, 550.0)
    assert scores_markdown(df, "mujoco").endswith("| 2 of 3 (550) |")


def test_mujoco_claims_pool_active_sparse_cells_at_the_paper_budget():
    """SparseReacher at 100K: Div-Dis (active) succeeds in 5 of 5 seeds, OU in 0 of 5:
    supported; Div-Linear inactive: no verdict; a 50K run is not at the paper's budget."""
    from divrepro.report.summary import mujoco_claims

    runs = ([_ddpg_run("SparseReacher", "ddpg-div-dis", k, 100_000, 1.0, 0.5) for k in range(5)]
            + [_ddpg_run("SparseReacher", "ddpg-div-linear", k, 100_000, 1.0, 0.001)
               for k in range(5)]
            + [_ddpg_run("SparseReacher", "ddpg-ou", k, 100_000, 0.0) for k in range(5)]
            + [_ddpg_run("SparseReacher", "ddpg-param", k, 50_000, 0.0) for k in range(5)])
    claims = {c.claim: c for c in mujoco_claims(runs)}
    # parameter noise has no run at the paper's budget; finding and keeping per pair
    assert len(claims) == 4
    where = " (round 1's network)"  # these runs record no network
    dis = claims["Div-DDPG (Dis) succeeds more often than DDPG with OU noise on the sparse "
                 f"tasks (last ten episodes){where}"]
    assert dis.verdict == "supported" and "+1.00" in dis.statistic
    assert "SparseReacher 1.00" in dis.evidence
    # every run is rewarded in its first episode (10% of the budget): finding ties
    found = claims[f"Div-DDPG (Dis) finds the sparse reward sooner than DDPG with OU noise{where}"]
    assert found.verdict == "inconclusive" and "+0.00" in found.statistic
    from divrepro.report.summary import MUJOCO_SPARSE
    from divrepro.sections.mujoco import PAPER_STEPS

    assert MUJOCO_SPARSE == PAPER_STEPS  # the claim's budgets are the section's
    lin = claims["Div-DDPG (Linear) succeeds more often than DDPG with OU noise on the sparse "
                 f"tasks (last ten episodes){where}"]
    assert lin.verdict.startswith("not a test") and "(inactive)" in lin.evidence


def test_posture_figure_only_from_runs_that_logged_the_torso(tmp_path):
    from divrepro.report.figures import mujoco_curves

    assert mujoco_curves([_ddpg_run("SparseReacher", "ddpg-ou", 0, 1_000)], tmp_path,
                         y="on_back_share") == []
    runs = [_ddpg_run("HalfCheetah", m, k, 1_000, on_back=0.5 * k)
            for m in ("ddpg-ou", "ddpg-div-dis") for k in range(2)]
    paths = mujoco_curves(runs, tmp_path, y="on_back_share")
    assert [p.name for p in paths] == ["mujoco_posture.png"] and paths[0].stat().st_size > 0


def test_mujoco_panels_keep_networks_and_budgets_apart():
    from divrepro.report.figures import mujoco_panels

    old = [_ddpg_run("SparseReacher", "ddpg-ou", k, 100_000) for k in range(2)]
    new = _ddpg_run("SparseReacher", "ddpg-ou", 0, 100_000)
    new.spec["network"] = "baselines"
    short = _ddpg_run("SparseReacher", "ddpg-div-dis", 0, 1_000)
    panels = mujoco_panels([*old, new, short])
    assert sorted(panels) == [("SparseReacher", 1_000, "round1"),
                              ("SparseReacher", 100_000, "baselines"),
                              ("SparseReacher", 100_000, "round1")]
    assert len(panels[("SparseReacher", 100_000, "round1")]["ddpg-ou"]) == 2


def _freeway_run(method: str, seed: int, returns: list[float],
                 grad_share: float | None = None) -> Run:
    """Ten episodes over 1M agent steps (one every 100K) with the given returns."""
    progress = pd.DataFrame({"step": np.arange(1, 11) * 100_000, "return": returns})
    if grad_share is not None:
        progress["updates"], progress["grad_share"] = 100, grad_share
        progress["alpha_floor_share"], progress["alpha_cap_share"] = 0.0, 0.5
    # round 2's runs record Eq. 9's tie rule (load.Run.prior_round); A2C's record it too
    spec = {"section": "atari", "env": {"game": "Freeway"}, "method": method, "seed": seed,
            "agent": {"prior_tie": "worst"}}
    return Run(Path("."), spec, progress, {"steps": 1_000_000, "last10_return": 0.0})


def test_freeway_claim_on_first_points_from_active_div_cells_only():
    """Div-A2C (Pro), active, scores first at 100K .. 500K; A2C's seeds at 900K and never
    (censored at the 1M budget): A2C minus Div = (900 + 4 x 1000) / 5 - 300 = +680 thousand
    steps, supported. Div-A2C (Rea)'s term was inactive: no verdict."""
    from divrepro.report.summary import atari_claims

    def scores_from(k: int) -> list[float]:  # a point in every episode from the k-th on
        return [0.0] * (k - 1) + [1.0] * (11 - k)

    runs = ([_freeway_run("div-a2c-pro", s, scores_from(k), 0.5) for s, k in enumerate(range(1, 6))]
            + [_freeway_run("div-a2c-rea", s, scores_from(1), 0.001) for s in range(5)]
            + [_freeway_run("a2c", 0, scores_from(9))]
            + [_freeway_run("a2c", s, [0.0] * 10) for s in range(1, 5)])
    claims = {c.claim: c for c in atari_claims(runs)}
    pro = claims["Div-A2C (Pro) discovers Freeway's reward faster than A2C"]
    assert pro.verdict == "supported" and pro.statistic.startswith(
        "first-point step (thousands), A2C minus Div-A2C (Pro): +680")
    assert ("Vanilla-A2C 900K, none, none, none, none; Div-A2C (Pro) 100K, 200K, 300K, 400K, "
            "500K") in pro.evidence
    assert "alpha at its cap in 50% of updates" in pro.evidence
    assert pro.budget == "1,000,000 steps per seed (10% of the paper's)"
    # 5 against 5 seeds, every Div seed before every A2C seed: 1 of 252 splits
    assert float(pro.statistic.rsplit("p = ", 1)[1]) == pytest.approx(1 / 252, abs=0.002)
    rea = claims["Div-A2C (Rea) discovers Freeway's reward faster than A2C"]
    assert rea.verdict.startswith("not a test") and "(inactive)" in rea.evidence
    # the secondary statistic: episodes ending in the first 30% (100K, 200K, 300K) that score:
    # Pro 3/3, 2/3, 1/3, 0, 0 (mean 0.40), A2C none: +0.40
    early = claims["Div-A2C (Pro) scores in more of its exploration-phase episodes than A2C"]
    assert early.statistic.startswith("share of episodes scoring in the first 30% of the "
                                      "budget, Div-A2C (Pro) minus A2C: +0.40")
    assert "Div-A2C (Pro) 1.00, 0.67, 0.33, 0.00, 0.00" in early.evidence


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_a_claim_with_fewer_than_five_seeds_per_method_gets_no_verdict(n):
    """Up to four seeds a side (the rule's minimum is five, REPRODUCE.md): no verdict, even
    where the interval would decide (every Div seed scores at once, no A2C seed ever)."""
    from divrepro.report.summary import atari_claims

    runs = ([_freeway_run("div-a2c-pro", s, [1.0] * 10, 0.5) for s in range(n)]
            + [_freeway_run("a2c", s, [0.0] * 10) for s in range(5)])
    (pro,) = [c for c in atari_claims(runs) if "(Pro) discovers" in c.claim]
    assert pro.verdict == "undecided: fewer than 5 seeds per method" and pro.statistic == "-"
    assert "Vanilla-A2C none, none, none, none, none; Div-A2C (Pro) 100K" in pro.evidence


def test_atari_scores_show_the_first_point_on_freeway():
    from divrepro.report.scores import final_scores, scores_markdown

    runs = [_freeway_run("a2c", 0, [0.0] * 8 + [1.0, 1.0]), _freeway_run("a2c", 1, [0.0] * 10)]
    df = final_scores(runs, "atari")
    assert (df.loc[0, "found"], df.loc[0, "first_reward"]) == (1, 900_000.0)
    assert scores_markdown(df, "atari").endswith("| - | 1 of 2 (900,000) |")


def test_atari_curves_keep_budgets_apart(tmp_path, monkeypatch):
    """A 100K and a 1M Freeway cell are two panels, not one pooled curve."""
    from divrepro.report import figures

    short = _freeway_run("a2c", 0, [0.0] * 10)
    short.result["steps"] = 100_000
    runs = [short, _freeway_run("a2c", 0, [0.0] * 10), _freeway_run("div-a2c-rea", 0, [1.0] * 10)]
    for r in runs:
        r.spec["family"] = "a2c"
        r.progress["frames"] = 4 * r.progress["step"]
    panels = []
    real = figures.panel_grid
    monkeypatch.setattr(figures, "panel_grid", lambda n, size: panels.append(n) or real(n, size))
    paths = figures.atari_curves(runs, tmp_path)
    assert [p.name for p in paths] == ["atari_a2c_curves.png"] and panels == [2]


def test_score_tables_show_no_active_share_for_a_partly_logged_cell():
    from divrepro.report.scores import _median_share

    assert _median_share(pd.Series([0.9, 0.8])) == pytest.approx(0.85)
    assert np.isnan(_median_share(pd.Series([0.9, np.nan, 0.8])))
    assert np.isnan(_median_share(pd.Series([None, None], dtype=object)))


def test_a_setting_tuned_under_both_spellings_counts_once(tmp_path):
    """`c=0.01` (an alias, before 2026-12-18) and `clip_c=0.01` are one setting and seed."""
    import json

    from divrepro.report.sensitivity import tuned_members

    for name, setting in (("c=0.01", {"c": 0.01}), ("clip_c=0.01", {"clip_c": 0.01})):
        d = tmp_path / name / "seed-1000"
        d.mkdir(parents=True)
        (d / "config.json").write_text(json.dumps(
            {"run": {"seed": 1000, "tune": {"setting": setting}}}))
    members = tuned_members(tmp_path)
    assert [(p, s, path.parent.name) for p, s, path in members] == [
        ({"clip_c": 0.01}, 1000, "c=0.01")]


def test_mujoco_claims_flag_a_saturated_actor_and_a_pinned_alpha_and_split_networks():
    from divrepro.report.summary import mujoco_claims

    div = [_ddpg_run("SparseReacher", "ddpg-div-dis", k, 100_000, 1.0, 0.5) for k in range(5)]
    for r in div:
        r.progress["saturated_share"], r.progress["alpha_cap_share"] = 0.9, 0.8
    base = [_ddpg_run("SparseReacher", "ddpg-ou", k, 100_000, 0.0) for k in range(5)]
    new = [Run(r.path, {**r.spec, "network": "baselines"}, r.progress, r.result)
           for r in div + base]
    claims = mujoco_claims(div + base + new)
    assert len(claims) == 4  # two per network
    assert all("flagged: actor saturated; flagged: alpha pinned at its cap" in c.evidence
               for c in claims)
    assert sum("(round 1's network)" in c.claim for c in claims) == 2


def test_freeway_rounds_never_share_a_div_cell():
    """Round 1's Div-A2C runs (no prior_tie in their config) beside round 2's: only the
    latest round decides; A2C's runs serve both."""
    from divrepro.report.summary import atari_claims

    old = [_freeway_run("div-a2c-pro", s, [0.0] * 10, 0.5) for s in range(5)]
    for r in old:
        r.spec["agent"] = {}  # round 1: no tie rule recorded
    new = [_freeway_run("div-a2c-pro", s, [1.0] * 10, 0.5) for s in range(5)]
    base = [_freeway_run("a2c", s, [0.0] * 10) for s in range(5)]
    (first, _) = [c for c in atari_claims(old + new + base) if "(Pro)" in c.claim]
    assert first.seeds == "5 per method" and first.verdict == "supported"
    assert "none" not in first.evidence.split("Div-A2C (Pro) ")[-1]  # round 1's seeds left out
    (first_old, _) = [c for c in atari_claims(old + base) if "(Pro)" in c.claim]
    assert "(round 1's P and tie rule)" in first_old.claim
    # one name for the cell in the claim, the statistic and the evidence
    assert "A2C minus Div-A2C (Pro) (round 1's P and tie rule)" in first_old.statistic
    assert "; Div-A2C (Pro) (round 1's P and tie rule) none, none" in first_old.evidence
    # round 2 at a shorter budget than round 1's still decides: the round first, then the budget
    short = [_freeway_run("div-a2c-pro", s, [1.0] * 10, 0.5) for s in range(5)]
    short_base = [_freeway_run("a2c", s, [0.0] * 10) for s in range(5)]
    for r in short + short_base:
        r.result["steps"] = 500_000
    (first_short, _) = [c for c in atari_claims(old + base + short + short_base)
                        if "(Pro)" in c.claim]
    assert "round 1" not in first_short.claim and first_short.budget.startswith("500,000")


def test_freeway_rounds_never_share_a_scores_row_an_aggregate_or_a_curve(tmp_path,
                                                                        monkeypatch):
    """Two round-1 and one round-2 Div-A2C (Pro) runs and two A2C runs at one budget: the
    scores table and the rliable aggregate give each round of Eq. 9 its own row (A2C's runs are
    one row: its path did not change), and the A2C-family figure draws a curve per round."""
    from divrepro.report import figures
    from divrepro.report.scores import atari_aggregate, final_scores

    old = [_freeway_run("div-a2c-pro", s, [0.0] * 10) for s in range(2)]
    for r in old:
        r.spec["agent"] = {}  # round 1: no tie rule recorded
    runs = [*old, _freeway_run("div-a2c-pro", 0, [8.0] * 10),
            _freeway_run("a2c", 0, [0.0] * 10), _freeway_run("a2c", 1, [0.0] * 10)]
    for r in runs:
        r.result["last10_return"] = float(r.progress["return"].tail(10).mean())
    rows = final_scores(runs, "atari").set_index("label")
    assert rows["seeds"].to_dict() == {"Vanilla-A2C": 2, "Div-A2C (Pro)": 1,
                                       "Div-A2C (Pro) (round 1's P and tie rule)": 2}
    assert rows.loc["Div-A2C (Pro)", "mean"] == 8.0
    agg = atari_aggregate(runs, reps=50).set_index("label")
    assert agg["seeds"].to_dict() == rows["seeds"].to_dict()
    for r in runs:
        r.spec["family"] = "a2c"
        r.progress["frames"] = 4 * r.progress["step"]
    drawn = []
    real = figures.plt.Axes.plot

    def spy(ax, *args, **kwargs):  # records each curve's legend label and line style
        drawn.append((kwargs.get("label"), kwargs.get("linestyle")))
        return real(ax, *args, **kwargs)

    monkeypatch.setattr(figures.plt.Axes, "plot", spy)
    figures.atari_curves(runs, tmp_path)
    # round 1 dashed, wherever its label sorts
    assert sorted(drawn) == [("Div-A2C (Pro) (n=1)", "-"),
                             ("Div-A2C (Pro) (round 1's P and tie rule) (n=2)", "--"),
                             ("Vanilla-A2C (n=2)", "-")]


def _dense(task: str, method: str, last10s: list[float], grad_share: float | None = None,
           steps: int = 1_000_000, **columns: float) -> list[Run]:
    runs = []
    for k, v in enumerate(last10s):
        r = _ddpg_run(task, method, k, steps, grad_share=grad_share)
        r.spec["network"] = "baselines"
        r.spec.setdefault("agent", {})["actions"] = "unit"  # as config.json records off +-1
        r.result["last10_return"] = v
        for name, value in columns.items():
            r.progress[name] = value
        runs.append(r)
    return runs


def test_dense_panel_claims_read_last_ten_returns_per_task_and_set_inactive_cells_apart():
    """HalfCheetah at 1M steps: Div-Linear (active) 3000-3004 against OU 1000-1004 is
    supported by +2000.0; Div-Dis (inactive) is not a test; a 20K run is not the paper's
    budget; a 4-seed panel is undecided; Humanoid's evidence shows episode length and height."""
    from divrepro.report.summary import mujoco_dense_claims

    runs = (_dense("HalfCheetah", "ddpg-div-linear", [3000.0 + k for k in range(5)], 0.5,
                   on_back_share=0.0)
            + _dense("HalfCheetah", "ddpg-div-dis", [9000.0] * 5, 0.001, on_back_share=0.0)
            + _dense("HalfCheetah", "ddpg-ou", [1000.0 + k for k in range(5)],
                     on_back_share=0.9)
            + _dense("HalfCheetah", "ddpg-param", [0.0] * 5, steps=20_000)
            + _dense("Humanoid", "ddpg-div-linear", [500.0] * 4, 0.5, length=300.0,
                     torso_height=1.2)
            + _dense("Humanoid", "ddpg-ou", [400.0] * 4, length=60.0, torso_height=0.9))
    claims = {c.claim: c for c in mujoco_dense_claims(runs)}
    assert len(claims) == 3  # no parameter noise at 1M; Humanoid has no Div-Dis cell
    lin = claims["Div-DDPG (Linear) ends with a higher return than DDPG with OU noise on "
                 "HalfCheetah (last ten episodes)"]
    assert lin.verdict == "supported" and "+2000.0 (95% CI" in lin.statistic
    assert lin.seeds == "5 per cell" and lin.budget == "HalfCheetah 1,000,000 steps per seed"
    assert ("seeds ending on their back: Div-DDPG (Linear) 0 of 5, DDPG with OU noise 5 of 5"
            in lin.evidence)
    dis = claims["Div-DDPG (Dis) ends with a higher return than DDPG with OU noise on "
                 "HalfCheetah (last ten episodes)"]
    assert dis.verdict.startswith("not a test") and "(inactive)" in dis.evidence
    hum = claims["Div-DDPG (Linear) ends with a higher return than DDPG with OU noise on "
                 "Humanoid (last ten episodes)"]
    assert hum.verdict.startswith("undecided") and hum.seeds == "4 per cell"
    assert "Div-DDPG (Linear) 300 / 1.20, DDPG with OU noise 60 / 0.90" in hum.evidence
    assert "do nothing" not in lin.evidence  # no reference given
    # with the do-nothing policy's return (1002.5 on HalfCheetah), the seeds above it per side
    ref = {c.claim: c for c in mujoco_dense_claims(runs, {"HalfCheetah": 1002.5})}
    assert ref[lin.claim].evidence.endswith(
        "; do nothing scores 1002.5: seeds above it, Div-DDPG (Linear) 5 of 5, "
        "DDPG with OU noise 2 of 5")
    assert "do nothing" not in ref[hum.claim].evidence  # no reference for Humanoid


def test_a_superseded_env_units_run_never_shares_a_cell_with_a_unit_one():
    """Round 2's first Pusher runs (Baselines' network, no ``agent.actions``) learnt in the
    env's units: Run.network sets them apart; a +-1 task's runs need no record."""
    from divrepro.report.load import ENV_ACTIONS

    def net(task: str, agent: dict) -> str:
        spec = {"section": "mujoco", "env": {"task": task}, "method": "ddpg-ou", "seed": 0,
                "network": "baselines", "agent": agent}
        return Run(Path("."), spec, pd.DataFrame(), {}).network

    assert net("Pusher", {}) == ENV_ACTIONS
    assert net("Pusher", {"actions": "unit"}) == "baselines"
    assert net("HalfCheetah", {}) == "baselines"


def test_mujoco_return_panels_draw_the_do_nothing_line_of_their_task(tmp_path, monkeypatch):
    """The reference JSON's do-nothing mean is a dotted line on its task's return panel only."""
    import json

    from divrepro.envs.reference import do_nothing_returns
    from divrepro.report import figures

    path = tmp_path / "returns.json"
    path.write_text(json.dumps({"returns": {"Striker": {"zero": {"mean": -243.5},
                                                        "uniform": {"mean": -353.7}}}}))
    assert do_nothing_returns(path) == {"Striker": -243.5}
    runs = [_ddpg_run(task, "ddpg-ou", 0, 1_000) for task in ("SparseReacher", "Striker")]
    grids = []
    real = figures.panel_grid
    monkeypatch.setattr(figures, "panel_grid",
                        lambda n, size: grids.append(real(n, size)) or grids[-1])
    figures.mujoco_curves(runs, tmp_path, do_nothing=do_nothing_returns(path))
    reacher, striker = grids[0][1]  # panels in sorted order: SparseReacher, Striker
    dotted = [ln for ln in striker.get_lines() if ln.get_linestyle() == ":"]
    assert len(dotted) == 1 and set(dotted[0].get_ydata()) == {-243.5}
    assert dotted[0].get_label() == "do nothing (-243.5)"
    assert not [ln for ln in reacher.get_lines() if ln.get_linestyle() == ":"]


@pytest.mark.parametrize("text", ["{", '{"returns": []}', '{"returns": {}}',
                                  '{"returns": {"Striker": {"uniform": {"mean": 1}}}}'])
def test_a_bad_reference_file_is_refused_before_anything_is_written(text, tmp_path):
    from divrepro.core.errors import UserError
    from divrepro.report.build import build_report

    bad = tmp_path / "returns.json"
    bad.write_text(text)
    with pytest.raises(UserError, match="--references"):
        build_report(tmp_path / "no-runs", tmp_path / "out", references=bad)
    assert not (tmp_path / "out").exists()
