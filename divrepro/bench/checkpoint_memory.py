"""Peak memory of writing and reading one DDPG checkpoint, against the replay it holds.

A Humanoid replay is 2.9 GB a seed at 1M steps, so what a checkpoint costs beyond the live
replay decides whether a 5-seed cell fits a 24 GiB machine. This builds a real DDPGTrainer,
fills ``--rows`` rows of each seed's replay with random data (``--capacity`` rows allocated,
as a run of that many steps would), then writes every seed's checkpoint the way
runs/resume.py does and reads them back the way a resume does, each in a fresh subprocess so
that each peak is its own (Linux: VmHWM reset by clear_refs just before):

    python -m divrepro.bench.checkpoint_memory --task Humanoid --seeds 2 --rows 100000

prints one JSON line: the filled replay's bytes, and the save's and load's peak RSS above the
process with its replay filled, in bytes and as multiples of the filled replay.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path


def _status(field: str) -> int:
    """A /proc/self/status memory field (VmRSS: now, VmHWM: the peak), bytes."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) * 1024
    raise KeyError(field)


def _reset_peak() -> None:
    """Set VmHWM to the resident set now (Linux's clear_refs, value 5)."""
    Path("/proc/self/clear_refs").write_text("5")


def _trainer(task: str, seeds: int, rows: int, capacity: int):  # noqa: ANN202 - a DDPGTrainer
    import gymnasium as gym
    import numpy as np

    import divrepro.envs  # noqa: F401 - registers the tasks
    from divrepro.algos.ddpg import DDPGConfig
    from divrepro.algos.ddpg_trainer import DDPGTrainer
    from divrepro.sections.mujoco import TASKS

    env_id = TASKS[task]
    cfg = DDPGConfig(method="ddpg-div-dis", total_steps=capacity)
    trainer = DDPGTrainer(cfg, lambda: gym.make(env_id), list(range(seeds)))
    replay, gen = trainer.replay, np.random.default_rng(0)
    for name in replay.FIELDS:  # touch the filled rows, as a run of ``rows`` steps would
        arr = getattr(replay, name)
        for start in range(0, rows, 10_000):  # in chunks: a big temporary would raise the peak
            part = arr[:, start : min(rows, start + 10_000)]
            part[...] = gen.standard_normal(part.shape).astype(arr.dtype)
    replay.ptr, replay.size = rows % capacity, rows
    return trainer, sum(getattr(replay, n)[:, :rows].nbytes for n in replay.FIELDS)


def _child(args: argparse.Namespace) -> dict[str, int]:
    from divrepro.runs import checkpoint

    trainer, filled = _trainer(args.task, args.seeds, args.rows, args.capacity)
    paths = [Path(args.dir) / f"seed-{k}" for k in range(args.seeds)]
    _reset_peak()
    before = _status("VmRSS")
    if args.phase == "save":
        full = trainer.state_dict()  # what train_resumable's save() does
        for k, path in enumerate(paths):
            path.mkdir(parents=True, exist_ok=True)
            checkpoint.save(path, checkpoint.split(full, k))
    else:
        trainer.load_state_dict(checkpoint.latest_common(paths, print))
    return {"filled_bytes": filled, "peak_above_bytes": _status("VmHWM") - before,
            "file_bytes": sum((p / checkpoint.CURRENT).stat().st_size for p in paths)}


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--task", default="Humanoid")
    p.add_argument("--seeds", type=int, default=2)
    p.add_argument("--rows", type=int, default=100_000)
    p.add_argument("--capacity", type=int, default=200_000)
    p.add_argument("--phase", choices=["save", "load"], help=argparse.SUPPRESS)
    p.add_argument("--dir", help=argparse.SUPPRESS)
    argv = sys.argv[1:] if argv is None else argv
    args = p.parse_args(argv)
    if args.phase:
        print(json.dumps(_child(args)))
        return
    out: dict[str, object] = {k: getattr(args, k) for k in ("task", "seeds", "rows", "capacity")}
    with tempfile.TemporaryDirectory() as tmp:
        for phase in ("save", "load"):
            cmd = [sys.executable, "-m", "divrepro.bench.checkpoint_memory", *argv,
                   "--phase", phase, "--dir", tmp]
            got = json.loads(subprocess.run(cmd, check=True, capture_output=True,
                                            text=True).stdout.splitlines()[-1])
            out["filled_bytes"], out["file_bytes"] = got["filled_bytes"], got["file_bytes"]
            out[f"{phase}_peak_above_bytes"] = got["peak_above_bytes"]
            out[f"{phase}_peak_x_filled"] = round(got["peak_above_bytes"] / got["filled_bytes"], 2)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
