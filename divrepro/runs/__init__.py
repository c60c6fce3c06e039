"""The run-directory contract every section and the report rely on.

``<runs-dir>/<section>/<cell...>/<method>/seed-<k>/`` holds
- ``config.json``: ``{"run": <what determines the result>, "meta": <versions, git commit, time>}``;
- ``progress.csv``: one row per finished episode (columns: core/progress.py);
- ``result.json``: written last; its presence marks the run finished;
- section extras such as the gridworld's ``visits.npz``.

Files are written to a temporary name and renamed, so they appear whole or not at all.
"""

from __future__ import annotations

import csv
import io
import json
import os
import platform
import subprocess
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from divrepro import __version__
from divrepro.core import numerics
from divrepro.core.errors import UserError
from divrepro.core.progress import PROGRESS_COLUMNS
from divrepro.stats import last_episodes_mean


@dataclass
class SeedOutcome:
    seed: int
    status: str  # "trained", "skipped" (already finished) or "busy" (locked by another process)
    last10: float | None
    path: Path


def read_last10(path: Path) -> float | None:
    return json.loads((path / "result.json").read_text()).get("last10_return")


def read_learner_digest(path: Path) -> str | None:
    """A finished run's ``learner_sha256`` (runs/checkpoint.tensor_digest); None if older."""
    return json.loads((path / "result.json").read_text()).get("learner_sha256")


def seed_dir(runs_dir: Path, section: str, cell: str, method: str, seed: int) -> Path:
    return Path(runs_dir) / section / cell / method / f"seed-{seed}"


def file_mode() -> int:
    """The mode a plain ``open()`` would give a new file: 0o666 less the process's umask."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def atomic_write_stream(path: Path, write: Callable[[BinaryIO], None]) -> None:
    """Call ``write(f)`` on a temp file and rename it to ``path``, so a reader never sees
    half a file. mkstemp makes the temp file 0600; it gets the umask's mode, so a group
    sharing the runs can read them."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w+b") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
            os.fchmod(f.fileno(), file_mode())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """:func:`atomic_write_stream` of ``data``."""
    atomic_write_stream(path, lambda f: f.write(data))


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def atomic_write_json(path: Path, obj: Any) -> None:
    atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")


def atomic_save_npz(path: Path, **arrays: np.ndarray) -> None:
    """Compressed npz, written atomically."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    atomic_write_bytes(path, buf.getvalue())


def _git_commit() -> str | None:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True, text=True, timeout=5, check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def package_versions() -> dict[str, str]:
    import gymnasium
    import torch

    return {
        "divrepro": __version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "torch": torch.__version__,
        "gymnasium": gymnasium.__version__,
    }


def meta() -> dict[str, Any]:
    """What config.json records beside the run: versions, commit, time, and the machine with
    its numerics (core/numerics.py: CPU model, torch's instruction set, MKL and oneDNN, the
    switches in force, threads), which decide whether two runs can be bit-identical."""
    return {
        "versions": package_versions(),
        "git_commit": _git_commit(),
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform()},
        "numerics": numerics.record(),
    }


def run_status(path: Path, run: dict[str, Any]) -> str:
    """'new', 'finished' or 'partial' for the run directory ``path`` asked to hold ``run``.

    Raises UserError when the directory holds a run with a different configuration: it is
    never overwritten.
    """
    cfg_path = path / "config.json"
    if not cfg_path.exists():
        return "new"
    try:
        existing = json.loads(cfg_path.read_text())["run"]
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise UserError(f"{cfg_path} is unreadable ({err}); move it away to rerun") from err
    if existing != json.loads(json.dumps(run)):
        diff = sorted(_diff_keys(existing, run))
        raise UserError(
            f"{path} holds a run with a different configuration (differs in: "
            f"{', '.join(diff)}); use another --runs-dir or remove that directory"
        )
    return "finished" if (path / "result.json").exists() else "partial"


def _diff_keys(a: Any, b: Any, prefix: str = "") -> set[str]:
    b = json.loads(json.dumps(b))
    if isinstance(a, dict) and isinstance(b, dict):
        out: set[str] = set()
        for key in set(a) | set(b):
            out |= _diff_keys(a.get(key), b.get(key), f"{prefix}{key}.")
        return out
    return set() if a == b else {prefix.rstrip(".")}


def append_history(path: Path, event: str, step: int) -> None:
    """One line per training session event, so a run's start/resume/finish can be audited."""
    stamp = datetime.now(timezone.utc).isoformat(timespec="seconds")
    with open(path / "history.log", "a") as f:
        f.write(f"{stamp} pid={os.getpid()} {event} step={step}\n")


def write_config(path: Path, run: dict[str, Any]) -> None:
    atomic_write_json(path / "config.json", {"run": run, "meta": meta()})


def progress_csv(rows: list[dict[str, Any]],
                 columns: tuple[str, ...] = PROGRESS_COLUMNS) -> str:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: ("" if row.get(k) is None else row[k]) for k in columns})
    return buf.getvalue()


def write_progress(path: Path, rows: list[dict[str, Any]],
                   columns: tuple[str, ...] = PROGRESS_COLUMNS) -> None:
    atomic_write_text(path / "progress.csv", progress_csv(rows, columns))


def last_ten_average(rows: list[dict[str, Any]]) -> float | None:
    """The paper's evaluation: mean return of the last ten training episodes (Sec. 4.2)."""
    if not rows:
        return None
    return last_episodes_mean([r["return"] for r in rows])


def write_result(path: Path, rows: list[dict[str, Any]], extra: dict[str, Any]) -> None:
    result = {
        "episodes": len(rows),
        "last10_return": last_ten_average(rows),
        "last10_success": (last_episodes_mean([r["success"] for r in rows])
                           if rows and rows[-1].get("success") is not None else None),
        **extra,
    }
    atomic_write_json(path / "result.json", result)


def check_writable(runs_dir: Path) -> None:
    """Fail early, with one line, when ``runs_dir`` cannot be created or written."""
    runs_dir = Path(runs_dir)
    try:
        runs_dir.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=runs_dir, prefix=".write-test-")
        os.close(fd)
        os.unlink(tmp)
    except OSError as err:
        raise UserError(f"runs directory {runs_dir} is not writable: {err.strerror}") from err
