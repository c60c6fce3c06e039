"""``divrepro bench``: throughput benchmarks beside Stable-Baselines3."""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable
from types import SimpleNamespace
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from divrepro.cli.common import choose, console
from divrepro.cli.options import bench_options
from divrepro.core.device import resolve_device
from divrepro.core.errors import UserError

bench_app = typer.Typer(help="Throughput benchmarks (env steps per second).",
                        no_args_is_help=True, rich_markup_mode=None)


@bench_app.command("gridworld")
@bench_options(steps=3000, warmup=500, peer="DQN", methods="dqn, noisy-dqn, div-dqn",
               seed_counts="1, 4, 8, 16")
def bench_gridworld(
    timing: SimpleNamespace,
    size: Annotated[int, typer.Option(help="Grid side length.")] = 50,
) -> None:
    """Env steps/s of each method batched over 1, 4, 8 and 16 seeds, beside SB3's DQN."""
    from divrepro.bench.gridworld import run_gridworld_bench
    from divrepro.sections.gridworld import METHODS, SECTION, Gridworld

    methods, counts = check_timing(timing, METHODS, list(Gridworld.default_methods), 32,
                                   [1, 4, 8, 16])
    SECTION.select([size], "sparse")  # the same bounds as divrepro gridworld --size
    with console.status("timing (this trains for real)..."):
        rows, machine = run_gridworld_bench(methods, counts, size, timing.steps, timing.warmup,
                                            timing.sb3, timing.threads)
    print_bench("Gridworld training throughput", rows, machine, timing.sb3, timing.json)


def check_timing(timing: SimpleNamespace, allowed: Iterable[str], default: list[str],
                 min_warmup: int, default_counts: list[int]) -> tuple[list[str], list[int]]:
    """The methods and seed counts to time, after checking every bench option's range."""
    methods = choose("--method", timing.method, allowed, default)
    counts = getattr(timing, "seeds", None) or default_counts
    timing.threads = timing.threads or [1]
    if min(counts) < 1 or timing.steps < 1 or min(timing.threads) < 1:
        raise UserError("--seeds, --steps and --threads must be positive")
    if timing.warmup < min_warmup:
        raise UserError(f"--warmup must be at least {min_warmup}, got {timing.warmup}")
    return methods, counts


def per_thread_count(threads: list[int], bench: Callable[[int], tuple[list, dict[str, str]]]
                     ) -> tuple[list, dict[str, str]]:
    """One bench per torch thread count, rows concatenated (the machine line is shared)."""
    rows: list = []
    machine: dict[str, str] = {}
    for t in threads:
        more, machine = bench(t)
        rows += more
    return rows, machine


def bench_records(rows: list, machine: dict[str, str]) -> list[dict[str, object]]:
    """One dict per row: each row's steps/s, and its ratio to its own 1-seed and to SB3's rate
    (None where there is nothing to compare with), plus the machine's description."""
    single = {(r.name, r.threads, r.precision): r.total_steps_per_s for r in rows
              if r.seeds == 1}
    sb3 = {(r.name, r.threads): r.total_steps_per_s for r in rows if r.name.startswith("stable")}
    sb3_rate = {t: v for (_, t), v in sb3.items()}
    out = []
    for r in rows:
        base = single.get((r.name, r.threads, r.precision))
        if r.name.startswith("stable"):
            ref = r.total_steps_per_s
        else:
            ref = sb3.get((r.ref, r.threads)) if r.ref else sb3_rate.get(r.threads)
        implementation, _, method = r.name.partition(" ")
        out.append({"implementation": implementation, "method": method,
                    "precision": r.precision, "threads": r.threads,
                    "seeds": r.seeds, "steps_per_s_each_seed": round(r.lockstep_steps_per_s, 1),
                    "steps_per_s": round(r.total_steps_per_s, 1),
                    "x_own_1_seed": round(r.total_steps_per_s / base, 2) if base else None,
                    "x_sb3": round(r.total_steps_per_s / ref, 2) if ref else None,
                    **machine})
    return out


