"""Atari through the CLI and the report; resume; the rliable aggregate on hand-made runs."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
from support import atari_dqn_config, cli, run_atari

from divrepro.algos import a2c, a2c_trainer, dqn_trainer
from divrepro.envs.atari import make_env
from divrepro.report.build import build_report
from divrepro.report.load import Run
from divrepro.report.scores import atari_aggregate, human_normalised
from divrepro.runs import checkpoint

CLI = [sys.executable, "-m", "divrepro.cli.app"]


def test_atari_cli_smoke_then_skip_and_bad_inputs(tmp_path):
    runs = tmp_path / "runs"
    cmd = CLI + ["atari", "--game", "Qbert", "--method", "div-a2c-rea", "--seeds", "1",
                 "--budget", "smoke", "--device", "cpu", "--runs-dir", str(runs)]
    env = {**os.environ, "COLUMNS": "200"}
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env)
    assert r.returncode == 0, r.stderr
    seed_dir = runs / "atari" / "Qbert" / "div-a2c-rea" / "seed-0"
    spec = json.loads((seed_dir / "config.json").read_text())["run"]
    assert spec["env"]["sticky_actions"] == 0.0 and spec["agent"]["n_priors"] == 5
    assert spec["agent"]["prior_target"] == "soft"
    assert json.loads((seed_dir / "result.json").read_text())["steps"] == 500  # the smoke budget
    progress = pd.read_csv(seed_dir / "progress.csv")
    assert {"grad_share", "alpha_floor_share", "clipped_share"} <= set(progress.columns)
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env)
    assert r.returncode == 0 and "already finished" in r.stdout + r.stderr
    # only its config.json is read: the fewest steps an A2C update takes (16 envs x 5)
    argmax = [*cmd[:-1], str(tmp_path / "argmax"), "--prior-target", "argmax", "--steps", "80"]
    r = subprocess.run(argmax, capture_output=True, text=True, timeout=600, env=env)
    assert r.returncode == 0, r.stderr
    spec = json.loads((tmp_path / "argmax" / "atari" / "Qbert" / "div-a2c-rea" / "seed-0"
                       / "config.json").read_text())["run"]
    assert spec["agent"]["prior_target"] == "argmax"
    for bad in (["--game", "Pong"], ["--method", "ppo"], ["--budget", "huge"],
                ["--steps", "0"], ["--device", "tpu"], ["--replay-size", "5"],
                ["--buffer-size", "5"], ["--prior-target", "hard"], ["--precision", "fp16"]):
        code, _, err = cli("atari", *bad, "--runs-dir", str(runs))  # in this process
        assert code == 2 and err.count("\n") == 1, (bad, err)
        assert "Traceback" not in err


def test_report_renders_atari_curves_and_scores(tmp_path):
    for method in ("a2c", "div-a2c-pro", "dqn"):
        run_atari(tmp_path / "runs", "CartPole-v1", method, [0, 1], "smoke", steps=3_000,
                    device="cpu")
    written = build_report(tmp_path / "runs", tmp_path / "rep")
    names = {p.name for p in written}
    assert {"atari_a2c_curves.png", "atari_dqn_curves.png", "atari_scores.md"} <= names
    table = (tmp_path / "rep" / "tables" / "atari_scores.md").read_text()
    assert "Div-A2C (Pro) | 2 | 3,000" in table


def test_human_normalised_by_hand():
    assert human_normalised(29.6, "Freeway") == pytest.approx(1.0)
    assert human_normalised(227.8, "Alien") == pytest.approx(0.0)
    assert human_normalised(0.5 * 1187.5, "Venture") == pytest.approx(0.5)


def _fake(game: str, method: str, seed: int, last10: float) -> Run:
    spec = {"section": "atari", "env": {"game": game}, "method": method, "seed": seed,
            "family": "dqn"}
    return Run(Path("."), spec, pd.DataFrame(), {"last10_return": last10, "steps": 100})


def test_atari_aggregate_iqm_matches_hand_value():
    # four runs on one game with normalised scores 0, 0.1, 0.2, 1.0: the IQM is the mean of
    # the middle two = 0.15
    runs = [_fake("Freeway", "dqn", k, 29.6 * v) for k, v in enumerate([0.0, 0.1, 0.2, 1.0])]
    agg = atari_aggregate(runs, reps=200)
    row = agg.iloc[0]
    assert row["games"] == 1 and row["seeds"] == 4
    assert row["iqm"] == pytest.approx(0.15)
    assert row["ci_low"] <= 0.15 <= row["ci_high"]


def test_atari_aggregate_keeps_budgets_apart():
    short = [_fake("Freeway", "a2c", k, 0.0) for k in range(2)]
    long = Run(Path("."), short[0].spec, pd.DataFrame(), {"last10_return": 29.6, "steps": 1000})
    agg = atari_aggregate([*short, long], reps=50)
    assert list(agg["steps"]) == [100, 1000] and list(agg["seeds"]) == [2, 1]
    assert list(agg["iqm"]) == pytest.approx([0.0, 1.0])


@pytest.mark.parametrize("family", ["dqn", "a2c"])
def test_resume_continues_from_a_checkpoint(family):
    if family == "dqn":
        cfg = atari_dqn_config(method="div-dqn-dis", total_steps=600, learning_starts=100,
                                 buffer_size=600)

        def make():
            return dqn_trainer.FrameDQNTrainer(cfg, lambda: make_env("CartPole-v1", 1), 0)
    else:
        cfg = a2c.A2CConfig(method="div-a2c-pro", total_steps=1_600, num_envs=4, prior_every=2)

        def make():
            return a2c_trainer.A2CTrainer(cfg, lambda n: make_env("CartPole-v1", n), 0)
    part = make()
    part.run(until=cfg.total_steps // 2)
    blob = checkpoint.encode(checkpoint.split(part.state_dict(), 0))
    resumed = make()
    resumed.load_state_dict(checkpoint.merge([checkpoint.decode(blob)]))
    # the whole state: networks, optimiser, replay, RNG streams, alpha, priors, counters
    assert_same_state(resumed.state_dict(), part.state_dict())
    if family == "a2c":
        assert len(resumed.learner.priors) == len(part.learner.priors) > 0
    resumed.run()
    assert resumed.finished and resumed.rows[0][-1]["step"] <= cfg.total_steps
    again = make()  # the same checkpoint resumed twice continues the same way
    again.load_state_dict(checkpoint.merge([checkpoint.decode(blob)]))
    again.run()

    def strip(rows: list[dict]) -> str:  # as JSON, so NaN distances compare equal
        return json.dumps([{k: v for k, v in r.items() if k != "wall_time"} for r in rows])

    assert strip(again.rows[0]) == strip(resumed.rows[0])



def assert_same_state(a, b, path: str = "") -> None:
    """Two trainer states equal leaf by leaf (tensors, arrays, RNG states, numbers), apart
    from the wall-clock time."""
    if isinstance(a, dict):
        assert set(a) == set(b), path
        for k in a:
            if k != "elapsed":
                assert_same_state(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same_state(x, y, f"{path}[{i}]")
    elif isinstance(a, torch.Tensor):
        assert torch.equal(a, b), path
    elif isinstance(a, np.ndarray):
        np.testing.assert_array_equal(a, b, err_msg=path)
    elif isinstance(a, float) and np.isnan(a):
        assert np.isnan(b), path
    else:
        assert a == b, path


def test_a_real_ale_run_resumed_twice_continues_the_same_way():
    """Freeway, Div-DQN: a checkpoint at step 150 resumed twice gives identical rows and states
    (a resumed ALE run starts a fresh episode, so it is compared with itself)."""
    cfg = atari_dqn_config(method="div-dqn-dis", total_steps=300, learning_starts=100,
                             buffer_size=300, train_freq=4)

    def make():
        return dqn_trainer.FrameDQNTrainer(cfg, lambda: make_env("Freeway", 1), 0)

    part = make()
    part.run(until=150)
    blob = checkpoint.encode(checkpoint.split(part.state_dict(), 0))
    twice = []
    for _ in range(2):
        t = make()
        t.load_state_dict(checkpoint.merge([checkpoint.decode(blob)]))
        assert t.step == 150
        t.run()
        twice.append(t)
        t.close()
    part.close()
    assert twice[0].finished and twice[0].learner.updates > 0
    assert_same_state(twice[0].state_dict(), twice[1].state_dict())


def test_atari_cli_resumes_a_killed_freeway_run(tmp_path):
    """`divrepro atari` killed (SIGKILL) after its first checkpoint; the same command again
    resumes it (history.log says so) and finishes it."""
    import signal
    import time

    runs = tmp_path / "runs"
    cmd = CLI + ["atari", "--game", "Freeway", "--method", "dqn", "--seeds", "1", "--budget",
                 "smoke", "--steps", "800", "--checkpoint-every", "300", "--device", "cpu",
                 "--runs-dir", str(runs)]
    seed_dir = runs / "atari" / "Freeway" / "dqn" / "seed-0"
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while not (seed_dir / "checkpoint.pt").exists() and time.time() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, "the run finished before the kill"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (seed_dir / "result.json").exists()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    events = [line.split()[2] for line in (seed_dir / "history.log").read_text().splitlines()]
    assert events[0] == "start" and "resume" in events and events[-1] == "finish", events
    assert json.loads((seed_dir / "result.json").read_text())["steps"] == 800
    # a Freeway episode lasts 2,048 agent steps, so none has ended yet: the header alone
    assert list(pd.read_csv(seed_dir / "progress.csv").columns[:2]) == ["step", "frames"]
