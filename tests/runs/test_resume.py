"""Checkpoints: bit-identical resume in-process, after SIGKILL and after Ctrl-C; corruption."""

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
from support import run_gridworld as run_cell

from divrepro.algos.dqn import DQNConfig
from divrepro.algos.dqn_trainer import VectorDQNTrainer as DQNTrainer
from divrepro.envs.gridworld import VecGridworld
from divrepro.runs import checkpoint
from divrepro.sections.gridworld import encode_coordinates

ENV = {**os.environ, "MPLBACKEND": "Agg"}


def _trainer(method: str, seeds: list[int]) -> DQNTrainer:
    cfg = DQNConfig(method=method, total_steps=1_200, learning_starts=200)
    return DQNTrainer(cfg, VecGridworld(len(seeds), 10, "deceptive"), seeds,
                      encode_coordinates(10), 2, 4)


@pytest.mark.parametrize("method", ["dqn", "noisy-dqn", "div-dqn"])
def test_split_merge_resume_is_bit_identical(method):
    seeds = [0, 1]
    whole, resumed = _split_merge_resume(lambda: _trainer(method, seeds), 555)
    for a, b in zip(resumed.learner.online.parameters(), whole.learner.online.parameters()):
        assert torch.equal(a, b)
    for k in range(len(whole.seeds)):
        assert (resumed.env.visits.dense(k) == whole.env.visits.dense(k)).all()


def _split_merge_resume(make, until: int):
    """Train whole; train to ``until``, split the checkpoint per seed, serialise, merge, resume.
    The logs must be equal; returns (whole, resumed) for the caller's own checks."""
    whole = make()
    whole.run()
    part = make()
    part.run(until=until)
    state = part.state_dict()
    pieces = [checkpoint.decode(checkpoint.encode(checkpoint.split(state, k))) for k in (0, 1)]
    resumed = make()
    resumed.load_state_dict(checkpoint.merge(pieces))
    resumed.run()
    assert len(resumed.rows) == len(whole.rows) == 2
    for got, want in zip(resumed.rows, whole.rows):
        assert len(want) > 0
        pd.testing.assert_frame_equal(pd.DataFrame(got).drop(columns="wall_time"),
                                      pd.DataFrame(want).drop(columns="wall_time"))
    return whole, resumed


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "divrepro.cli.app", "gridworld", "--size", "10", "--reward",
            "deceptive", "--method", "div-dqn", "--seeds", "2", "--steps", "3000",
            "--checkpoint-every", "400", *args]


def _progress_dir(runs: Path, seed: int) -> Path:
    return runs / "gridworld" / "deceptive-10" / "div-dqn" / f"seed-{seed}"


def _progress(runs: Path, seed: int) -> pd.DataFrame:
    return pd.read_csv(_progress_dir(runs, seed) / "progress.csv").drop(columns="wall_time")


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    runs = tmp_path_factory.mktemp("reference")
    r = subprocess.run(_cli("--runs-dir", str(runs)), env=ENV, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return runs


def _wait_for_checkpoint(runs: Path, proc: subprocess.Popen) -> None:
    ckpt = runs / "gridworld" / "deceptive-10" / "div-dqn" / "seed-1" / checkpoint.CURRENT
    deadline = time.time() + 120
    while not ckpt.exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.05)