def print_bench(title: str, rows: list, machine: dict[str, str], sb3_asked: bool,
                as_json: bool = False) -> None:
    """The rows as one table, or (``as_json``) one JSON object per row on stdout."""
    if sb3_asked and not any(r.name.startswith("stable") for r in rows):
        # markup off: rich would read "[bench]" as a style tag and print "pip install -e '.'"
        console.print("stable-baselines3 is not installed: pip install -e '.[bench]'",
                      markup=False)
    records = bench_records(rows, machine)
    if as_json:
        for rec in records:
            print(json.dumps(rec), flush=True)
        return
    table = Table(title=f"{title} (" + ", ".join(f"{k} {v}" for k, v in machine.items()) + ")")
    for col in ("implementation", "precision", "threads", "seeds", "steps/s of each seed",
                "steps/s summed over seeds", "x own 1-seed", "x SB3"):
        table.add_column(col, justify="right")
    for rec in records:
        table.add_row(f"{rec['implementation']} {rec['method']}", str(rec["precision"]),
                      str(rec["threads"]),
                      str(rec["seeds"]), f"{rec['steps_per_s_each_seed']:,.0f}",
                      f"{rec['steps_per_s']:,.0f}", _ratio(rec["x_own_1_seed"]),
                      _ratio(rec["x_sb3"]))
    Console().print(table)


def _ratio(x: object) -> str:
    return "-" if x is None else f"{float(x):.1f}"  # type: ignore[arg-type]


@bench_app.command("mujoco")
@bench_options(steps=3000, warmup=1000, peer="DDPG", methods="all four DDPG methods",
               seed_counts="1, 3")
def bench_mujoco(timing: SimpleNamespace) -> None:
    """DDPG env steps/s on HalfCheetah-v5 for each method, beside SB3's DDPG (same nets, batch)."""
    from divrepro.algos.ddpg import METHODS
    from divrepro.bench.mujoco import run_mujoco_bench

    methods, counts = check_timing(timing, METHODS, list(METHODS), 64, [1, 3])
    with console.status("timing (this trains for real)..."):
        rows, machine = per_thread_count(timing.threads, lambda t: run_mujoco_bench(
            methods, counts, timing.steps, timing.warmup, timing.sb3, t))
    print_bench("MuJoCo DDPG training throughput", rows, machine, timing.sb3, timing.json)


@bench_app.command("atari")
@bench_options(steps=2000, warmup=1000, peer="DQN and A2C",
               methods="dqn, div-dqn-dis, a2c, div-a2c-pro")
def bench_atari(
    timing: SimpleNamespace,
    device: Annotated[str, typer.Option(help="cpu, cuda or auto.")] = "cpu",
    precision: Annotated[list[str] | None, typer.Option(
        help="fp32 or bf16 (autocast for the training passes); repeatable. "
             "[default: fp32 and bf16]")] = None,
) -> None:
    """Agent steps/s of the DQN and A2C learners on Freeway per precision, beside SB3's.

    Same networks; "x SB3" is against SB3's fp32 of the same family."""
    from divrepro.bench.atari import run_atari_bench
    from divrepro.core.precision import PRECISIONS
    from divrepro.sections.atari import METHODS

    precisions = choose("--precision", precision, PRECISIONS, list(PRECISIONS))

    if timing.steps < 80:
        raise UserError(f"--steps must be at least 80, got {timing.steps}")
    methods, _ = check_timing(timing, METHODS, ["dqn", "div-dqn-dis", "a2c", "div-a2c-pro"], 64,
                              [1])
    dev = str(resolve_device(device))
    with console.status("timing (this trains for real)..."):
        rows, machine = per_thread_count(timing.threads, lambda t: run_atari_bench(
            methods, timing.steps, timing.warmup, timing.sb3, dev, t, precisions))
    print_bench("Atari training throughput (agent steps/s)", rows, machine, timing.sb3, timing.json)
