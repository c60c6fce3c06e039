"""``divrepro bench``: throughput benchmarks beside Stable-Baselines3."""

from __future__ import annotations

from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from divrepro.cli.common import choose, console
from divrepro.core.device import resolve_device
from divrepro.core.errors import UserError

bench_app = typer.Typer(help="Throughput benchmarks (env steps per second).",
                        no_args_is_help=True)


@bench_app.command("gridworld")
def bench_gridworld(
    method: Annotated[list[str] | None, typer.Option(
        help="Methods to time; repeatable. [default: dqn, noisy-dqn, div-dqn]")] = None,
    seeds: Annotated[list[int] | None, typer.Option(
        help="Seed counts to batch; repeatable. [default: 1, 4, 8, 16]")] = None,
    size: Annotated[int, typer.Option(help="Grid side length.")] = 50,
    steps: Annotated[int, typer.Option(help="Timed steps per measurement.")] = 3000,
    warmup: Annotated[int, typer.Option(help="Untimed steps before learning starts.")] = 500,
    sb3: Annotated[bool, typer.Option(
        help="Also time Stable-Baselines3's DQN (needs the 'bench' extra).")] = True,
    threads: Annotated[list[int] | None, typer.Option(
        help="torch intra-op threads; repeatable. [default: 1]")] = None,
) -> None:
    """Env steps/s of each method batched over 1, 4, 8 and 16 seeds, beside SB3's DQN."""
    from divrepro.bench.gridworld import run_gridworld_bench
    from divrepro.sections.gridworld import METHODS, Gridworld

    methods = choose("--method", method, METHODS, list(Gridworld.default_methods))
    counts = seeds or [1, 4, 8, 16]
    if min(counts) < 1 or size < 2 or steps < 1 or warmup < 32:
        raise UserError("--seeds and --steps must be positive, --size >= 2, --warmup >= 32")
    with console.status("timing (this trains for real)..."):
        rows, machine = run_gridworld_bench(methods, counts, size, steps, warmup, sb3,
                                            threads or [1])
    print_bench("Gridworld training throughput", rows, machine)
    if sb3 and not any(r.name.startswith("stable") for r in rows):
        console.print("stable-baselines3 is not installed: pip install -e '.[bench]'")


def print_bench(title: str, rows: list, machine: dict[str, str]) -> None:
    """One table: each row's steps/s, and its ratio to its own 1-seed and to SB3's rate."""
    single = {(r.name, r.threads): r.total_steps_per_s for r in rows if r.seeds == 1}
    sb3 = {(r.name, r.threads): r.total_steps_per_s for r in rows if r.name.startswith("stable")}
    sb3_rate = {t: v for (_, t), v in sb3.items()}
    table = Table(title=f"{title} (" + ", ".join(f"{k} {v}" for k, v in machine.items()) + ")")
    for col in ("implementation", "threads", "seeds", "steps/s of each seed",
                "steps/s summed over seeds", "x own 1-seed", "x SB3"):
        table.add_column(col, justify="right")
    for r in rows:
        base = single.get((r.name, r.threads))
        if r.name.startswith("stable"):
            ref = r.total_steps_per_s
        else:
            ref = sb3.get((r.ref, r.threads)) if r.ref else sb3_rate.get(r.threads)
        table.add_row(r.name, str(r.threads), str(r.seeds), f"{r.lockstep_steps_per_s:,.0f}",
                      f"{r.total_steps_per_s:,.0f}",
                      f"{r.total_steps_per_s / base:.1f}" if base else "-",
                      f"{r.total_steps_per_s / ref:.1f}" if ref else "-")
    Console().print(table)


@bench_app.command("mujoco")
def bench_mujoco(
    method: Annotated[list[str] | None, typer.Option(
        help="DDPG methods to time; repeatable. [default: all four]")] = None,
    seeds: Annotated[list[int] | None, typer.Option(
        help="Seed counts to batch; repeatable. [default: 1, 3]")] = None,
    steps: Annotated[int, typer.Option(help="Timed env steps per measurement.")] = 3000,
    warmup: Annotated[int, typer.Option(help="Untimed steps before learning starts.")] = 1000,
    sb3: Annotated[bool, typer.Option(
        help="Also time Stable-Baselines3's DDPG (needs the 'bench' extra).")] = True,
    threads: Annotated[int, typer.Option(help="torch intra-op threads.")] = 1,
) -> None:
    """DDPG env steps/s on HalfCheetah-v5 for each method, beside SB3's DDPG (same nets, batch)."""
    from divrepro.algos.ddpg import METHODS
    from divrepro.bench.mujoco import run_mujoco_bench

    methods = choose("--method", method, METHODS, list(METHODS))
    counts = seeds or [1, 3]
    if min(counts) < 1 or steps < 1 or warmup < 64 or threads < 1:
        raise UserError("--seeds, --steps and --threads must be positive, --warmup >= 64")
    with console.status("timing (this trains for real)..."):
        rows, machine = run_mujoco_bench(methods, counts, steps, warmup, sb3, threads)
    print_bench("MuJoCo DDPG training throughput", rows, machine)
    if sb3 and not any(r.name.startswith("stable") for r in rows):
        console.print("stable-baselines3 is not installed: pip install -e '.[bench]'")


@bench_app.command("atari")
def bench_atari(
    method: Annotated[list[str] | None, typer.Option(
        help="Methods to time; repeatable. [default: dqn, div-dqn-dis, a2c, div-a2c-pro]")
    ] = None,
    steps: Annotated[int, typer.Option(help="Timed agent steps per measurement.")] = 2000,
    warmup: Annotated[int, typer.Option(help="Untimed steps before learning starts.")] = 1000,
    sb3: Annotated[bool, typer.Option(
        help="Also time Stable-Baselines3's DQN and A2C (needs the 'bench' extra).")] = True,
    device: Annotated[str, typer.Option(help="cpu, cuda or auto.")] = "cpu",
    threads: Annotated[int, typer.Option(help="torch intra-op threads.")] = 1,
) -> None:
    """Agent steps/s on Freeway of the DQN and A2C learners, beside SB3's (same nets, ratio)."""
    from divrepro.bench.atari import run_atari_bench
    from divrepro.sections.atari import METHODS

    methods = choose("--method", method, METHODS, ["dqn", "div-dqn-dis", "a2c", "div-a2c-pro"])
    if steps < 80 or warmup < 64 or threads < 1:
        raise UserError("--steps must be >= 80, --warmup >= 64, --threads >= 1")
    dev = str(resolve_device(device))
    with console.status("timing (this trains for real)..."):
        rows, machine = run_atari_bench(methods, steps, warmup, sb3, dev, threads)
    print_bench("Atari training throughput (agent steps/s)", rows, machine)
