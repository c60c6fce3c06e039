"""The saved state's file: what it holds, what writing and reading it cost, the first layout."""

from __future__ import annotations

import errno
import hashlib
import io
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
import torch

from divrepro.core.frame_replay import FrameReplay
from divrepro.core.replay import EnsembleReplay
from divrepro.runs import checkpoint


def _state(step: int, obs: np.ndarray) -> dict:
    return {"shared": {"step": step, "seeds": [0], "elapsed": 1.0},
            "per_seed": {"replay": {"obs": obs}, "net": {"w": torch.arange(3.0)[None]},
                         "rows": [[{"return": 1.0}]], "gens": [np.zeros(2, np.int64)]}}


def test_a_replay_checkpoints_its_filled_rows_only_and_restores_them():
    """10 of 10,000 rows written: the file is about 10 rows' size, and a fresh replay loaded
    from it equals the original in every row (the unwritten ones 0)."""
    replay = EnsembleReplay(2, 10_000, 50, action_dim=3)
    gen = np.random.default_rng(0)
    for _ in range(10):
        replay.add(gen.random((2, 50)), gen.random((2, 3)), gen.random(2), gen.random((2, 50)),
                   np.zeros(2))
    blob = checkpoint.encode({"shared": {"step": 10}, "per_seed": replay.state()})
    assert len(blob) < 20_000  # every row would be 2 * 10,000 * 50 * 4 * 2 bytes = 8 MB
    fresh = EnsembleReplay(2, 10_000, 50, action_dim=3)
    fresh.load_state(checkpoint.decode(blob)["per_seed"])
    assert (fresh.ptr, fresh.size) == (10, 10)
    for name in EnsembleReplay.FIELDS:
        np.testing.assert_array_equal(getattr(fresh, name), getattr(replay, name), err_msg=name)


def test_saving_streams_numpy_leaves_without_copying_them(tmp_path):
    """A 40 MB array saves under 1 MB of Python allocations (tracemalloc sees numpy's and
    Python's own), and loads as a numpy array equal to it. Pickling it, as torch.save does
    for a numpy leaf, or writing through io.BytesIO would copy it whole."""
    obs = np.arange(10_000_000, dtype=np.float32).reshape(1, -1, 10)
    tracemalloc.start()
    try:
        checkpoint.save(tmp_path, _state(7, obs))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 1_000_000, peak
    # tracemalloc does not see torch's allocations: the saved tensor must be the array itself
    packed = checkpoint._pack(_state(7, obs))["per_seed"]["replay"]["obs"]
    assert np.shares_memory(packed.tensor.numpy(), obs)
    got = checkpoint.latest_common([tmp_path], print)
    assert isinstance(got["per_seed"]["replay"]["obs"], np.ndarray)
    np.testing.assert_array_equal(got["per_seed"]["replay"]["obs"], obs)
    assert got["per_seed"]["gens"][0].dtype == np.int64
    assert got["per_seed"]["rows"] == [[{"return": 1.0}]]


def test_a_resume_loads_only_the_files_of_the_step_it_resumes(tmp_path, monkeypatch):
    """Both seeds hold steps 100 and 200: only the step-200 file of each is loaded (the
    step-100 ones are read for their headers only), and a seed lacking 200 moves both
    to 100."""
    dirs = [tmp_path / "seed-0", tmp_path / "seed-1"]
    for d in dirs:
        for step in (100, 200):
            checkpoint.save(d, _state(step, np.full((1, 4, 10), step, np.float32)))
    loaded: list[Path] = []
    real = checkpoint._load
    monkeypatch.setattr(checkpoint, "_load", lambda p: loaded.append(p) or real(p))
    assert checkpoint.latest_common(dirs, print)["shared"]["step"] == 200
    assert loaded == [d / checkpoint.CURRENT for d in dirs]
    (dirs[0] / checkpoint.CURRENT).unlink()  # seed 0: step 100 only
    got = checkpoint.latest_common(dirs, print)
    assert got["shared"]["step"] == 100
    np.testing.assert_array_equal(got["per_seed"]["replay"]["obs"], np.full((2, 4, 10), 100))


