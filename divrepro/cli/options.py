"""Option groups several commands share, declared once.

A group is a list of Typer options. Decorating a command with a group appends those options to
the command's signature (so ``--help`` lists them as if written out), and the command receives
them as one namespace keyword named after the group: ``run.seeds``, ``launch.workers``.
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Annotated, Any

import typer


def directory(value: str | Path) -> Path:
    """A path option's parser: an empty string names no directory (Path("") would be ".")."""
    if not str(value).strip():
        raise typer.BadParameter("an empty path names no directory; give one (. for here)")
    return Path(value)


def existing_file(value: str | Path) -> Path:
    """A file option's parser: the path must name a file that exists."""
    if not str(value).strip():
        raise typer.BadParameter("an empty path names no file; give one")
    if not Path(value).is_file():
        raise typer.BadParameter(f"{value} is not a file")
    return Path(value)


Device = Annotated[str, typer.Option(
    help="Where the networks run: auto (CUDA if torch sees a GPU), cpu or cuda.")]


@dataclass(frozen=True)
class OptionGroup:
    """``options``: (parameter name, ``Annotated[type, typer.Option(...)]``, default) triples."""

    name: str
    options: tuple[tuple[str, Any, Any], ...]

    def __call__(self, func: Callable[..., Any]) -> Callable[..., Any]:
        sig = inspect.signature(func, eval_str=True)
        own = [p for p in sig.parameters.values() if p.name != self.name]
        extra = [inspect.Parameter(n, inspect.Parameter.KEYWORD_ONLY, annotation=t, default=d)
                 for n, t, d in self.options]
        # Typer wants the command's own options before keyword-only ones; keep them in order.
        own = [p.replace(kind=inspect.Parameter.KEYWORD_ONLY) for p in own]

        @functools.wraps(func)
        def command(**kwargs: Any) -> Any:
            group = SimpleNamespace(**{n: kwargs.pop(n) for n, _, _ in self.options})
            return func(**kwargs, **{self.name: group})

        command.__signature__ = sig.replace(parameters=own + extra)  # type: ignore[attr-defined]
        command.__annotations__ = {p.name: p.annotation for p in own + extra}
        return command


def run_options(default_seeds: int, checkpoint_every: int, unit: str = "env",
                runs_help: str = "Where run directories go.") -> OptionGroup:
    """Which seeds, how long, where, how often to checkpoint: every training command's options."""
    return OptionGroup("run", (
        ("seeds", Annotated[int | None, typer.Option(
            help=f"Run seeds 0..N-1. [default: {default_seeds}]")], None),
        ("seed", Annotated[list[int] | None, typer.Option(
            help="Run this seed (0 to 1,000,000,000); repeatable (instead of --seeds).")],
         None),
        ("budget", Annotated[str, typer.Option(help="Named budget: smoke or paper.")], "paper"),
        ("steps", Annotated[int | None, typer.Option(
            help=f"{unit.capitalize()} steps per seed; overrides the budget's.")], None),
        ("runs_dir", Annotated[Path, typer.Option(help=runs_help, parser=directory)],
         Path("runs")),
        ("checkpoint_every", Annotated[int, typer.Option(
            help=f"Checkpoint every N {unit} steps; a rerun resumes from the last one.")],
         checkpoint_every),
    ))


LAUNCH = OptionGroup("launch", (
    ("workers", Annotated[int, typer.Option(help="Cells trained at once.")], 2),
    ("launcher", Annotated[str, typer.Option(help="local (process pool) or ray.")], "local"),
    ("address", Annotated[str | None, typer.Option(
        help="Ray cluster address (ray launcher); default: start a local cluster.")], None),
    ("cpus_per_task", Annotated[float, typer.Option(help="Ray CPUs per cell.")], 1.0),
    ("gpus_per_task", Annotated[float, typer.Option(help="Ray GPUs per cell.")], 0.0),
))

