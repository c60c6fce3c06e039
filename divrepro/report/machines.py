"""Which CPUs, and which numerics, made the runs of each results directory.

Runs are bit-identical only on the same numerics (core/numerics.py), so the report says per
results directory which machines its runs came from. Runs from before the numerics were
recorded (2026-12-18) say so.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pandas as pd

from divrepro.report.load import Run

UNRECORDED = "not recorded"
SECTIONS = ("gridworld", "mujoco", "atari")


def results_dir(run: Run, roots: list[Path]) -> str:
    """The directory a run belongs to: the part of its path before its section's folder."""
    parts = run.path.parts
    for i in range(len(parts) - 1, -1, -1):
        if parts[i] in SECTIONS and i + 1 < len(parts):
            return Path(*parts[:i]).as_posix() if i else "."
    return Path(roots[0]).as_posix()


def machine_of(run: Run) -> tuple[str, str]:
    """(CPU model with its vector flags and torch's ISA, numerics mode) of one run."""
    num = run.meta.get("numerics")
    if not num:
        return UNRECORDED, UNRECORDED
    flags = [f for f in num.get("flags", []) if f.startswith(("avx512", "amx"))]
    isa = num.get("isa")
    family = num.get("family")  # recorded since 2026-12-21
    detail = ", ".join([*([f"family/model {family}"] if family else []),
                        *([f"torch {isa}"] if isa else []), *flags])
    return f"{num.get('cpu', '?')}" + (f" ({detail})" if detail else ""), num.get("mode", "?")


def machines_frame(runs: list[Run], roots: list[Path]) -> pd.DataFrame:
    """One row per results directory: its runs, and how many came from each CPU and mode."""
    groups: dict[str, list[Run]] = {}
    for run in runs:
        groups.setdefault(results_dir(run, roots), []).append(run)
    rows = []
    for where, members in sorted(groups.items()):
        cpus = Counter(machine_of(r)[0] for r in members)
        modes = Counter(machine_of(r)[1] for r in members)
        rows.append({"results directory": where, "runs": len(members),
                     "CPUs (runs)": "; ".join(f"{c} ({n})" for c, n in cpus.most_common()),
                     "numerics (runs)": "; ".join(f"{m} ({n})" for m, n in modes.most_common())})
    return pd.DataFrame(rows)


def machines_markdown(df: pd.DataFrame) -> str:
    head = ("Which CPUs made each directory's runs: runs reproduce bit for bit only on the "
            "same numerics (REPRODUCE.md, 'Reproducible on any CPU'); 'not recorded' marks "
            "runs from before 2026-12-18.\n\n")
    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(str(row[c]) for c in cols) + " |" for _, row in df.iterrows()]
    return head + "\n".join(lines) + "\n"
