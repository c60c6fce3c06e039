"""`divrepro tune`: a grid on tuning seeds, written as ordinary runs plus a sensitivity table."""

import json
import os
import subprocess
import sys

import pandas as pd

ENV = {**os.environ, "MPLBACKEND": "Agg"}


def divrepro(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "divrepro.cli.app", *args], capture_output=True,
                          text=True, env=ENV, timeout=600)


def test_tune_smoke_writes_members_and_sensitivity(tmp_path):
    args = ["tune", "gridworld", "--size", "10", "--reward", "sparse", "--method", "div-dqn",
            "--grid", "delta=1e-4,1e-2", "--grid", "c=0.01", "--seeds", "2", "--budget",
            "smoke", "--runs-dir", str(tmp_path)]
    r = divrepro(*args)
    assert r.returncode == 0, r.stderr
    method_dir = tmp_path / "tune" / "gridworld" / "sparse-10" / "div-dqn"
    members = sorted(method_dir.glob("*/seed-*/result.json"))
    assert [p.parent.relative_to(method_dir).as_posix() for p in members] == [
        # the alias c is recorded under its field name, clip_c (core/knobs.py)
        "delta=0.0001,clip_c=0.01/seed-1000", "delta=0.0001,clip_c=0.01/seed-1001",
        "delta=0.01,clip_c=0.01/seed-1000", "delta=0.01,clip_c=0.01/seed-1001"]
    run = json.loads((members[2].parent / "config.json").read_text())["run"]
    assert run["agent"]["div"]["delta"] == 0.01 and run["tune"]["setting"]["clip_c"] == 0.01
    progress = pd.read_csv(members[2].parent / "progress.csv")
    assert progress["updates"].sum() > 1_000 and progress["grad_share"].notna().any()
    table = pd.read_csv(method_dir / "sensitivity.csv")
    assert table["seeds"].tolist() == [2, 2] and table["active_share"].notna().all()
    assert (method_dir / "sensitivity.png").stat().st_size > 5_000
    # round 2's pooled choice over every tuned cell (one here)
    from support import cli

    code, _, err = cli("tune", "choose", "--runs-dir", str(tmp_path))
    assert code == 0, err
    pooled = pd.read_csv(tmp_path / "tune" / "gridworld" / "pooled_div-dqn.csv")
    assert pooled["runs"].tolist() == [2, 2] and pooled["cells"].tolist() == [1, 1]
    assert "div-dqn: {" in err  # the console writes to stderr
    # a rerun trains nothing; the report leaves tuning runs out
    again = divrepro(*args)
    assert again.returncode == 0 and "resuming" not in again.stderr
    report = divrepro("report", "--runs-dir", str(tmp_path), "--out", str(tmp_path / "rep"))
    assert report.returncode != 0 and "no finished runs" in report.stderr


def test_tune_refuses_evaluation_seeds_and_bad_knobs(tmp_path):
    base = ["tune", "gridworld", "--size", "10", "--reward", "sparse", "--budget", "smoke",
            "--runs-dir", str(tmp_path)]
    r = divrepro(*base, "--method", "dqn", "--seed", "3")
    assert r.returncode == 2 and "tuning seeds start at 1000" in r.stderr
    r = divrepro(*base, "--method", "dqn", "--grid", "delta=1e-3")
    assert r.returncode == 2 and "no diversity term" in r.stderr
    r = divrepro(*base, "--method", "dqn", "--grid", "speed=3")
    assert r.returncode == 2 and "--grid: unknown knob 'speed'" in r.stderr


def test_tune_mujoco_batches_div_ddpg_settings_and_refuses_foreign_knobs(tmp_path):
    args = ["tune", "mujoco", "--task", "SparseReacher", "--method", "ddpg-div-dis",
            "--grid", "delta=0.05,1.0", "--grid", "c=0.5", "--seeds", "1", "--steps", "300",
            "--runs-dir", str(tmp_path)]
    r = divrepro(*args)
    assert r.returncode == 0, r.stderr
    method_dir = tmp_path / "tune" / "mujoco" / "SparseReacher" / "ddpg-div-dis"
    members = sorted(method_dir.glob("*/seed-*/result.json"))
    assert [p.parent.parent.name for p in members] == ["delta=0.05,clip_c=0.5",
                                                       "delta=1,clip_c=0.5"]
    history = [(p.parent / "history.log").read_text() for p in members]
    pids = {line.split("pid=")[1].split()[0] for h in history for line in h.splitlines()}
    assert len(pids) == 1  # the two settings trained as one ensemble, in one process
    progress = pd.read_csv(members[1].parent / "progress.csv")
    assert progress["grad_share"].notna().any()
    table = pd.read_csv(method_dir / "sensitivity.csv")
    assert table["seeds"].tolist() == [1, 1] and table["active_share"].notna().all()
    r = divrepro(*args[:5], "ddpg-ou", "--grid", "lr=1e-3", *args[10:])
    assert r.returncode == 2 and "ddpg-ou has no lr to tune" in r.stderr


def test_tune_mujoco_records_the_action_space_it_was_given(tmp_path):
    """Under --actions env a Pusher member's config reads the env's units (no agent.actions;
    sections/mujoco.py), not the baselines network's default, unit."""
    r = divrepro("tune", "mujoco", "--task", "Pusher", "--method", "ddpg-ou", "--grid",
                 "ou_sigma=0.2", "--seeds", "1", "--steps", "200", "--actions", "env",
                 "--runs-dir", str(tmp_path))
    assert r.returncode == 0, r.stderr
    [config] = (tmp_path / "tune" / "mujoco" / "Pusher" / "ddpg-ou").glob("*/seed-*/config.json")
    run = json.loads(config.read_text())["run"]
    assert run["network"] == "baselines" and "actions" not in run["agent"]


def test_settings_are_alternatives_crossed_with_the_grid():
    """``--setting`` points (one value per knob) are not a product: each is crossed with the
    ``--grid`` product, the settings varying slowest; names are the setting directories'."""
    import pytest

    from divrepro.core.errors import UserError
    from divrepro.core.knobs import grid_points, parse_grid, parse_settings, setting_name

    settings = parse_settings(["rule=fixed,alpha0=0.01", "rule=distance,delta=1e-3"])
    assert settings == [{"rule": "fixed", "alpha_init": 0.01},
                        {"rule": "distance", "delta": 0.001}]
    points = grid_points(parse_grid(["lr=5e-4,1e-4"]), settings)
    assert [setting_name(p) for p in points] == [
        "lr=0.0005,rule=fixed,alpha_init=0.01", "lr=0.0001,rule=fixed,alpha_init=0.01",
        "lr=0.0005,rule=distance,delta=0.001", "lr=0.0001,rule=distance,delta=0.001"]
    assert grid_points({}, settings) == settings and grid_points({}) == [{}]
    for bad in (["c=0.1,clip_c=0.2"], ["rule=fixed", "rule=fixed"], ["lr=x"], ["nope=1"]):
        with pytest.raises(UserError):
            parse_settings(bad)
    with pytest.raises(UserError, match="both set lr"):
        grid_points({"lr": [1e-3]}, [{"lr": 1e-4}])
