"""``divrepro verify``: rerun committed runs and say which repeat bit for bit."""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from divrepro.cli.common import console
from divrepro.cli.options import Device, directory


def verify(
    results: Annotated[Path, typer.Argument(
        help="A committed results directory (results/table1-scaled) or any runs directory.",
        parser=directory)],
    cell: Annotated[str | None, typer.Option(
        help="Only this cell: sparse-50, SparseReacher, Freeway, ...")] = None,
    method: Annotated[str | None, typer.Option(help="Only this method.")] = None,
    seed: Annotated[list[int] | None, typer.Option(help="Only this seed; repeatable.")] = None,
    budget: Annotated[str | None, typer.Option(
        help="Only runs at this named budget: smoke or paper.")] = None,
    runs_dir: Annotated[Path | None, typer.Option(
        help="Where the reruns go (kept). [default: a temporary directory, removed]",
        parser=directory)] = None,
    device: Device = "cpu",
) -> None:
    """Rerun committed runs from their config.json; say per run identical or different.

    Identical means progress.csv apart from wall_time and, where recorded, learner_sha256;
    for a cell with a difference, whether the rerun's mean last-ten return lies inside the
    committed seeds' 95% bootstrap interval. Exits 1 when any run is not identical."""
    from divrepro.verify import cell_verdicts
    from divrepro.verify import verify as run_verify

    with tempfile.TemporaryDirectory(prefix="divrepro-verify-") as tmp:
        scratch = runs_dir or Path(tmp)
        rows = run_verify(results, scratch, cell, method, seed, budget, device,
                          log=lambda m: console.print(f"divrepro: {m}"))
    table = Table(title=f"divrepro verify {results}")
    for col in ("cell", "method", "seed", "result", "last-10 committed / rerun",
                "committed on", "rerun on"):
        table.add_column(col)
    for r in rows:
        verdict = ("identical" if r["identical"] else
                   f"not rebuilt ({', '.join(r['differ'])} differ)" if not r["rebuilt"]
                   else "different")
        if r["identical"] and not r["learner_compared"]:
            verdict += " (progress only)"
        table.add_row(r["cell"], r["method"], str(r["seed"]), verdict,
                      f"{_f(r['committed_last10'])} / {_f(r['rerun_last10'])}",
                      r["committed_cpu"], r["rerun_cpu"])
    Console().print(table)
    added = sorted({a for r in rows for a in r["added"]})
    if added:
        console.print(f"fields added to the code since the committed runs (their defaults): "
                      f"{', '.join(added)}")
    for c in cell_verdicts(rows):
        lo, hi = c["committed_ci"]
        within = {True: "inside", False: "outside", None: "-"}[c["within"]]
        console.print(f"{c['cell']} {c['method']}: {c['identical']} of {c['runs']} runs "
                      f"identical; rerun mean last-10 {_f(c['rerun_mean'])}, committed "
                      f"{_f(c['committed_mean'])} [95% CI {_f(lo)}, {_f(hi)}]: {within}")
    if not all(r["identical"] for r in rows):
        raise typer.Exit(1)


def _f(x: float | None) -> str:
    return "-" if x is None or x != x else f"{x:.3f}"
