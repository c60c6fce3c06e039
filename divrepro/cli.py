"""The ``divrepro`` command line."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    ProgressColumn,
    Task,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.table import Table
from rich.text import Text

from divrepro import __version__
from divrepro.device import resolve_device
from divrepro.errors import Interrupted, UserError

app = typer.Typer(
    help="Reproduce Hong et al. (NeurIPS 2018), Diversity-Driven Exploration for Deep RL.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
console = Console(stderr=True)


class RateColumn(ProgressColumn):
    """Env steps per second (summed over the seeds trained together)."""

    def render(self, task: Task) -> Text:
        speed = task.finished_speed or task.speed
        return Text("-- steps/s" if speed is None else f"{speed:,.0f} steps/s", style="cyan")


def make_progress() -> Progress:
    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        RateColumn(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=console,
        disable=not console.is_terminal,
    )


def version_callback(value: bool) -> None:
    if value:
        print(f"divrepro {__version__}")
        raise typer.Exit()


@app.callback()
def root(
    version: Annotated[
        bool, typer.Option("--version", callback=version_callback, is_eager=True,
                           help="Show the version and exit.")
    ] = False,
) -> None:
    """Reproduce Hong et al. (NeurIPS 2018), Diversity-Driven Exploration for Deep RL."""


def resolve_seeds(seeds: int | None, seed: list[int] | None, default: int) -> list[int]:
    if seeds is not None and seed:
        raise UserError("give either --seeds N or --seed K (repeatable), not both")
    if seed:
        if any(s < 0 for s in seed):
            raise UserError("--seed values must be non-negative integers")
        return sorted(set(seed))
    n = default if seeds is None else seeds
    if n < 1:
        raise UserError(f"--seeds must be at least 1, got {n}")
    return list(range(n))


def gridworld_selection(
    size: list[int] | None, reward: str, method: list[str] | None, seeds: int | None,
    seed: list[int] | None, budget: str, steps: int | None, runs_dir: Path,
    obs: str = "scaled",
) -> tuple[list[int], list[str], list[str], list[int]]:
    """Validate the gridworld filters; refuse conflicting run directories before any training.

    Returns (sizes, rewards, methods, seeds).
    """
    from divrepro import gridworld as gw
    from divrepro import runs
    from divrepro.dqn import METHODS
    from divrepro.envs.gridworld import REWARD_SETTINGS
    from divrepro.presets import (
        BUDGETS,
        GRIDWORLD_DEFAULT_SEEDS,
        GRIDWORLD_METHODS,
        GRIDWORLD_SIZES,
    )

    sizes = size or list(GRIDWORLD_SIZES)
    for s in sizes:
        if s < 2:
            raise UserError(f"--size must be an integer of at least 2, got {s}")
    if reward != "both" and reward not in REWARD_SETTINGS:
        raise UserError(f"unknown --reward {reward!r}; choose sparse, deceptive or both")
    rewards = list(REWARD_SETTINGS) if reward == "both" else [reward]
    methods = method or list(GRIDWORLD_METHODS)
    for m in methods:
        if m not in METHODS:
            raise UserError(f"unknown --method {m!r}; choose from {', '.join(METHODS)}")
    if budget not in BUDGETS:
        raise UserError(f"unknown --budget {budget!r}; choose from {', '.join(BUDGETS)}")
    if steps is not None and steps < 1:
        raise UserError(f"--steps must be at least 1, got {steps}")
    if obs not in ("scaled", "raw"):
        raise UserError(f"unknown --obs {obs!r}; choose scaled or raw")
    seed_list = resolve_seeds(seeds, seed, GRIDWORLD_DEFAULT_SEEDS)
    runs.check_writable(runs_dir)
    for r in rewards:
        for s in sizes:
            for m in methods:
                cfg = gw.gridworld_config(m, budget, s, steps)
                for k in seed_list:
                    path = runs.seed_dir(runs_dir, gw.SECTION, gw.cell_name(r, s), m, k)
                    runs.run_status(path, gw.run_spec(r, s, m, k, budget, cfg, obs))
    return sizes, rewards, methods, seed_list


@app.command()
def gridworld(
    size: Annotated[list[int] | None, typer.Option(
        help="Grid side length, repeatable. [default: 50, 100 and 200]")] = None,
    reward: Annotated[str, typer.Option(help="sparse, deceptive or both.")] = "both",
    method: Annotated[list[str] | None, typer.Option(
        help="dqn, noisy-dqn, div-dqn or div-dqn-linear; repeatable. "
             "[default: dqn, noisy-dqn, div-dqn]")] = None,
    seeds: Annotated[int | None, typer.Option(
        help="Run seeds 0..N-1. [default: 5]")] = None,
    seed: Annotated[list[int] | None, typer.Option(
        help="Run this seed; repeatable (instead of --seeds).")] = None,
    budget: Annotated[str, typer.Option(help="Named budget: smoke or paper.")] = "paper",
    steps: Annotated[int | None, typer.Option(
        help="Env steps per seed; overrides the budget's.")] = None,
    runs_dir: Annotated[Path, typer.Option(help="Where run directories go.")] = Path("runs"),
    batch: Annotated[bool, typer.Option(
        help="Train the seeds of a cell together as one ensemble.")] = True,
    checkpoint_every: Annotated[int, typer.Option(
        help="Checkpoint every N env steps; a rerun resumes from the last one.")] = 10_000,
    obs: Annotated[str, typer.Option(
        help="Network input: scaled (coordinates in [-1, 1]) or raw (0..size-1; ablation).")
    ] = "scaled",
) -> None:
    """Table 1 / Fig. 2: DQN, Noisy-DQN and Div-DQN on the huge gridworld (Sec. 4.2)."""
    from divrepro import gridworld as gw
    from divrepro.paper import TABLE1
    from divrepro.presets import gridworld_steps

    if checkpoint_every < 1:
        raise UserError(f"--checkpoint-every must be at least 1, got {checkpoint_every}")
    sizes, rewards, methods, seed_list = gridworld_selection(
        size, reward, method, seeds, seed, budget, steps, runs_dir, obs)
    cells = [(r, s, m) for r in rewards for s in sizes for m in methods]

    results: list[tuple[str, int, str, list[gw.SeedOutcome]]] = []
    with make_progress() as progress:
        for r, s, m in cells:
            per_seed = steps if steps is not None else gridworld_steps(budget, s)
            task = progress.add_task(f"{r}-{s} {m}", total=per_seed * len(seed_list))
            try:
                outcomes = gw.run_cell(
                    runs_dir, r, s, m, seed_list, budget, steps, batch,
                    on_steps=lambda k, task=task: progress.advance(task, k),
                    checkpoint_every=checkpoint_every,
                    log=lambda msg: progress.console.print(f"divrepro: {msg}"),
                    obs=obs,
                )
            except KeyboardInterrupt as err:
                raise Interrupted(f"{r}-{s} {m}: {err or 'stopped'}; "
                                  "run the same command again to resume") from None
            progress.update(task, completed=per_seed * len(seed_list))
            skipped = [o.seed for o in outcomes if o.status == "skipped"]
            if skipped:
                progress.console.print(
                    f"{r}-{s} {m}: seeds {skipped} already finished in {runs_dir}, skipped")
            results.append((r, s, m, outcomes))

    table = Table(title="Average return over the last ten episodes (mean over seeds)")
    for col in ("setting", "method", "seeds", "ours", "paper"):
        table.add_column(col)
    import numpy as np

    for r, s, m, outcomes in results:
        vals = [o.last10 for o in outcomes if o.last10 is not None]
        ours = f"{np.mean(vals):.3f} ± {np.std(vals):.3f}" if vals else "-"
        paper = TABLE1.get((r, s, m))
        table.add_row(f"{r} {s}x{s}", m, str(len(vals)), ours,
                      "-" if paper is None else f"{paper:.3f}")
    Console().print(table)


@app.command()
def mujoco(
    task: Annotated[list[str] | None, typer.Option(
        help="HalfCheetah, Humanoid, Pusher, Thrower, Striker, SparseReacher or "
             "SparseHalfCheetah; repeatable. [default: SparseHalfCheetah, SparseReacher]")] = None,
    method: Annotated[list[str] | None, typer.Option(
        help="ddpg-ou, ddpg-param, ddpg-div-linear or ddpg-div-dis; repeatable. "
             "[default: all four]")] = None,
    seeds: Annotated[int | None, typer.Option(help="Run seeds 0..N-1. [default: 3]")] = None,
    seed: Annotated[list[int] | None, typer.Option(help="Explicit seed; repeatable.")] = None,
    budget: Annotated[str, typer.Option(help="Named budget: smoke or paper.")] = "paper",
    steps: Annotated[int | None, typer.Option(help="Env steps per seed (overrides).")] = None,
    runs_dir: Annotated[Path, typer.Option(help="Where run directories go.")] = Path("runs"),
    checkpoint_every: Annotated[int, typer.Option(
        help="Checkpoint every N env steps; a rerun resumes from the last one.")] = 10_000,
    device: Annotated[str, typer.Option(
        help="Where the networks run: auto (CUDA if torch sees a GPU), cpu or cuda.")] = "auto",
) -> None:
    """Fig. 5: DDPG with OU noise, parameter noise and Div-DDPG on MuJoCo tasks (Sec. 4.4)."""
    from divrepro import mujoco as mj
    from divrepro.ddpg import METHODS
    from divrepro.runs import check_writable

    tasks = task or ["SparseHalfCheetah", "SparseReacher"]
    for t in tasks:
        if t not in mj.TASKS:
            raise UserError(f"unknown --task {t!r}; choose from {', '.join(mj.TASKS)}")
    methods = method or list(METHODS)
    for m in methods:
        if m not in METHODS:
            raise UserError(f"unknown --method {m!r}; choose from {', '.join(METHODS)}")
    if budget not in ("smoke", "paper"):
        raise UserError(f"unknown --budget {budget!r}; choose smoke or paper")
    if steps is not None and steps < 1:
        raise UserError(f"--steps must be at least 1, got {steps}")
    seed_list = resolve_seeds(seeds, seed, 3)
    resolve_device(device)
    check_writable(runs_dir)
    table = Table(title="Average return over the last ten episodes")
    for col in ("task", "method", "seeds", "mean last-10 return"):
        table.add_column(col)
    with make_progress() as progress:
        for t in tasks:
            for m in methods:
                per_seed = steps if steps is not None else mj.mujoco_steps(budget, t)
                bar = progress.add_task(f"{t} {m}", total=per_seed * len(seed_list))
                try:
                    out = mj.run_cell(
                        runs_dir, t, m, seed_list, budget, steps,
                        on_steps=lambda k, bar=bar: progress.advance(bar, k),
                        checkpoint_every=checkpoint_every, device=device,
                        log=lambda msg: progress.console.print(f"divrepro: {msg}"))
                except KeyboardInterrupt as err:
                    raise Interrupted(f"{t} {m}: {err or 'stopped'}; "
                                      "run the same command again to resume") from None
                progress.update(bar, completed=per_seed * len(seed_list))
                vals = [o.last10 for o in out if o.last10 is not None]
                skipped = [o.seed for o in out if o.status == "skipped"]
                if skipped:
                    progress.console.print(f"{t} {m}: seeds {skipped} already finished, skipped")
                mean = f"{sum(vals) / len(vals):.2f}" if vals else "-"
                table.add_row(t, m, str(len(vals)), mean)
    Console().print(table)


@app.command()
def report(
    runs_dir: Annotated[list[Path] | None, typer.Option(
        help="Runs directory to read; repeatable (the runs of all are combined). "
             "[default: runs]")] = None,
    out: Annotated[Path, typer.Option(help="Report directory to write.")] = Path("report"),
    pages: Annotated[bool, typer.Option(
        help="Also write index.html and README.md (--no-pages: only tables/ and figures/).")
    ] = True,
) -> None:
    """Render Table 1, Fig. 2 heatmaps and learning curves from the runs found."""
    from divrepro.report.build import build_report

    written = build_report(runs_dir or [Path("runs")], out, pages)
    where = f" (open {out / 'index.html'})" if pages else ""
    console.print(f"wrote {len(written)} files to {out}/{where}")


@app.command()
def export(
    runs_dir: Annotated[Path, typer.Option(help="Runs directory to read.")] = Path("runs"),
    out: Annotated[Path, typer.Option(help="Where the compact copy goes.")] = Path("results"),
) -> None:
    """Copy finished runs in compact form (gzipped CSV, compressed visits) for committing."""
    from divrepro.report.export import export_runs

    n = export_runs(runs_dir, out)
    console.print(f"exported {n} runs to {out}/")


@app.command()
def atari(
    game: Annotated[list[str] | None, typer.Option(
        help="Freeway, Venture, MontezumaRevenge, Alien, Qbert, Frostbite, Enduro or BankHeist; "
             "repeatable. [default: Freeway]")] = None,
    method: Annotated[list[str] | None, typer.Option(
        help="dqn, noisy-dqn, curiosity-dqn, div-dqn-linear, div-dqn-dis, a2c, noisy-a2c, "
             "curiosity-a2c, div-a2c-pro or div-a2c-rea; repeatable. [default: div-dqn-dis]")
    ] = None,
    seeds: Annotated[int | None, typer.Option(help="Run seeds 0..N-1. [default: 3]")] = None,
    seed: Annotated[list[int] | None, typer.Option(help="Explicit seed; repeatable.")] = None,
    budget: Annotated[str, typer.Option(
        help="Named budget: smoke (500 agent steps) or paper (10M agent steps = 40M frames)."
    )] = "paper",
    steps: Annotated[int | None, typer.Option(help="Agent steps per seed (overrides).")] = None,
    device: Annotated[str, typer.Option(
        help="Where the networks run: auto (CUDA if torch sees a GPU), cpu or cuda.")] = "auto",
    replay_size: Annotated[int | None, typer.Option(
        help="DQN replay capacity in transitions (1M = about 7.1 GB). [default: 1,000,000]")
    ] = None,
    runs_dir: Annotated[Path, typer.Option(help="Where run directories go.")] = Path("runs"),
    checkpoint_every: Annotated[int, typer.Option(
        help="Checkpoint every N agent steps; a rerun resumes from the last one.")] = 250_000,
) -> None:
    """Figs. 3 and 4: the DQN and A2C families on the Atari games (Sec. 4.3)."""
    from divrepro.atari import run as ar
    from divrepro.atari.envs import GAMES
    from divrepro.runs import check_writable

    games = game or ["Freeway"]
    for g in games:
        if g not in GAMES:
            raise UserError(f"unknown --game {g!r}; choose from {', '.join(GAMES)}")
    methods = method or ["div-dqn-dis"]
    for m in methods:
        if m not in ar.METHODS:
            raise UserError(f"unknown --method {m!r}; choose from {', '.join(ar.METHODS)}")
    if budget not in ("smoke", "paper"):
        raise UserError(f"unknown --budget {budget!r}; choose smoke or paper")
    if steps is not None and steps < 1:
        raise UserError(f"--steps must be at least 1, got {steps}")
    if replay_size is not None and replay_size < 1_000:
        raise UserError(f"--replay-size must be at least 1000, got {replay_size}")
    if checkpoint_every < 1:
        raise UserError(f"--checkpoint-every must be at least 1, got {checkpoint_every}")
    seed_list = resolve_seeds(seeds, seed, 3)
    resolve_device(device)
    check_writable(runs_dir)
    table = Table(title="Average (unclipped) return over the last ten training episodes")
    for col in ("game", "method", "seeds", "mean last-10 return"):
        table.add_column(col)
    with make_progress() as progress:
        for g in games:
            for m in methods:
                per_seed = steps if steps is not None else ar.atari_steps(budget)
                bar = progress.add_task(f"{g} {m}", total=per_seed * len(seed_list))
                try:
                    out = ar.run_cell(
                        runs_dir, g, m, seed_list, budget, steps,
                        on_steps=lambda k, bar=bar: progress.advance(bar, k),
                        checkpoint_every=checkpoint_every, device=device,
                        replay_size=replay_size,
                        log=lambda msg: progress.console.print(f"divrepro: {msg}"))
                except KeyboardInterrupt as err:
                    raise Interrupted(f"{g} {m}: {err or 'stopped'}; "
                                      "run the same command again to resume") from None
                progress.update(bar, completed=per_seed * len(seed_list))
                vals = [o.last10 for o in out if o.last10 is not None]
                skipped = [o.seed for o in out if o.status == "skipped"]
                if skipped:
                    progress.console.print(f"{g} {m}: seeds {skipped} already finished, skipped")
                mean = f"{sum(vals) / len(vals):.1f}" if vals else "- (no episode ended)"
                table.add_row(g, m, str(len(out)), mean)
    Console().print(table)


bench_app = typer.Typer(help="Throughput benchmarks (env steps per second).",
                        no_args_is_help=True)
app.add_typer(bench_app, name="bench")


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
    from divrepro.bench import run_gridworld_bench
    from divrepro.dqn import METHODS
    from divrepro.presets import GRIDWORLD_METHODS

    methods = method or list(GRIDWORLD_METHODS)
    for m in methods:
        if m not in METHODS:
            raise UserError(f"unknown --method {m!r}; choose from {', '.join(METHODS)}")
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
    from divrepro.bench_mujoco import run_mujoco_bench
    from divrepro.ddpg import METHODS

    methods = method or list(METHODS)
    for m in methods:
        if m not in METHODS:
            raise UserError(f"unknown --method {m!r}; choose from {', '.join(METHODS)}")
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
    from divrepro.atari.run import METHODS
    from divrepro.bench_atari import run_atari_bench

    methods = method or ["dqn", "div-dqn-dis", "a2c", "div-a2c-pro"]
    for m in methods:
        if m not in METHODS:
            raise UserError(f"unknown --method {m!r}; choose from {', '.join(METHODS)}")
    if steps < 80 or warmup < 64 or threads < 1:
        raise UserError("--steps must be >= 80, --warmup >= 64, --threads >= 1")
    dev = str(resolve_device(device))
    with console.status("timing (this trains for real)..."):
        rows, machine = run_atari_bench(methods, steps, warmup, sb3, dev, threads)
    print_bench("Atari training throughput (agent steps/s)", rows, machine)


sweep_app = typer.Typer(help="Run a whole section's grid: resumable, locked, parallel.",
                        no_args_is_help=True)
app.add_typer(sweep_app, name="sweep")


@sweep_app.command("gridworld")
def sweep_gridworld(
    size: Annotated[list[int] | None, typer.Option(
        help="Grid side length, repeatable. [default: 50, 100 and 200]")] = None,
    reward: Annotated[str, typer.Option(help="sparse, deceptive or both.")] = "both",
    method: Annotated[list[str] | None, typer.Option(
        help="Repeatable. [default: dqn, noisy-dqn, div-dqn]")] = None,
    seeds: Annotated[int | None, typer.Option(help="Run seeds 0..N-1. [default: 5]")] = None,
    seed: Annotated[list[int] | None, typer.Option(help="Explicit seed; repeatable.")] = None,
    budget: Annotated[str, typer.Option(help="Named budget: smoke or paper.")] = "paper",
    steps: Annotated[int | None, typer.Option(help="Env steps per seed (overrides).")] = None,
    runs_dir: Annotated[Path, typer.Option(help="Shared runs directory.")] = Path("runs"),
    workers: Annotated[int, typer.Option(help="Cells trained at once.")] = 2,
    launcher: Annotated[str, typer.Option(help="local (process pool) or ray.")] = "local",
    address: Annotated[str | None, typer.Option(
        help="Ray cluster address (ray launcher); default: start a local cluster.")] = None,
    cpus_per_task: Annotated[float, typer.Option(help="Ray CPUs per cell.")] = 1.0,
    gpus_per_task: Annotated[float, typer.Option(help="Ray GPUs per cell.")] = 0.0,
    checkpoint_every: Annotated[int, typer.Option(
        help="Checkpoint every N env steps.")] = 10_000,
) -> None:
    """Every cell of Table 1: finished runs skipped, partial ones resumed, in parallel."""
    from divrepro.sweep import gridworld_tasks

    check_sweep_args(launcher, workers, checkpoint_every)
    sizes, rewards, methods, seed_list = gridworld_selection(
        size, reward, method, seeds, seed, budget, steps, runs_dir)
    tasks = gridworld_tasks(sizes, rewards, methods, seed_list, budget, steps,
                            runs_dir.resolve(), checkpoint_every)

    run_sweep("gridworld", tasks, launcher, address, workers, cpus_per_task, gpus_per_task)


@sweep_app.command("mujoco")
def sweep_mujoco(
    task: Annotated[list[str] | None, typer.Option(
        help="Repeatable. [default: SparseHalfCheetah, SparseReacher]")] = None,
    method: Annotated[list[str] | None, typer.Option(
        help="Repeatable. [default: all four DDPG methods]")] = None,
    seeds: Annotated[int | None, typer.Option(help="Run seeds 0..N-1. [default: 3]")] = None,
    seed: Annotated[list[int] | None, typer.Option(help="Explicit seed; repeatable.")] = None,
    budget: Annotated[str, typer.Option(help="Named budget: smoke or paper.")] = "paper",
    steps: Annotated[int | None, typer.Option(help="Env steps per seed (overrides).")] = None,
    runs_dir: Annotated[Path, typer.Option(help="Shared runs directory.")] = Path("runs"),
    workers: Annotated[int, typer.Option(help="Cells trained at once.")] = 2,
    launcher: Annotated[str, typer.Option(help="local (process pool) or ray.")] = "local",
    address: Annotated[str | None, typer.Option(
        help="Ray cluster address (ray launcher); default: start a local cluster.")] = None,
    cpus_per_task: Annotated[float, typer.Option(help="Ray CPUs per cell.")] = 1.0,
    gpus_per_task: Annotated[float, typer.Option(help="Ray GPUs per cell.")] = 0.0,
    checkpoint_every: Annotated[int, typer.Option(
        help="Checkpoint every N env steps.")] = 10_000,
    device: Annotated[str, typer.Option(
        help="Networks on: cpu, cuda or auto (CUDA if torch sees a GPU).")] = "cpu",
) -> None:
    """Every (task, method) cell of Fig. 5 that exists: skipped, resumed or trained."""
    from divrepro import mujoco as mj
    from divrepro.ddpg import METHODS
    from divrepro.runs import check_writable
    from divrepro.sweep import mujoco_tasks

    tasks = task or ["SparseHalfCheetah", "SparseReacher"]
    for t in tasks:
        if t not in mj.TASKS:
            raise UserError(f"unknown --task {t!r}; choose from {', '.join(mj.TASKS)}")
    methods = method or list(METHODS)
    for m in methods:
        if m not in METHODS:
            raise UserError(f"unknown --method {m!r}; choose from {', '.join(METHODS)}")
    if budget not in ("smoke", "paper"):
        raise UserError(f"unknown --budget {budget!r}; choose smoke or paper")
    check_sweep_args(launcher, workers, checkpoint_every)
    if steps is not None and steps < 1:
        raise UserError(f"--steps must be at least 1, got {steps}")
    seed_list = resolve_seeds(seeds, seed, 3)
    resolve_device(device)
    check_writable(runs_dir)
    run_sweep("mujoco", mujoco_tasks(tasks, methods, seed_list, budget, steps,
                                     runs_dir.resolve(), checkpoint_every, device),
              launcher, address, workers, cpus_per_task, gpus_per_task)


def check_sweep_args(launcher: str, workers: int, checkpoint_every: int) -> None:
    if launcher not in ("local", "ray"):
        raise UserError(f"unknown --launcher {launcher!r}; choose local or ray")
    if workers < 1 or checkpoint_every < 1:
        raise UserError("--workers and --checkpoint-every must be at least 1")


def run_sweep(section: str, tasks: list, launcher: str, address: str | None, workers: int,
              cpus_per_task: float, gpus_per_task: float) -> None:
    """One overall progress bar over every cell's env steps; a line per finished cell."""
    from divrepro.sweep import run_local, run_ray

    per_task = {t.name: 0 for t in tasks}
    totals = {t.name: t.total_steps() for t in tasks}
    with make_progress() as progress:
        bar = progress.add_task(f"sweep {section} ({len(tasks)} cells)", total=sum(totals.values()))

        def report(kind: str, payload: object) -> None:
            if kind == "steps":
                name, k = payload  # type: ignore[misc]
                per_task[name] += k
            elif kind == "done":
                task = payload["task"]  # type: ignore[index]
                name = f"{task['cell']} {task['method']}"
                statuses = sorted({s for _, s, _ in payload["outcomes"]})  # type: ignore[index]
                if "busy" not in statuses:
                    per_task[name] = totals[name]
                progress.console.print(f"{name}: {', '.join(statuses)}")
            elif kind == "busy":
                progress.console.print(f"waiting for cells another process holds: {payload}")
            progress.update(bar, completed=sum(per_task.values()))

        if launcher == "local":
            results = run_local(tasks, workers, report)
        else:
            results = run_ray(tasks, address, workers, cpus_per_task, gpus_per_task, report)
    trained = sum(s == "trained" for r in results for _, s, _ in r["outcomes"])
    skipped = sum(s == "skipped" for r in results for _, s, _ in r["outcomes"])
    console.print(f"sweep finished: {trained} runs trained, {skipped} already finished")


def main() -> None:
    """Entry point: every user error is one line on stderr and a non-zero exit."""
    try:
        code = app(standalone_mode=False)
    except Interrupted as err:
        print(f"divrepro: interrupted: {err}", file=sys.stderr)
        sys.exit(130)
    except UserError as err:
        print(f"divrepro: error: {err}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt as err:
        detail = f" ({err})" if str(err) else ""
        print(f"divrepro: interrupted{detail}; run the same command again to resume",
              file=sys.stderr)
        sys.exit(130)
    except Exception as err:
        # Typer may vendor its own click, so recognise click's errors by shape, not class.
        if type(err).__name__ == "Abort":
            print("divrepro: interrupted", file=sys.stderr)
            sys.exit(130)
        if hasattr(err, "format_message") and hasattr(err, "exit_code"):
            message = " ".join(err.format_message().split())
            print(f"divrepro: error: {message}", file=sys.stderr)
            sys.exit(err.exit_code or 2)
        raise
    sys.exit(code if isinstance(code, int) else 0)


if __name__ == "__main__":
    main()