def test_a_checkpoint_of_the_first_layout_still_loads(tmp_path):
    """MAGIC_V1 + sha256(payload) + torch.save bytes, numpy leaves pickled: a run paused by
    an older divrepro resumes."""
    state = _state(50, np.ones((1, 3, 10), np.float32))
    buf = io.BytesIO()
    torch.save(state, buf)
    payload = buf.getvalue()
    (tmp_path / checkpoint.CURRENT).write_bytes(
        checkpoint.MAGIC_V1 + hashlib.sha256(payload).digest() + payload)
    got = checkpoint.latest_common([tmp_path], print)
    assert got["shared"]["step"] == 50
    np.testing.assert_array_equal(got["per_seed"]["replay"]["obs"], np.ones((1, 3, 10)))


@pytest.mark.parametrize("where", ["header", "step", "payload"])
def test_a_flipped_byte_anywhere_makes_the_file_unusable(tmp_path, where):
    checkpoint.save(tmp_path, _state(9, np.ones((1, 3, 10), np.float32)))
    path = tmp_path / checkpoint.CURRENT
    data = bytearray(path.read_bytes())
    at = {"header": 0, "step": len(checkpoint.MAGIC), "payload": len(data) // 2}[where]
    data[at] ^= 0x01
    path.write_bytes(bytes(data))
    warned: list[str] = []
    assert checkpoint.latest_common([tmp_path], warned.append) is None
    assert len(warned) == 1 and "unusable" in warned[0]


def test_a_frame_replay_checkpoints_its_written_slots_and_the_pending_one():
    """5 transitions recorded and a 6th state added (pending its action) of 1,000 slots: the
    file holds about 6 frames, and a fresh replay loaded from it equals the original."""
    replay = FrameReplay(1_000, (84, 84), 4, n_actions=3)
    gen = np.random.default_rng(0)
    for t in range(6):
        replay.add_state(gen.integers(0, 255, (4, 84, 84), dtype=np.uint8), first=t == 0)
        if t < 5:
            replay.record(t % 3, 1.0, False, gen.random(3).astype(np.float32))
    blob = checkpoint.encode({"shared": {"step": 5}, "per_seed": {"replay": [replay.state()]}})
    assert len(blob) < 20 * 84 * 84  # every slot would be 1,000 frames: 7 MB
    fresh = FrameReplay(1_000, (84, 84), 4, n_actions=3)
    fresh.load_state(checkpoint.decode(blob)["per_seed"]["replay"][0])
    assert (fresh.ptr, fresh.size, fresh._pending) == (5, 5, True)
    for name in FrameReplay._ARRAYS:
        np.testing.assert_array_equal(getattr(fresh, name), getattr(replay, name), err_msg=name)


class _DiskFillsAfter:
    """A file whose writes fail with ENOSPC once ``room`` bytes are written."""

    def __init__(self, room: int) -> None:
        self.f, self.room = io.BytesIO(), room

    def write(self, data):
        if self.f.tell() + len(data) > self.room:
            raise OSError(errno.ENOSPC, "No space left on device")
        return self.f.write(data)

    def __getattr__(self, name):
        return getattr(self.f, name)


@pytest.mark.parametrize("room", [100, 100_000])  # inside the header; inside a tensor's bytes
def test_a_full_disk_while_writing_raises_the_oserror(room):
    """torch's zip writer wraps a failed write in RuntimeError; the caller (runs/resume.py)
    turns an OSError into its one-line message, so write() re-raises the OSError."""
    with pytest.raises(OSError) as err:
        checkpoint.write(_DiskFillsAfter(room), _state(3, np.ones((1, 100_000), np.float32)))
    assert err.value.errno == errno.ENOSPC


def test_a_file_whose_checksum_holds_but_does_not_load_falls_back(tmp_path):
    """Step 200's file is whole by its checksum but no torch file: reported, and step 100's
    (the previous) is used."""
    checkpoint.save(tmp_path, _state(100, np.zeros((1, 2), np.float32)))
    (tmp_path / checkpoint.CURRENT).replace(tmp_path / checkpoint.PREVIOUS)
    step, payload = (200).to_bytes(8, "little"), b"not a torch file"
    (tmp_path / checkpoint.CURRENT).write_bytes(
        checkpoint.MAGIC + step + hashlib.sha256(step + payload).digest() + payload)
    warned: list[str] = []
    got = checkpoint.latest_common([tmp_path], warned.append)
    assert got is not None and got["shared"]["step"] == 100
    assert len(warned) == 1 and "checkpoint.pt is unusable" in warned[0]
