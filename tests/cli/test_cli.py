"""Subprocess smoke runs of the CLI, and its handling of bad input."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ENV = {**os.environ, "MPLBACKEND": "Agg"}


def divrepro(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "divrepro.cli.app", *args], capture_output=True,
                          text=True, cwd=cwd, env=ENV, timeout=600)


@pytest.fixture(scope="module")
def smoke_runs(tmp_path_factory) -> Path:
    runs = tmp_path_factory.mktemp("runs")
    r = divrepro("--numerics", "portable", "gridworld", "--size", "50", "--reward", "sparse",
                 "--method", "div-dqn", "--seeds", "1", "--budget", "smoke",
                 "--runs-dir", str(runs))
    assert r.returncode == 0, r.stderr
    r = divrepro("gridworld", "--size", "12", "--budget", "smoke", "--seeds", "2",
                 "--runs-dir", str(runs))
    assert r.returncode == 0, r.stderr
    return runs


def test_gridworld_smoke_writes_the_contract(smoke_runs):
    d = smoke_runs / "gridworld" / "sparse-50" / "div-dqn" / "seed-0"
    for name in ("config.json", "progress.csv", "visits.npz", "result.json"):
        assert (d / name).is_file(), name
    assert len(list((smoke_runs / "gridworld").glob("*-12/*/seed-*"))) == 12
    # every run records its numerics; --numerics portable capped the three libraries
    import json

    num = json.loads((d / "config.json").read_text())["meta"]["numerics"]
    assert num["mode"] == "portable" and num["isa"] == "AVX2" and num["cpu"]
    assert num["env"]["ONEDNN_MAX_CPU_ISA"] == "AVX2" and num["threads"] == 1
    other = smoke_runs / "gridworld" / "sparse-12" / "dqn" / "seed-0" / "config.json"
    assert json.loads(other.read_text())["meta"]["numerics"]["mode"] == "native"


def test_rerun_skips_finished(smoke_runs):
    r = divrepro("gridworld", "--size", "50", "--reward", "sparse", "--method", "div-dqn",
                 "--seeds", "1", "--budget", "smoke", "--runs-dir", str(smoke_runs))
    assert r.returncode == 0 and "already finished" in r.stdout + r.stderr


def test_report_writes_tables_and_figures(smoke_runs, tmp_path):
    out = tmp_path / "report"
    r = divrepro("report", "--runs-dir", str(smoke_runs), "--out", str(out))
    assert r.returncode == 0, r.stderr
    # the default runs use round 2's presets: their figures carry the condition's name
    for name in ("tables/table1.md", "tables/table1.csv", "tables/table1.tex",
                 "figures/heatmap_sparse_50_scaled-round2.png",
                 "figures/heatmap_deceptive_12_scaled-round2.png",
                 "figures/gridworld_curves_scaled-round2.png", "index.html", "README.md"):
        assert (out / name).is_file(), name
    md = (out / "tables" / "table1.md").read_text()
    assert "- [paper 0.604]" in md  # deceptive 100x100 has no runs: shown as '-'
    assert "(n=2)" in md
    machines = (out / "tables" / "machines.md").read_text()  # which CPUs made the runs
    assert "portable (1)" in machines and "native (12)" in machines


def test_help_and_version():
    r = divrepro("--version")
    assert r.returncode == 0 and r.stdout.startswith("divrepro ")
    r = divrepro("gridworld", "--help")
    assert r.returncode == 0
    for option in ("--size", "--reward", "--method", "--seeds", "--seed", "--budget", "--steps",
                   "--runs-dir", "default: paper", "default: runs"):
        assert option in r.stdout, option


@pytest.mark.parametrize("args", [
    ["gridworld", "--size", "0"],
    ["gridworld", "--size", "-3"],
    ["gridworld", "--size", "abc"],
    ["gridworld", "--size", "1000000", "--budget", "smoke"],
    ["gridworld", "--reward", "dense"],
    ["gridworld", "--method", "ppo"],
    ["gridworld", "--seeds", "x"],
    ["gridworld", "--seeds", "0"],
    ["gridworld", "--seed", "-1"],
    ["gridworld", "--seed", "18446744073709551616"],  # once a traceback from core/rng.py
    ["gridworld", "--seeds", "2", "--seed", "1"],
    ["gridworld", "--seeds", "1000000"],  # refused before it allocates: memory
    ["mujoco", "--task", "SparseHalfCheetah", "--seeds", "1000000"],
    ["gridworld", "--runs-dir", ""],  # an empty path is not the current directory
    ["report", "--out", ""],
    ["tune", "gridworld", "--size", "10", "--method", "div-dqn", "--grid", "c=-1"],
    ["tune", "gridworld", "--size", "10", "--method", "dqn", "--grid", "lr=-1e-4"],
    ["tune", "gridworld", "--size", "10", "--method", "div-dqn", "--grid", "clip_c=0.01",
     "--setting", "clip_c=0.1"],  # one knob both crossed and an alternative
    ["tune", "gridworld", "--size", "10", "--method", "div-dqn", "--setting", "rule"],
    ["gridworld", "--timeouts", "sometimes"],
    ["--numerics", "fast", "gridworld"],
    ["sweep", "gridworld", "--size", "10", "--cpus-per-task", "0"],
    ["sweep", "gridworld", "--size", "10", "--gpus-per-task", "-1"],
    ["verify", ""],
    ["verify", "does-not-exist"],
    ["gridworld", "--budget", "huge"],
    ["gridworld", "--steps", "0"],
    ["gridworld", "--runs-dir", "/proc/forbidden"],
    ["report", "--runs-dir", "does-not-exist"],
    ["report", "--runs-dir", "."],
    ["report", "--references", "missing.json"],
    ["report", "--references", ""],
])
def test_bad_input_is_one_line_without_traceback(args, tmp_path):
    """In this process, through the entry point itself (sys.exit, stderr and all)."""
    from support import cli

    (tmp_path / "keep.txt").write_text("untouched")
    code, _, err = cli(*args, cwd=tmp_path)
    assert code != 0
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("divrepro: error:"), err
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.txt"]


@pytest.mark.parametrize("command", [["mujoco"], ["sweep", "mujoco"], ["tune", "mujoco"]])
@pytest.mark.parametrize("option, refusal", [
    (["--actions", "raw", "--network", "round1"], "unknown --actions 'raw'; choose from"),
    (["--network", "bogus"], "unknown --network 'bogus'"),
])
def test_every_mujoco_command_takes_the_sections_options(command, option, refusal, tmp_path):
    """--network and --actions are declared once (cli/options.py MUJOCO_OPTIONS) and reach
    MujocoOptions from training, sweeping and tuning alike: its own refusal, not Typer's."""
    from support import cli

    # (a short budget, so that a command that let the value through ends soon, failing)
    code, _, err = cli(*command, "--task", "Pusher", "--method", "ddpg-ou", "--seeds", "1",
                       "--steps", "100", *option, cwd=tmp_path)
    assert code == 2 and refusal in err, err


