"""Checkpoints: one file per seed, checksummed, the previous one kept as a fallback.

A trainer's state is ``{"shared": ..., "per_seed": ...}`` where every per-seed leaf has the
seeds on its first axis. :func:`split` cuts it into one state per seed and :func:`merge` glues
seed states back together, so a batched run's checkpoint lives in each seed's own directory.

File layout: ``MAGIC`` + the step (8 bytes, little-endian) + sha256(step bytes + payload) +
payload (``torch.save`` bytes). A truncated or corrupt file fails the checksum and is
reported; the previous checkpoint is used instead. The step in the header lets a resume pick
the one file per seed it needs before reading any payload.

Memory: a checkpoint streams to its file. Numpy leaves are saved as the tensors that share
their memory, because torch.save writes a tensor's bytes straight from it but pickles a numpy
array through copies of it (a Humanoid replay is 2.9 GB a seed at 1M steps; writing it
through ``io.BytesIO`` peaked at about 8x the filled replay, ``python -m
divrepro.bench.checkpoint_memory``).
Files of the first layout (``MAGIC_V1``: no step, payload with pickled arrays) still load.
"""

from __future__ import annotations

import copy
import hashlib
import io
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

import numpy as np
import torch

from divrepro.runs import atomic_write_stream

MAGIC, MAGIC_V1 = b"DIVREPRO-CKPT-2\n", b"DIVREPRO-CKPT-1\n"
_HEAD = len(MAGIC) + 8 + 32  # magic, step, digest
CURRENT, PREVIOUS = "checkpoint.pt", "checkpoint.prev.pt"


def _map_leaves(tree: Any, fn: Callable[[Any], Any]) -> Any:
    if isinstance(tree, dict):
        return {k: _map_leaves(v, fn) for k, v in tree.items()}
    return fn(tree)


def split(state: dict[str, Any], k: int) -> dict[str, Any]:
    """The state of seed index ``k`` alone (its per-seed leaves sliced to length 1). Numpy
    leaves are views into ``state``: save the result before the trainer steps again."""

    def take(leaf: Any) -> Any:
        if isinstance(leaf, torch.Tensor):
            return leaf[k : k + 1].clone()
        if isinstance(leaf, np.ndarray):  # a view: a replay is too big to copy (saved at once)
            return leaf[k : k + 1]
        if isinstance(leaf, list) and leaf and isinstance(leaf[0], torch.Tensor):
            return [t[k : k + 1].clone() for t in leaf]  # e.g. Adam moments, one per parameter
        if isinstance(leaf, list):
            return leaf[k : k + 1]  # e.g. episode rows or RNG states, one per seed
        raise TypeError(f"cannot split leaf of type {type(leaf).__name__}")

    shared = dict(state["shared"])
    shared["seeds"] = [state["shared"]["seeds"][k]]
    return {"shared": shared, "per_seed": _map_leaves(state["per_seed"], take)}


def merge(states: list[dict[str, Any]]) -> dict[str, Any]:
    """Inverse of :func:`split`: seed states taken at the same step, in seed order."""
    steps = {s["shared"]["step"] for s in states}
    if len(steps) != 1:
        raise ValueError(f"cannot merge checkpoints from different steps {sorted(steps)}")

    def cat(leaves: list[Any]) -> Any:
        first = leaves[0]
        if isinstance(first, dict):
            return {k: cat([leaf[k] for leaf in leaves]) for k in first}
        if isinstance(first, torch.Tensor):
            return torch.cat(leaves)
        if isinstance(first, np.ndarray):
            return np.concatenate(leaves)
        if isinstance(first, list) and first and isinstance(first[0], torch.Tensor):
            return [torch.cat([leaf[i] for leaf in leaves]) for i in range(len(first))]
        if isinstance(first, list):
            return [item for leaf in leaves for item in leaf]
        raise TypeError(f"cannot merge leaf of type {type(first).__name__}")

    shared = dict(states[0]["shared"])
    shared["seeds"] = [s["shared"]["seeds"][0] for s in states]
    shared["elapsed"] = max(s["shared"]["elapsed"] for s in states)
    return {"shared": shared, "per_seed": cat([s["per_seed"] for s in states])}


