"""Sweeps: two at once over one runs directory, and a Ray sweep that survives a killed worker."""

import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from support import run_gridworld as run_cell

from divrepro.runs import read_learner_digest

# Ray >= 2.61 requires token authentication for every cluster: a fresh token per test session,
# shared by the head and the sweep's driver through the environment.
ENV = {**os.environ, "MPLBACKEND": "Agg", "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0",
       "RAY_AUTH_MODE": "token", "RAY_AUTH_TOKEN": secrets.token_hex(16)}
STEPS = "800"


def _sweep(runs: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "divrepro.cli.app", "sweep", "gridworld", "--size", "6",
            "--size", "8", "--reward", "sparse", "--seeds", "2", "--steps", STEPS,
            "--checkpoint-every", "300", "--runs-dir", str(runs), *extra]


def _history(seed_dir: Path) -> list[str]:
    return [line.split()[2] for line in (seed_dir / "history.log").read_text().splitlines()]


def _progress(seed_dir: Path) -> pd.DataFrame:
    return pd.read_csv(seed_dir / "progress.csv").drop(columns="wall_time")


def test_two_concurrent_sweeps_train_each_run_once(tmp_path):
    runs = tmp_path / "runs"
    procs = [subprocess.Popen(_sweep(runs, "--workers", "1"), env=ENV, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(2)]
    for p in procs:
        _, err = p.communicate(timeout=600)
        assert p.returncode == 0, err
    seed_dirs = sorted(runs.glob("gridworld/*/*/seed-*"))
    assert len(seed_dirs) == 2 * 3 * 2
    for d in seed_dirs:
        assert (d / "result.json").exists()
        assert _history(d) == ["start", "finish"], (d, _history(d))
    ref = tmp_path / "ref"
    run_cell(ref, "sparse", 8, "div-dqn", [0, 1], "smoke", steps=int(STEPS), log=lambda m: None)
    for seed in (0, 1):
        rel = Path("gridworld/sparse-8/div-dqn") / f"seed-{seed}"
        pd.testing.assert_frame_equal(_progress(runs / rel), _progress(ref / rel))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def ray_head():
    """One local head for this file's Ray tests (a head takes ~10 s to start and stop; the
    killed-worker test kills a run's worker process, never the head)."""
    import ray  # noqa: F401  (a test dependency: fail, never skip, when it is missing)

    # the ray CLI beside this interpreter, whether or not the venv's bin is on PATH
    ray_bin = str(Path(sys.executable).with_name("ray"))
    if not Path(ray_bin).exists():
        ray_bin = shutil.which("ray") or ray_bin
    port = _free_port()
    start = [ray_bin, "start", "--head", "--node-ip-address=127.0.0.1", f"--port={port}",
             "--num-cpus=2", "--include-dashboard=false", "--disable-usage-stats"]
    subprocess.run(start, env=ENV, check=True, capture_output=True, timeout=180)
    try:
        yield f"127.0.0.1:{port}"
    finally:
        subprocess.run([ray_bin, "stop", "--force"], env=ENV, capture_output=True, timeout=120)


def test_ray_sweep_survives_a_killed_worker(ray_head, tmp_path):
    runs = tmp_path / "runs"
    cmd = [sys.executable, "-m", "divrepro.cli.app", "sweep", "gridworld", "--size", "8",
           "--reward", "sparse", "--method", "dqn", "--method", "div-dqn", "--seeds", "2",
           "--steps", "3000", "--checkpoint-every", "300", "--runs-dir", str(runs),
           "--launcher", "ray", "--address", ray_head, "--workers", "2"]
    sweep = subprocess.Popen(cmd, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True)
    victim = None
    deadline = time.time() + 240
    while victim is None and time.time() < deadline and sweep.poll() is None:
        for ckpt in runs.glob("gridworld/*/*/seed-0/checkpoint.pt"):
            d = ckpt.parent
            if not (d / "result.json").exists():
                victim = d
                break
        time.sleep(0.1)
    assert victim is not None, "no run reached a checkpoint"
    pid = int((victim / ".lock").read_text().split()[0])
    os.kill(pid, signal.SIGKILL)
    _, err = sweep.communicate(timeout=600)
    assert sweep.returncode == 0, err
    seed_dirs = sorted(runs.glob("gridworld/*/*/seed-*"))
    assert len(seed_dirs) == 4
    for d in seed_dirs:
        assert (d / "result.json").exists()
        events = _history(d)
        assert events.count("finish") == 1 and events[-1] == "finish", (d, events)
    killed = _history(victim)
    assert len(killed) >= 3 and killed[0] == "start", killed  # trained again after the kill
    ref = tmp_path / "ref"
    method = victim.parent.name
    run_cell(ref, "sparse", 8, method, [0, 1], "smoke", steps=3000, log=lambda m: None)
    for seed in (0, 1):  # both seeds of the killed cell (they trained as one ensemble)
        pd.testing.assert_frame_equal(
            _progress(victim.parent / f"seed-{seed}"),
            _progress(ref / "gridworld" / "sparse-8" / method / f"seed-{seed}"))


def test_mujoco_sweep_then_rerun_skips_everything(tmp_path):
    runs = tmp_path / "runs"
    cmd = [sys.executable, "-m", "divrepro.cli.app", "sweep", "mujoco", "--task", "SparseReacher",
           "--method", "ddpg-div-dis", "--method", "ddpg-ou", "--seeds", "2", "--steps", "300",
           "--checkpoint-every", "100", "--runs-dir", str(runs), "--workers", "2"]
    r = subprocess.run(cmd, env=ENV, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "4 runs trained" in r.stdout + r.stderr
    r = subprocess.run(cmd, env=ENV, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0 and "0 runs trained, 4 already finished" in r.stdout + r.stderr
    for d in runs.glob("mujoco/*/*/seed-*"):
        assert _history(d) == ["start", "finish"]


ATARI_SWEEP = ["sweep", "atari", "--game", "Freeway", "--method", "dqn", "--method", "a2c",
               "--seeds", "1", "--steps", "160", "--device", "cpu"]


def _atari_sweep(runs: Path, *extra: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "divrepro.cli.app", *ATARI_SWEEP, "--runs-dir", str(runs),
           *extra]
    return subprocess.run(cmd, env=ENV, capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def local_atari_sweep(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    """The local sweep, run once: the rerun test and the Ray test's reference both read it."""
    runs = tmp_path_factory.mktemp("atari-local") / "runs"
    return runs, _atari_sweep(runs, "--workers", "2")


def test_atari_sweep_local_then_rerun_skips(local_atari_sweep):
    runs, r = local_atari_sweep
    assert r.returncode == 0, r.stderr
    assert "2 runs trained" in r.stdout + r.stderr
    for method in ("dqn", "a2c"):
        d = runs / "atari" / "Freeway" / method / "seed-0"
        # no Freeway episode ends within 160 agent steps: the run is finished, its log empty
        assert (d / "result.json").exists() and _history(d) == ["start", "finish"]
    r = _atari_sweep(runs, "--workers", "2")
    assert r.returncode == 0 and "0 runs trained, 2 already finished" in r.stdout + r.stderr


def test_atari_sweep_on_a_local_ray_head(ray_head, local_atari_sweep, tmp_path):
    runs = tmp_path / "runs"
    r = _atari_sweep(runs, "--launcher", "ray", "--address", ray_head, "--workers", "2")
    assert r.returncode == 0, r.stderr
    ref, local = local_atari_sweep
    assert local.returncode == 0, local.stderr
    for method in ("dqn", "a2c"):
        rel = Path("atari/Freeway") / method / "seed-0"
        # no Freeway episode ends within 160 agent steps, so the logs are header-only: the
        # learners' digests are what shows the Ray runs equal the local ones
        pd.testing.assert_frame_equal(_progress(runs / rel), _progress(ref / rel))
        assert read_learner_digest(runs / rel) == read_learner_digest(ref / rel)