def test_conflicting_config_is_refused_and_untouched(smoke_runs):
    d = smoke_runs / "gridworld" / "sparse-50" / "div-dqn" / "seed-0" / "progress.csv"
    before = d.read_bytes()
    r = divrepro("gridworld", "--size", "50", "--reward", "sparse", "--method", "div-dqn",
                 "--seeds", "1", "--steps", "123", "--runs-dir", str(smoke_runs))
    assert r.returncode == 2 and "different configuration" in r.stderr
    assert d.read_bytes() == before


def test_report_on_a_malformed_run_is_one_line(tmp_path):
    bad = tmp_path / "runs" / "gridworld" / "sparse-8" / "dqn" / "seed-0"
    bad.mkdir(parents=True)
    (bad / "result.json").write_text("{}")
    (bad / "config.json").write_text("{not json")
    r = divrepro("report", "--runs-dir", str(tmp_path / "runs"), "--out", str(tmp_path / "out"))
    assert r.returncode == 2 and r.stderr.startswith("divrepro: error: malformed run directory")
    assert r.stderr.count("\n") == 1 and not (tmp_path / "out").exists()


def test_bench_without_sb3_says_how_to_install_it(capsys):
    """The hint names the extra: rich must not eat "[bench]" as markup."""
    from divrepro.bench.gridworld import BenchRow
    from divrepro.cli.bench import print_bench

    print_bench("t", [BenchRow("divrepro dqn", 1, 100.0, 1)], {"cpus": "2"}, sb3_asked=True,
                as_json=True)
    assert "pip install -e '.[bench]'" in capsys.readouterr().err


def test_bench_json_prints_one_object_per_row():
    import json

    r = divrepro("bench", "gridworld", "--json", "--method", "dqn", "--seeds", "1", "--seeds",
                 "2", "--steps", "200", "--warmup", "32", "--no-sb3", "--size", "10")
    assert r.returncode == 0, r.stderr
    rows = [json.loads(line) for line in r.stdout.splitlines()]
    assert [(x["implementation"], x["method"], x["seeds"]) for x in rows] == [
        ("divrepro", "dqn", 1), ("divrepro", "dqn", 2)]
    assert all(x["steps_per_s"] > 0 and x["x_sb3"] is None for x in rows)
    # the machine beside every figure: rows from two CPUs are never one machine's
    assert all(x["cpu"] and x["isa"] and x["numerics"] == "native" for x in rows)
    assert rows[0]["x_own_1_seed"] == 1.0
    assert rows[1]["steps_per_s"] == pytest.approx(2 * rows[1]["steps_per_s_each_seed"], abs=0.2)