GRID_CELLS = OptionGroup("cells", (
    ("size", Annotated[list[int] | None, typer.Option(
        help="Grid side length, repeatable. [default: 50, 100 and 200]")], None),
    ("reward", Annotated[str, typer.Option(help="sparse, deceptive or both.")], "both"),
    ("method", Annotated[list[str] | None, typer.Option(
        help="dqn, noisy-dqn, div-dqn or div-dqn-linear; repeatable. "
             "[default: dqn, noisy-dqn, div-dqn]")], None),
    ("obs", Annotated[str, typer.Option(
        help="Network input: scaled (coordinates in [-1, 1]) or raw (0..size-1; ablation).")],
     "scaled"),
    ("timeouts", Annotated[str, typer.Option(
        help="What a time-out is to the learner: bootstrap (the episode is cut, its last "
             "target bootstraps) or terminal (a terminal state, no bootstrap: how OpenAI "
             "Baselines' DQN of 2018 stored it, the paper's baseline conditions). Recorded "
             "in config.json.")], "bootstrap"),
    ("preset", Annotated[str, typer.Option(
        help="Whose tuned settings: round2 (Table 1 round 2's, tuned on the sparse cells of "
             "every size; the scaled reading), round1 (tuned at 50x50, 2026-12-14), or latest "
             "(round 2's where it has tuned the reading and time-outs, else round 1's).")],
     "latest"),
))


def named_cells(flag: str, names_help: str, methods_help: str, device: str) -> OptionGroup:
    """The cells of a section whose cells are names (``--task`` for MuJoCo, ``--game`` Atari)."""
    return OptionGroup("cells", (
        ("names", Annotated[list[str] | None, typer.Option(flag, help=names_help)], None),
        ("method", Annotated[list[str] | None, typer.Option(help=methods_help)], None),
        ("device", Device, device),
    ))


MUJOCO_TASKS = ("HalfCheetah, Humanoid, Pusher, Thrower, Striker, SparseReacher or "
                "SparseHalfCheetah; repeatable. [default: SparseHalfCheetah, SparseReacher]")
NETWORK_HELP = ("The DDPG network and schedule of every method: baselines (OpenAI Baselines' DDPG "
                "of 2018: layer norm, observation normalisation, critic L2 1e-2, 50 updates "
                "per 100 env steps) or round1 (as the first reproductions ran: layer norm for "
                "parameter noise only, one update per step). Recorded in config.json.")
ACTIONS_HELP = ("The learner's action space: unit (Baselines': actor, noise, replay, critic and "
                "Eq. 6's D in [-1, 1], the env gets the action times its bound) or env (the "
                "env's own units, round 1's and round 2's first Pusher and Thrower cells). "
                "[default: the network's: unit for baselines, env for round1]")
# one declaration of the MuJoCo section's options for every command that builds its cells
# (train, sweep, tune): the command receives them as ``section`` and passes them on as
# ``MujocoOptions(**vars(section))``
MUJOCO_OPTIONS = OptionGroup("section", (
    ("network", Annotated[str, typer.Option(help=NETWORK_HELP)], "baselines"),
    ("actions", Annotated[str | None, typer.Option(help=ACTIONS_HELP, show_default=False)],
     None),
))
MUJOCO_METHODS = ("ddpg-ou, ddpg-param, ddpg-div-linear or ddpg-div-dis; repeatable. "
                  "[default: all four]")
ATARI_GAMES = ("Freeway, Venture, MontezumaRevenge, Alien, Qbert, Frostbite, Enduro or "
               "BankHeist; repeatable. [default: Freeway]")
ATARI_METHODS = ("dqn, noisy-dqn, curiosity-dqn, div-dqn-linear, div-dqn-dis, a2c, noisy-a2c, "
                 "curiosity-a2c, div-a2c-pro or div-a2c-rea; repeatable. [default: div-dqn-dis]")


def bench_options(steps: int, warmup: int, peer: str, methods: str,
                  seed_counts: str | None = None) -> OptionGroup:
    """Which methods (and how many seeds batched), how long each measurement runs, and whether
    SB3 is timed beside them."""
    counts = () if seed_counts is None else (("seeds", Annotated[list[int] | None, typer.Option(
        help=f"Seed counts to batch; repeatable. [default: {seed_counts}]")], None),)
    return OptionGroup("timing", (
        ("method", Annotated[list[str] | None, typer.Option(
            help=f"Methods to time; repeatable. [default: {methods}]")], None),
        *counts,
        ("steps", Annotated[int, typer.Option(help="Timed steps per measurement.")], steps),
        ("warmup", Annotated[int, typer.Option(
            help="Untimed steps before learning starts.")], warmup),
        ("sb3", Annotated[bool, typer.Option(
            help=f"Also time Stable-Baselines3's {peer} (needs the 'bench' extra).")], True),
        ("threads", Annotated[list[int] | None, typer.Option(
            help="torch intra-op threads; repeatable. [default: 1]")], None),
        ("json", Annotated[bool, typer.Option(
            "--json", help="Print one JSON object per row (every column) instead of the table.")],
         False),
    ))