def test_sigkill_then_rerun_matches_uninterrupted(reference, tmp_path):
    runs = tmp_path / "runs"
    proc = subprocess.Popen(_cli("--runs-dir", str(runs)), env=ENV, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    _wait_for_checkpoint(runs, proc)
    time.sleep(random.Random().uniform(0.0, 0.5))  # a random point after the first checkpoint
    assert proc.poll() is None, "the run finished before the kill: nothing would be resumed"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    r = subprocess.run(_cli("--runs-dir", str(runs)), env=ENV, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    for seed in (0, 1):
        history = (_progress_dir(runs, seed) / "history.log").read_text().split()
        assert "resume" in history and "finish" in history  # it really resumed, then finished
        resumed, ref = _progress(runs, seed), _progress(reference, seed)
        assert not resumed.episode.duplicated().any()
        assert resumed.episode.tolist() == list(range(1, len(resumed) + 1))
        pd.testing.assert_frame_equal(resumed, ref)


def test_ctrl_c_writes_a_checkpoint_and_resumes(reference, tmp_path):
    runs = tmp_path / "runs"
    proc = subprocess.Popen(_cli("--runs-dir", str(runs)), env=ENV, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    _wait_for_checkpoint(runs, proc)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, "the run finished before Ctrl-C arrived"
    assert "resume" in err and "Traceback" not in err
    seed_dir = runs / "gridworld" / "deceptive-10" / "div-dqn" / "seed-0"
    assert "interrupted" in (seed_dir / "history.log").read_text()
    r = subprocess.run(_cli("--runs-dir", str(runs)), env=ENV, capture_output=True, text=True)
    assert r.returncode == 0 and "resuming from step" in r.stderr + r.stdout
    pd.testing.assert_frame_equal(_progress(runs, 0), _progress(reference, 0))


def _interrupted_run(tmp_path: Path) -> tuple[Path, Path]:
    """A run killed after two checkpoints (so a current and a previous one exist)."""
    runs = tmp_path / "runs"

    class Stop(Exception):
        pass

    saves = []
    real_save = checkpoint.save

    def counting_save(run_dir, state):
        real_save(run_dir, state)
        saves.append(run_dir)
        if len(saves) == 4:  # two seeds x two checkpoints
            raise Stop

    checkpoint.save = counting_save
    try:
        with pytest.raises(Stop):
            run_cell(runs, "sparse", 8, "dqn", [0, 1], "smoke", steps=1_500,
                     checkpoint_every=300, log=lambda m: None)
    finally:
        checkpoint.save = real_save
    return runs, runs / "gridworld" / "sparse-8" / "dqn" / "seed-0"


def _reference(tmp_path: Path) -> Path:
    ref = tmp_path / "ref"
    run_cell(ref, "sparse", 8, "dqn", [0, 1], "smoke", steps=1_500, log=lambda m: None)
    return ref / "gridworld" / "sparse-8" / "dqn" / "seed-0"


def test_a_full_disk_is_one_line_and_the_previous_checkpoint_resumes(tmp_path, monkeypatch):
    """No room for a checkpoint: UserError naming the run and the checkpoint that survived;
    the same command then resumes from it and ends as an uninterrupted run."""
    import errno

    from divrepro.core.errors import UserError
    from divrepro.runs import checkpoint as ckpt

    runs, ref = tmp_path / "runs", tmp_path / "ref"
    real, calls = ckpt.atomic_write_stream, []

    def full_after_two(path, write):
        calls.append(path)
        if len(calls) > 2:  # step 300 saved (both seeds), step 600 finds the disk full
            raise OSError(errno.ENOSPC, "No space left on device")
        real(path, write)

    monkeypatch.setattr(ckpt, "atomic_write_stream", full_after_two)
    with pytest.raises(UserError, match=r"seed-0: cannot write the checkpoint of step 600 "
                       r"\(No space left on device\); its checkpoint of step 300"):
        run_cell(runs, "sparse", 8, "dqn", [0, 1], "smoke", steps=1_500, checkpoint_every=300,
                 log=lambda m: None)
    monkeypatch.setattr(ckpt, "atomic_write_stream", real)
    run_cell(runs, "sparse", 8, "dqn", [0, 1], "smoke", steps=1_500, checkpoint_every=300,
             log=lambda m: None)
    run_cell(ref, "sparse", 8, "dqn", [0, 1], "smoke", steps=1_500, log=lambda m: None)
    for k in (0, 1):
        rel = f"gridworld/sparse-8/dqn/seed-{k}/progress.csv"
        got = pd.read_csv(runs / rel).drop(columns="wall_time")
        pd.testing.assert_frame_equal(got, pd.read_csv(ref / rel).drop(columns="wall_time"))


def test_truncated_checkpoint_falls_back_to_previous(tmp_path):
    runs, seed0 = _interrupted_run(tmp_path)
    data = (seed0 / checkpoint.CURRENT).read_bytes()
    (seed0 / checkpoint.CURRENT).write_bytes(data[: len(data) // 2])
    messages: list[str] = []
    run_cell(runs, "sparse", 8, "dqn", [0, 1], "smoke", steps=1_500, checkpoint_every=300,
             log=messages.append)
    assert any("unusable" in m for m in messages)
    assert any("resuming from step 300" in m for m in messages), messages
    ref = pd.read_csv(_reference(tmp_path) / "progress.csv").drop(columns="wall_time")
    pd.testing.assert_frame_equal(pd.read_csv(seed0 / "progress.csv").drop(columns="wall_time"),
                                  ref)


def test_all_checkpoints_corrupt_restarts_from_scratch(tmp_path):
    runs, seed0 = _interrupted_run(tmp_path)
    for name in (checkpoint.CURRENT, checkpoint.PREVIOUS):
        data = bytearray((seed0 / name).read_bytes())
        data[len(data) // 2] ^= 0xFF  # one flipped byte: the checksum catches it
        (seed0 / name).write_bytes(bytes(data))
    messages: list[str] = []
    run_cell(runs, "sparse", 8, "dqn", [0, 1], "smoke", steps=1_500, checkpoint_every=300,
             log=messages.append)
    assert sum("unusable" in m for m in messages) == 2
    assert any("from scratch" in m for m in messages), messages
    ref = pd.read_csv(_reference(tmp_path) / "progress.csv").drop(columns="wall_time")
    pd.testing.assert_frame_equal(pd.read_csv(seed0 / "progress.csv").drop(columns="wall_time"),
                                  ref)


@pytest.mark.parametrize("method", ["ddpg-ou", "ddpg-param", "ddpg-div-dis"])
def test_ddpg_resume_is_bit_identical(method):
    import gymnasium as gym

    import divrepro.envs  # noqa: F401
    from divrepro.algos.ddpg import DDPGConfig
    from divrepro.algos.ddpg_trainer import DDPGTrainer

    cfg = DDPGConfig(method=method, total_steps=500, learning_starts=100)

    def make():  # Pendulum: a dense reward, so the compared returns are not all 0
        return DDPGTrainer(cfg, lambda: gym.make("Pendulum-v1"), [0, 1])

    whole, resumed = _split_merge_resume(make, 237)
    assert len({r["return"] for r in whole.rows[0]}) > 1
    a, b = resumed.learner, whole.learner
    for name in ("actor", "actor_target", "critic", "critic_target", "perturbed"):
        for x, y in zip(getattr(a, name).parameters(), getattr(b, name).parameters()):
            assert torch.equal(x, y), name
    for x, y, name in ((a.term.alpha, b.term.alpha, "alpha"),
                       (a.term.last_distance, b.term.last_distance, "last_distance"),
                       (a.param_sigma, b.param_sigma, "param_sigma"),
                       (a.param_distance, b.param_distance, "param_distance")):
        np.testing.assert_array_equal(x, y, err_msg=name)
    np.testing.assert_array_equal(resumed.ou, whole.ou)  # the OU process's state
    for opt in ("actor_opt", "critic_opt"):  # Adam's moments and step counts
        for key, xs in getattr(a, opt).state_dict().items():
            for x, y in zip(xs, getattr(b, opt).state_dict()[key]):
                assert torch.equal(x, y), (opt, key)


def test_ddpg_resume_after_the_replay_wrapped_is_bit_identical():
    """A 120-row replay has wrapped by step 237 (size == capacity, the pointer mid-ring): the
    replay loaded from the checkpoint files equals the saved one row for row, and the
    resumed run ends as the uninterrupted one."""
    import gymnasium as gym

    from divrepro.algos.ddpg import DDPGConfig
    from divrepro.algos.ddpg_trainer import DDPGTrainer

    cfg = DDPGConfig(method="ddpg-div-dis", total_steps=500, learning_starts=100,
                     buffer_size=120)

    def make():
        return DDPGTrainer(cfg, lambda: gym.make("Pendulum-v1"), [0, 1])

    part = make()
    part.run(until=237)
    assert (part.replay.size, part.replay.ptr) == (120, 237 % 120)
    state = part.state_dict()
    loaded = make()
    loaded.load_state_dict(checkpoint.merge(
        [checkpoint.decode(checkpoint.encode(checkpoint.split(state, k))) for k in (0, 1)]))
    assert (loaded.replay.size, loaded.replay.ptr) == (120, 117)
    for name in part.replay.FIELDS:
        np.testing.assert_array_equal(getattr(loaded.replay, name),
                                      getattr(part.replay, name), err_msg=name)
    whole, resumed = _split_merge_resume(make, 237)
    for x, y in zip(resumed.learner.actor.parameters(), whole.learner.actor.parameters()):
        assert torch.equal(x, y)


def test_ddpg_resume_mid_episode_keeps_the_torso_log():
    """A half-cheetah resumed mid-episode logs the same torso pitch and on-its-back share: the
    episode's count of steps on its back is part of the checkpoint."""
    import gymnasium as gym

    from divrepro.algos.ddpg import DDPGConfig
    from divrepro.algos.ddpg_trainer import DDPGTrainer

    cfg = DDPGConfig(method="ddpg-ou", total_steps=160, learning_starts=40, ou_sigma=2.0)

    class OnItsBack(gym.Wrapper):
        """Each episode starts upside down, so the count of steps on its back is not 0."""

        def reset(self, **kwargs):
            obs, info = self.env.reset(**kwargs)
            cheetah = self.env.unwrapped
            qpos = cheetah.data.qpos.copy()
            qpos[2] += np.pi
            cheetah.set_state(qpos, cheetah.data.qvel.copy())
            return cheetah._get_obs(), info

    def make():  # 40-step episodes, so four rows
        return DDPGTrainer(cfg, lambda: OnItsBack(gym.make("HalfCheetah-v5", max_episode_steps=40)),
                           [0, 1])

    whole, _ = _split_merge_resume(make, 57)
    assert all(r["torso_pitch"] is not None for rows in whole.rows for r in rows)
    # the episode the split falls in (steps 41-80) must have spent steps on its back, or the
    # checkpointed count would go untested
    assert any(rows[1]["on_back_share"] > 0 for rows in whole.rows)
