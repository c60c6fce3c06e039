"""The baseline-gap study: variants change the env or the learner as named, runs are marked
as a side study, and the table reads them back."""

import json

import numpy as np
import pandas as pd
import pytest

from divrepro.report.gap import gap_frame, write_gap
from divrepro.report.load import find_runs
from divrepro.runs import read_learner_digest
from divrepro.sections import gridworld_gap as gap


def test_variant_options_are_what_the_variant_names():
    from divrepro.sections.gridworld import GridworldOptions

    assert gap.variant_options("table1") == GridworldOptions(study=("baseline-gap", "table1"),
                                                             preset="round1")
    opts = gap.variant_options("raw-baselines-2018")
    assert opts.obs == "raw" and opts.gamma == 1.0 and opts.timeout_terminal is True
    with pytest.raises(KeyError, match="unknown variant"):
        gap.variant_options("nope")


def test_gap_runs_record_their_variant_and_stay_out_of_section_tables(tmp_path):
    gap.run_gap(tmp_path, ["table1", "goal-37-37", "baselines-2018"], [0, 1], "smoke",
                steps=1_200, log=lambda m: None)
    spec = json.loads((tmp_path / "baselines-2018/gridworld/sparse-50/dqn/seed-1/config.json")
                      .read_text())["run"]
    assert spec["study"] == {"name": "baseline-gap", "variant": "baselines-2018"}
    assert spec["agent"]["gamma"] == 1.0 and spec["env"]["timeout_terminal"] is True
    goal = json.loads((tmp_path / "goal-37-37/gridworld/sparse-50/dqn/seed-0/config.json")
                      .read_text())["run"]["env"]
    assert goal["goal"] == [37, 37] and "timeout_terminal" not in goal
    # the gamma-1 / terminal time-out run really learns differently from Table 1's settings
    a, b = (pd.read_csv(tmp_path / v / "gridworld/sparse-50/dqn/seed-0/progress.csv")
            for v in ("table1", "baselines-2018"))
    assert len(a) == len(b) == 6  # 1,200 steps / the 200-step limit
    # every episode times out with return 0 in both, so the logs agree; the learners must not
    # (gamma 1 and a terminal time-out change every TD target from the first update on)
    digest = {v: read_learner_digest(tmp_path / v / "gridworld/sparse-50/dqn/seed-0")
              for v in ("table1", "baselines-2018")}
    assert digest["table1"] != digest["baselines-2018"]
    with pytest.raises(Exception, match="no finished runs"):
        find_runs(tmp_path)
    df = gap_frame(find_runs(tmp_path, tuning=True))
    assert df["variant"].tolist() == ["table1", "goal-37-37", "baselines-2018"]
    assert df["n_seeds"].tolist() == [2, 2, 2] and (df["steps"] == 1_200).all()
    written = write_gap(tmp_path, tmp_path / "out")
    assert "| goal-37-37 |" in written[1].read_text()
    # the report, given the study's runs beside a section's, writes the same table too
    from support import run_gridworld as run_cell

    from divrepro.report.build import build_report

    section = tmp_path.with_name(tmp_path.name + "-section")  # beside, not inside, the study
    run_cell(section, "sparse", 6, "dqn", [0], "smoke", steps=300)
    build_report([section, tmp_path], section / "rep", pages=False)
    assert (section / "rep/tables/baseline_gap.md").read_text() == written[1].read_text()
    t1 = pd.read_csv(section / "rep/tables/table1.csv").set_index(["reward", "size", "method"])
    assert t1.loc[("sparse", 50, "dqn"), "n_seeds"] == 0  # the study's sparse-50 DQN runs
    assert t1.loc[("sparse", 6, "dqn"), "n_seeds"] == 1  # stay out of Table 1


def test_gap_frame_counts_first_successes_by_hand(tmp_path):
    from divrepro.report.load import Run

    def run(seed: int, success: list[int]) -> Run:
        steps = np.arange(1, len(success) + 1) * 100
        progress = pd.DataFrame({"step": steps, "success": success, "return": success})
        return Run(tmp_path, {"section": "gridworld", "method": "dqn", "seed": seed,
                              "study": {"name": "baseline-gap", "variant": "raw-input"}},
                   progress, {"steps": 1000})

    df = gap_frame([run(0, [0, 0, 1] + [1] * 10), run(1, [0] * 12), run(2, [1] + [0] * 10)])
    row = df.iloc[0]
    assert row["n_seeds"] == 3 and row["seeds_found_goal"] == 2
    assert row["first_success_median"] == 200.0  # first successes at steps 300 and 100
    assert row["success_mean"] == pytest.approx(1 / 3)


def test_gap_command_runs_a_variant_and_writes_the_table(tmp_path):
    import os
    import subprocess
    import sys

    args = [sys.executable, "-m", "divrepro.cli.app", "gap", "--variant", "limit-1000",
            "--seeds", "1", "--steps", "600", "--runs-dir", str(tmp_path / "r"), "--out",
            str(tmp_path)]
    r = subprocess.run(args, capture_output=True, text=True, timeout=300,
                       env={**os.environ, "MPLBACKEND": "Agg"})
    assert r.returncode == 0, r.stderr
    table = pd.read_csv(tmp_path / "tables" / "baseline_gap.csv")
    assert table["variant"].tolist() == ["limit-1000"] and table["steps"].tolist() == [600]
    spec = json.loads((tmp_path / "r/limit-1000/gridworld/sparse-50/dqn/seed-0/config.json")
                      .read_text())["run"]
    assert spec["env"]["max_steps"] == 1000
    bad = subprocess.run([*args[:5], "nope"], capture_output=True, text=True, timeout=120)
    assert bad.returncode != 0 and "unknown --variant" in bad.stderr
