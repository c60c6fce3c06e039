"""`divrepro verify`: committed runs rebuilt from their config.json and rerun, bit for bit."""

import subprocess
import sys

from support import run_gridworld

from divrepro.verify import cell_verdicts, find_committed, rebuild, verify


def test_verify_finds_reruns_identical_and_says_when_one_differs(tmp_path):
    committed, scratch = tmp_path / "committed", tmp_path / "scratch"
    run_gridworld(committed, "sparse", 6, "div-dqn", [0, 1], "smoke", steps=400,
                  log=lambda m: None)
    rows = verify(committed, scratch)
    assert [(r["seed"], r["rebuilt"], r["identical"], r["learner_compared"]) for r in rows] == [
        (0, True, True, True), (1, True, True, True)]
    assert rows[0]["committed_cpu"].endswith("(native)")
    # one committed episode changed: that seed differs, the other is still identical
    progress = committed / "gridworld/sparse-6/div-dqn/seed-1/progress.csv"
    lines = progress.read_text().splitlines()
    head, first = lines[0].split(","), lines[1].split(",")
    first[head.index("length")] = str(int(first[head.index("length")]) + 1)
    progress.write_text("\n".join([lines[0], ",".join(first), *lines[2:]]) + "\n")
    rows = verify(committed, tmp_path / "scratch2", seeds=[0, 1])
    assert [r["identical"] for r in rows] == [True, False]
    (cell,) = cell_verdicts(rows)
    assert cell["identical"] == 1 and cell["within"] is True  # same last-10 returns


def test_spec_gaps_tell_a_changed_field_from_one_added_since():
    from divrepro.verify import spec_gaps

    old = {"agent": {"lr": 1e-4, "div": {"clip_c": 0.01}}, "seed": 0}
    new = {"agent": {"lr": 1e-4, "div": {"clip_c": 0.01}, "precision": "fp32"}, "seed": 0}
    assert spec_gaps(old, new) == ([], ["/agent/precision"])
    new["agent"]["div"]["clip_c"] = 0.1
    assert spec_gaps(old, new) == (["/agent/div/clip_c"], ["/agent/precision"])


def test_rebuild_gives_back_each_sections_cell_and_options(tmp_path):
    from divrepro.sections.atari import AtariOptions

    run = {"section": "atari", "env": {"game": "Freeway"}, "method": "div-a2c-rea",
           "agent": {"total_steps": 500, "prior_target": "soft", "precision": "fp32"}}
    section, cell, opts, steps = rebuild(run)
    assert (section.name, cell, steps) == ("atari", "Freeway", 500)
    # a run from before --prior-tie ran round 1's tie rule
    assert opts == AtariOptions(prior_target="soft", precision="fp32", prior_tie="middle")
    run["agent"]["prior_tie"] = "worst"
    assert rebuild(run)[2].prior_tie == "worst"
    from divrepro.sections.mujoco import MujocoOptions

    mujoco = {"section": "mujoco", "env": {"task": "SparseReacher"}, "method": "ddpg-ou",
              "agent": {"total_steps": 1_000}}
    assert rebuild(mujoco)[2] == MujocoOptions("round1")  # no "network": round 1's
    assert rebuild({**mujoco, "network": "baselines"})[2] == MujocoOptions("baselines")
    # a +-2 task's run that records no action space learnt in the env's units
    pusher = {**mujoco, "env": {"task": "Pusher"}, "network": "baselines"}
    assert rebuild(pusher)[2] == MujocoOptions("baselines", actions="env")
    unit = {**pusher, "agent": {"total_steps": 1_000, "actions": "unit"}}
    assert rebuild(unit)[2] == MujocoOptions("baselines", actions="unit")
    section, cell, opts, steps = rebuild(pusher)  # and its rebuilt spec is the committed one
    spec = section.run_spec(cell, "ddpg-ou", 0, "paper", section.config(cell, "ddpg-ou",
                                                                       steps, opts), opts)
    assert "actions" not in spec["agent"] and spec["network"] == "baselines"


def test_verify_cli_exits_0_when_identical_and_names_the_cpus(tmp_path):
    committed = tmp_path / "committed"
    run_gridworld(committed, "deceptive", 6, "dqn", [0], "smoke", steps=300, log=lambda m: None)
    assert len(find_committed(committed, cell="deceptive-6")) == 1
    r = subprocess.run([sys.executable, "-m", "divrepro.cli.app", "verify", str(committed)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "identical" in r.stdout and "1 of 1 runs identical" in r.stderr
    assert "native" in r.stdout  # the numerics of both sides, beside the verdict