def tensor_digest(per_seed: dict[str, Any], k: int) -> str:
    """sha256 (hex) of seed index ``k``'s torch tensors in a trainer's per-seed state: its
    networks and optimiser moments (and A2C's torch generators), not its numpy or float state
    (replay, alpha, numpy generators) or logs. Two runs with the same digest end with
    bit-identical networks and moments, which their logs alone cannot show when no episode
    ended (Atari's smoke budget). Leaves follow :func:`split`'s layout."""
    h = hashlib.sha256()

    def walk(node: Any, key: str, stacked: bool) -> None:
        """``stacked``: seeds on the first axis (take row k); else inside seed k's own state."""
        if isinstance(node, dict):
            for name in sorted(node):
                walk(node[name], f"{key}/{name}", stacked)
        elif isinstance(node, torch.Tensor):
            t = node[k : k + 1] if stacked else node
            h.update(f"{key}:{t.dtype}:{tuple(t.shape)};".encode())
            h.update(t.detach().cpu().contiguous().reshape(-1).view(torch.uint8).numpy().tobytes())
        elif isinstance(node, (list, tuple)):
            if not stacked:
                for i, item in enumerate(node):
                    walk(item, f"{key}/{i}", False)
            elif node and isinstance(node[0], torch.Tensor):  # one stacked tensor per parameter
                for i, t in enumerate(node):
                    walk(t, f"{key}/{i}", True)
            elif len(node) > k:  # one entry per seed
                walk(node[k], key, False)

    walk({name: v for name, v in per_seed.items() if name != "rows"}, "", True)
    return h.hexdigest()


class _Array:
    """A numpy array inside a saved state, held as the tensor that shares its memory."""

    def __init__(self, tensor: torch.Tensor) -> None:
        self.tensor = tensor


def _as_tensor(arr: np.ndarray) -> torch.Tensor | None:
    """The tensor sharing ``arr``'s memory, or None for what torch cannot hold (object,
    big-endian and long-double arrays stay pickled)."""
    if arr.dtype.kind not in "biufc" or not arr.dtype.isnative:
        return None
    if not (arr.flags.c_contiguous and arr.flags.writeable):
        arr = arr.copy()
    try:
        return torch.from_numpy(arr)
    except TypeError:
        return None


def _map(tree: Any, leaf: Callable[[Any], Any]) -> Any:
    """``leaf`` on every leaf under dicts (their type and attributes kept: a state_dict's
    OrderedDict keeps its ``_metadata``) and plain lists and tuples (named ones are leaves).
    An array that appears twice comes back as two equal arrays."""
    if isinstance(tree, dict):
        out = copy.copy(tree)
        for k, v in tree.items():
            out[k] = _map(v, leaf)
        return out
    if type(tree) in (list, tuple):
        return type(tree)(_map(v, leaf) for v in tree)
    return leaf(tree)


def _pack(tree: Any) -> Any:
    def leaf(x: Any) -> Any:
        t = _as_tensor(x) if isinstance(x, np.ndarray) else None
        return x if t is None else _Array(t)
    return _map(tree, leaf)


def _unpack(tree: Any) -> Any:
    return _map(tree, lambda x: x.tensor.numpy() if isinstance(x, _Array) else x)


class _Hashing:
    """A write-only file that hashes what passes through it (torch.save's buffer). torch's
    zip writer turns a failed write into a RuntimeError; the OSError is kept for write()."""

    def __init__(self, f: IO[bytes], h: Any) -> None:
        self.f, self.h, self.error = f, h, None

    def write(self, data: Any) -> int:
        self.h.update(data)
        try:
            return self.f.write(data)
        except OSError as err:
            self.error = err
            raise

    def flush(self) -> None:
        self.f.flush()


class _Window(io.RawIOBase):
    """The part of a seekable file from ``start`` on, as a file of its own: torch.load reads
    a zip from a file's start (torch 2.13 copes with an offset, older ones, which
    pyproject allows, measured the file from the wrong place)."""

    def __init__(self, f: IO[bytes], start: int) -> None:
        self.f, self.start = f, start

    def readable(self) -> bool:
        return True

    def seekable(self) -> bool:
        return True

    def readinto(self, b: Any) -> int:
        return self.f.readinto(b)

    def seek(self, pos: int, whence: int = io.SEEK_SET) -> int:
        if whence == io.SEEK_SET:
            pos += self.start
        return self.f.seek(pos, whence) - self.start

    def tell(self) -> int:
        return self.f.tell() - self.start


def write(f: IO[bytes], state: dict[str, Any]) -> None:
    """Write ``state`` to the seekable ``f`` in the file layout, streaming (no copy of it)."""
    step = int(state["shared"]["step"]).to_bytes(8, "little")
    start = f.tell()
    f.write(MAGIC + step + bytes(32))  # the digest goes in once the payload is written
    h = hashlib.sha256(step)
    out = _Hashing(f, h)
    try:
        torch.save(_pack(state), out)
    except RuntimeError:
        if out.error is not None:  # a full disk: the caller's OSError, not torch's wrapper
            raise out.error from None
        raise
    end = f.tell()
    f.seek(start + len(MAGIC) + 8)
    f.write(h.digest())
    f.seek(end)


