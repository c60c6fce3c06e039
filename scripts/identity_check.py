"""The refactoring guard: train a fixed set of seeded runs and print one digest per run.

Run it on two versions of the code on the same CPU (results are bit-identical only on the same
numerics: README, "Reproducibility"); any line that differs is a change of behaviour.

    python scripts/identity_check.py OUT            # trains into OUT/, writes OUT/digests.json
    python scripts/identity_check.py OUT --code WORKTREE   # with another commit's code
    python scripts/identity_check.py OUT --compare OTHER/digests.json

Each digest is the sha256 of a run's progress.csv without its wall_time column, and the
run's learner_sha256 (runs/checkpoint.tensor_digest: networks and optimiser moments).
Checked: the sparse 50x50 Div-DQN cell (seeds 0-4 as one ensemble, paper budget) and seed 3
alone; DQN and Div-DQN (Linear) at 20K steps; SparseReacher Div-DDPG (Dis and Linear) at 5K
steps; Freeway Div-A2C (Rea) at 35K agent steps (16 episodes end), Div-A2C (Pro) at the smoke
budget; Freeway Div-DQN (Dis) at 3K steps (one episode). About 12 minutes on one core.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

from divrepro.verify import progress_digest

RUNS: dict[str, list[str]] = {
    "div-dqn-cell": ["gridworld", "--size", "50", "--reward", "sparse", "--method", "div-dqn",
                     "--seeds", "5"],
    "div-dqn-seed3": ["gridworld", "--size", "50", "--reward", "sparse", "--method", "div-dqn",
                      "--seed", "3"],
    "dqn-short": ["gridworld", "--size", "50", "--reward", "sparse", "--method", "dqn",
                  "--method", "noisy-dqn", "--seeds", "2", "--steps", "20000"],
    "div-dqn-linear": ["gridworld", "--size", "50", "--reward", "deceptive", "--method",
                       "div-dqn-linear", "--seeds", "2", "--steps", "20000"],
    "ddpg": ["mujoco", "--task", "SparseReacher", "--method", "ddpg-div-dis", "--method",
             "ddpg-div-linear", "--seed", "0", "--steps", "5000", "--device", "cpu"],
    "a2c-rea": ["atari", "--game", "Freeway", "--method", "div-a2c-rea", "--seed", "0",
                "--steps", "35000", "--device", "cpu"],
    "a2c-pro": ["atari", "--game", "Freeway", "--method", "div-a2c-pro", "--seed", "0",
                "--budget", "smoke", "--device", "cpu"],
    "dqn-freeway": ["atari", "--game", "Freeway", "--method", "div-dqn-dis", "--seed", "0",
                    "--steps", "3000", "--device", "cpu"],
}
# the reference runs of portable numerics (issue 27): run with --numerics portable --only ...
PORTABLE = {
    "ref-div-dqn": ["gridworld", "--size", "50", "--reward", "sparse", "--method", "div-dqn",
                    "--seed", "0", "--steps", "20000"],
    "ref-ddpg-div-dis": ["mujoco", "--task", "SparseReacher", "--method", "ddpg-div-dis",
                         "--seed", "0", "--steps", "5000", "--device", "cpu"],
    "ref-a2c-rea": ["atari", "--game", "Freeway", "--method", "div-a2c-rea", "--seed", "0",
                    "--steps", "35000", "--device", "cpu"],
}
RUNS.update(PORTABLE)


def digests(root: Path) -> dict[str, dict[str, str | None]]:
    out = {}
    for result in sorted(root.rglob("result.json")):
        run = result.parent
        out[str(run.relative_to(root))] = {
            "progress": progress_digest(run),
            "learner_sha256": json.loads(result.read_text()).get("learner_sha256")}
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", type=Path)
    p.add_argument("--compare", type=Path, help="digests.json of the other version")
    p.add_argument("--only", action="append", help="run only these entries of RUNS")
    p.add_argument("--numerics", default="native", help="divrepro --numerics (native)")
    p.add_argument("--code", type=Path, help="train with the divrepro of this checkout (a git "
                   "worktree of another commit) instead of the installed one")
    args = p.parse_args()
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    if args.code:
        env["PYTHONPATH"] = str(args.code.resolve())
    for name, argv in RUNS.items():
        if (name not in args.only) if args.only else name in PORTABLE:
            continue
        # native passes no flag, so the same command runs on code older than --numerics
        mode = [] if args.numerics == "native" else ["--numerics", args.numerics]
        cmd = [sys.executable, "-m", "divrepro.cli.app", *mode, *argv, "--runs-dir",
               str(args.out / name)]
        print("+", " ".join(cmd[1:]), flush=True)
        subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL)
    found = digests(args.out)
    (args.out / "digests.json").write_text(json.dumps(found, indent=1) + "\n")
    for run, d in found.items():
        print(f"{run}: progress {d['progress'][:16]} learner {str(d['learner_sha256'])[:16]}")
    if args.compare:
        other = json.loads(args.compare.read_text())
        # only the runs made here are compared: --only may run a subset of the other's
        differ = [r for r in sorted(found) if found[r] != other.get(r)]
        print(f"{len(found) - len(differ)} of {len(found)} runs identical to {args.compare}")
        for r in differ:
            print(f"DIFFERS: {r}: {found[r]} vs {other.get(r, 'not in it')}")
        for r in sorted(set(other) - set(found)):
            print(f"not run here: {r}")
        sys.exit(1 if differ else 0)


if __name__ == "__main__":
    main()
