"""Checkpoints: one file per seed, checksummed, the previous one kept as a fallback.

A trainer's state is ``{"shared": ..., "per_seed": ...}`` where every per-seed leaf has the
seeds on its first axis. :func:`split` cuts it into one state per seed and :func:`merge` glues
seed states back together, so a batched run's checkpoint lives in each seed's own directory.

File layout: ``MAGIC`` + sha256(payload) + payload (``torch.save`` bytes). A truncated or
corrupt file fails the checksum and is reported; the previous checkpoint is used instead.
"""

from __future__ import annotations

import hashlib
import io
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch

from divrepro.runs import atomic_write_bytes

MAGIC = b"DIVREPRO-CKPT-1\n"
CURRENT, PREVIOUS = "checkpoint.pt", "checkpoint.prev.pt"


def _map_leaves(tree: Any, fn: Callable[[Any], Any]) -> Any:
    if isinstance(tree, dict):
        return {k: _map_leaves(v, fn) for k, v in tree.items()}
    return fn(tree)


def split(state: dict[str, Any], k: int) -> dict[str, Any]:
    """The state of seed index ``k`` alone (its per-seed leaves sliced to length 1)."""

    def take(leaf: Any) -> Any:
        if isinstance(leaf, torch.Tensor):
            return leaf[k : k + 1].clone()
        if isinstance(leaf, np.ndarray):
            return leaf[k : k + 1].copy()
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


def encode(state: dict[str, Any]) -> bytes:
    buf = io.BytesIO()
    torch.save(state, buf)
    payload = buf.getvalue()
    return MAGIC + hashlib.sha256(payload).digest() + payload


def decode(data: bytes) -> dict[str, Any]:
    """Raise ValueError unless ``data`` is a whole, uncorrupted checkpoint."""
    head = len(MAGIC)
    if not data.startswith(MAGIC) or len(data) < head + 32:
        raise ValueError("not a divrepro checkpoint (bad header or truncated)")
    digest, payload = data[head : head + 32], data[head + 32 :]
    if hashlib.sha256(payload).digest() != digest:
        raise ValueError("checksum mismatch (truncated or corrupt)")
    return torch.load(io.BytesIO(payload), weights_only=False, map_location="cpu")


def save(run_dir: Path, state: dict[str, Any]) -> None:
    """Write ``state`` as the current checkpoint; the old current becomes the previous."""
    current = Path(run_dir) / CURRENT
    if current.exists():
        current.replace(Path(run_dir) / PREVIOUS)
    atomic_write_bytes(current, encode(state))


def load_candidates(run_dir: Path, warn: Callable[[str], None]) -> list[dict[str, Any]]:
    """Valid checkpoints of one seed, newest first; corrupt files are reported and skipped."""
    out = []
    for name in (CURRENT, PREVIOUS):
        path = Path(run_dir) / name
        if not path.exists():
            continue
        try:
            out.append(decode(path.read_bytes()))
        except Exception as err:  # noqa: BLE001 - any failure to read means unusable
            warn(f"checkpoint {path} is unusable ({err}); falling back")
    return sorted(out, key=lambda s: -s["shared"]["step"])


def latest_common(
    run_dirs: list[Path], warn: Callable[[str], None]
) -> dict[str, Any] | None:
    """The merged state at the newest step that every seed has a valid checkpoint for."""
    per_seed = [load_candidates(d, warn) for d in run_dirs]
    if not all(per_seed):
        return None
    common = set.intersection(*({s["shared"]["step"] for s in c} for c in per_seed))
    if not common:
        return None
    step = max(common)
    return merge([next(s for s in c if s["shared"]["step"] == step) for c in per_seed])


def remove(run_dir: Path) -> None:
    for name in (CURRENT, PREVIOUS):
        (Path(run_dir) / name).unlink(missing_ok=True)
