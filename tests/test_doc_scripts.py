"""The scripts that print REPRODUCE.md's rows print what REPRODUCE.md says (committed runs)."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_mujoco_cells_prints_strikers_rows_as_reproduce_has_them():
    out = subprocess.run([sys.executable, "scripts/mujoco_cells.py", "results/mujoco-r2",
                          "--steps", "1000000"], cwd=ROOT, check=True, capture_output=True,
                         text=True).stdout
    line = next(x for x in out.splitlines() if x.startswith("Striker 1,000,000 ddpg-ou:"))
    # REPRODUCE.md, Striker under `unit`: seeds 0-4, first / last 100K, saturated, wall
    for part in ("last-ten return -389 -371 -411 -434 -394 (mean -400)",
                 "return first / last 100K -348 / -410", "saturated 0.13 / 0.25",
                 "wall 2867 s"):
        assert part in line, (part, line)