def test_interrupted_report_says_so_in_one_line(tmp_path):
    """Ctrl-C inside a command (here: while the report is being built) is one line, exit 130."""
    code = ("import sys, divrepro.report.build as b\n"
            "def stop(*a, **k):\n    raise KeyboardInterrupt\n"
            "b.build_report = stop\n"
            f"sys.argv = ['divrepro', 'report', '--runs-dir', {str(tmp_path)!r}]\n"
            "from divrepro.cli.app import main\nmain()\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=ENV,
                       timeout=120)
    assert r.returncode == 130
    assert r.stderr.strip().splitlines() == [
        "divrepro: interrupted; every file already written is complete (each is written whole "
        "or not at all); run the same command again to finish"]


def test_bench_atari_json_times_both_precisions():
    import json

    # the fewest timed steps it takes (10 A2C updates a precision): bf16 is emulated here
    r = divrepro("bench", "atari", "--json", "--method", "a2c", "--steps", "80", "--warmup",
                 "80", "--no-sb3")
    assert r.returncode == 0, r.stderr
    rows = [json.loads(line) for line in r.stdout.splitlines()]
    assert [(x["implementation"], x["method"], x["precision"]) for x in rows] == [
        ("divrepro", "a2c", "fp32"), ("divrepro", "a2c", "bf16")]
    assert all(x["steps_per_s"] > 0 and "x_sb3" in x for x in rows)
    from support import cli

    code, _, err = cli("bench", "atari", "--precision", "fp16", "--no-sb3")
    assert code == 2 and "--precision" in err


def test_timeouts_terminal_is_recorded_and_runs_apart(tmp_path):
    """`--timeouts terminal` reaches the env (a time-out ends the episode as terminal) and
    config.json; the report keeps such runs in a table of their own."""
    from support import cli

    from divrepro.report.load import find_runs

    for conv in ("terminal", "bootstrap"):
        code, _, err = cli("gridworld", "--size", "4", "--reward", "sparse", "--method", "dqn",
                           "--seeds", "1", "--steps", "300", "--timeouts", conv,
                           "--runs-dir", str(tmp_path / conv))
        assert code == 0, err
    (terminal,) = find_runs(tmp_path / "terminal")
    (boot,) = find_runs(tmp_path / "bootstrap")
    assert terminal.spec["env"]["timeout_terminal"] is True
    assert "timeout_terminal" not in boot.spec["env"]  # round 1's configs still match
    # round 2 has tuned both conventions: each run takes its own convention's presets
    assert (terminal.reading, boot.reading) == ("scaled-terminal-round2", "scaled-round2")
    assert (terminal.spec["preset"], boot.spec["preset"]) == ("round2-scaled-terminal",
                                                               "round2-scaled")


def test_under_portable_numerics_a_ddpg_member_equals_its_run_alone(tmp_path):
    """Member 3 of a Pusher ensemble of 4 against seed 3 trained alone, both under
    ``--numerics portable``. Natively they part from the first episode on some CPUs (the AMD
    EPYC 25/1, 2026-12-22): MKL's native matrix products round by where a member's rows start
    in memory; its reproducible path (MKL_CBWR) does not. STEP=humanoid of
    scripts/mujoco_r2.sh splits a cell across processes on the strength of this."""
    import json

    import pandas as pd

    def seed3(runs: Path, *seeds: str) -> tuple[str, pd.DataFrame]:
        r = divrepro("--numerics", "portable", "mujoco", "--task", "Pusher", "--method",
                     "ddpg-div-dis", *seeds, "--steps", "300", "--runs-dir", str(runs))
        assert r.returncode == 0, r.stderr
        d = runs / "mujoco" / "Pusher" / "ddpg-div-dis" / "seed-3"
        return (json.loads((d / "result.json").read_text())["learner_sha256"],
                pd.read_csv(d / "progress.csv").drop(columns="wall_time"))

    (w_four, log_four), (w_alone, log_alone) = (seed3(tmp_path / "four", "--seeds", "4"),
                                                seed3(tmp_path / "alone", "--seed", "3"))
    pd.testing.assert_frame_equal(log_four, log_alone)
    assert w_four == w_alone