def header_step(f: IO[bytes]) -> int | None:
    """The step a checkpoint file says it holds, from its header alone; None for the first
    layout's files (whose step is inside the payload). Raise ValueError on a bad header."""
    head = f.read(_HEAD)
    if head.startswith(MAGIC_V1):
        return None
    if not head.startswith(MAGIC) or len(head) < _HEAD:
        raise ValueError("not a divrepro checkpoint (bad header or truncated)")
    return int.from_bytes(head[len(MAGIC) : len(MAGIC) + 8], "little")


def _verify(f: IO[bytes], start: int) -> int:
    """The step of the checkpoint at ``start`` of ``f`` once its checksum holds (ValueError
    if not); it hashes the payload in chunks, holding none of it."""
    f.seek(start + len(MAGIC))
    step, digest = f.read(8), f.read(32)
    h = hashlib.sha256(step)
    while chunk := f.read(1 << 22):
        h.update(chunk)
    if h.digest() != digest:
        raise ValueError("checksum mismatch (truncated or corrupt)")
    return int.from_bytes(step, "little")


def _payload(f: IO[bytes], start: int) -> dict[str, Any]:
    f.seek(start + _HEAD)
    state = torch.load(_Window(f, start + _HEAD), weights_only=False, map_location="cpu")
    return _unpack(state)


def read(f: IO[bytes]) -> dict[str, Any]:
    """Raise ValueError unless the seekable ``f`` holds a whole, uncorrupted checkpoint."""
    start = f.tell()
    if header_step(f) is None:
        f.seek(start)
        return _decode_v1(f.read())
    _verify(f, start)
    return _payload(f, start)


def _decode_v1(data: bytes) -> dict[str, Any]:
    head = len(MAGIC_V1)
    if len(data) < head + 32:
        raise ValueError("not a divrepro checkpoint (bad header or truncated)")
    digest, payload = data[head : head + 32], data[head + 32 :]
    if hashlib.sha256(payload).digest() != digest:
        raise ValueError("checksum mismatch (truncated or corrupt)")
    return torch.load(io.BytesIO(payload), weights_only=False, map_location="cpu")


def encode(state: dict[str, Any]) -> bytes:
    """The file's bytes, in memory (small states and tests; :func:`save` streams)."""
    buf = io.BytesIO()
    write(buf, state)
    return buf.getvalue()


def decode(data: bytes) -> dict[str, Any]:
    """Raise ValueError unless ``data`` is a whole, uncorrupted checkpoint."""
    return read(io.BytesIO(data))


def save(run_dir: Path, state: dict[str, Any]) -> None:
    """Write ``state`` as the current checkpoint; the old current becomes the previous."""
    current = Path(run_dir) / CURRENT
    if current.exists():
        current.replace(Path(run_dir) / PREVIOUS)
    atomic_write_stream(current, lambda f: write(f, state))


def _candidates(
    run_dir: Path, warn: Callable[[str], None]
) -> dict[int, tuple[Path, Callable[[], dict[str, Any]]]]:
    """Step -> (file, loader) of one seed's checkpoints, from their headers alone (a file of
    the first layout is loaded to learn its step); a bad header is reported and skipped."""
    out: dict[int, tuple[Path, Callable[[], dict[str, Any]]]] = {}
    for name in (CURRENT, PREVIOUS):
        path = Path(run_dir) / name
        if not path.exists():
            continue
        try:
            with path.open("rb") as f:
                step = header_step(f)
            if step is None:
                state = _load(path)
                out.setdefault(state["shared"]["step"], (path, lambda s=state: s))
            else:
                out.setdefault(step, (path, lambda p=path: _load(p)))
        except Exception as err:  # noqa: BLE001 - any failure to read means unusable
            warn(f"checkpoint {path} is unusable ({err}); falling back")
    return out


def _load(path: Path) -> dict[str, Any]:
    with path.open("rb") as f:
        return read(f)


def latest_common(
    run_dirs: list[Path], warn: Callable[[str], None]
) -> dict[str, Any] | None:
    """The merged state at the newest step every seed has a whole checkpoint of. Only the
    files of the step tried are checked and loaded (a checksum pass, then the load): a
    replay-sized checkpoint is not loaded to be dropped. A file that fails is reported and
    the next common step is tried."""
    per_seed = [_candidates(d, warn) for d in run_dirs]
    while per_seed and (common := set.intersection(*(set(c) for c in per_seed))):
        step, states = max(common), []
        for c in per_seed:
            path, load = c[step]
            try:
                states.append(load())
            except Exception as err:  # noqa: BLE001 - any failure to read means unusable
                warn(f"checkpoint {path} is unusable ({err}); falling back")
                del c[step]
                break
        else:
            return merge(states)
    return None


def remove(run_dir: Path) -> None:
    for name in (CURRENT, PREVIOUS):
        (Path(run_dir) / name).unlink(missing_ok=True)
