"""``divrepro tune``: a grid of settings on tuning seeds, as hyperparameter-batched ensembles."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.table import Table

from divrepro.cli.common import (
    check_checkpoint_every,
    console,
    gridworld_selection,
    make_progress,
    named_selection,
)
from divrepro.cli.options import (
    GRID_CELLS,
    MUJOCO_METHODS,
    MUJOCO_OPTIONS,
    MUJOCO_TASKS,
    named_cells,
    run_options,
)
from divrepro.core.errors import UserError

tune_app = typer.Typer(help="Tune a method's settings on tuning seeds (1000 and up).",
                       no_args_is_help=True, rich_markup_mode=None)

Grid = Annotated[list[str] | None, typer.Option(
    help="knob=v1,v2,...; repeatable, the grid is their product. Knobs are the configs' field "
         "names: lr, eps_start, eps_final, exploration_fraction, noisy_sigma0 (DQN family); "
         "actor_lr, critic_lr, ou_sigma, param_delta (DDPG family); rule (distance, linear, "
         "fixed), alpha_init, alpha_min, alpha_max, delta, clip_c, decay_fraction (the "
         "diversity term). Aliases: eps_fraction, sigma0, alpha0, c.")]
Setting = Annotated[list[str] | None, typer.Option(
    help="knob=v,knob=v,...: one setting, one value per knob; repeatable. Settings are "
         "alternatives (a fixed alpha beside Eq. 8's delta), each crossed with the --grid "
         "product.")]
RUNS_HELP = "Where run directories go (under tune/)."


def _tuning_selection(run: SimpleNamespace) -> SimpleNamespace:
    """``run`` with the tuning seeds (``--seeds N``: 1000 .. 1000 + N - 1) and the tune/ dir."""
    from divrepro.tuning import TUNING_SEED_START

    check_checkpoint_every(run.checkpoint_every)
    seed = run.seed
    if run.seed is None:
        n = 3 if run.seeds is None else run.seeds
        if n < 1:
            raise UserError(f"--seeds must be at least 1, got {n}")
        seed = list(range(TUNING_SEED_START, TUNING_SEED_START + n))
    return SimpleNamespace(**{**vars(run), "seeds": None, "seed": seed,
                              "runs_dir": run.runs_dir / "tune"})


@tune_app.command("gridworld")
@run_options(3, 10_000, runs_help=RUNS_HELP)
@GRID_CELLS
def tune_gridworld(cells: SimpleNamespace, run: SimpleNamespace, grid: Grid = None,
                   setting: Setting = None) -> None:
    """Every setting of a grid x tuning seeds per gridworld cell, with sensitivity tables.

    Runs go under <runs-dir>/tune/gridworld/<cell>/<method>/<setting>/, beside a sensitivity
    table and figure per method."""
    from divrepro.sections.gridworld import SECTION

    knobs = _points(grid, setting)
    if cells.preset == "latest":  # tuning starts from round 1's presets (every run so far)
        cells = SimpleNamespace(**{**vars(cells), "preset": "round1"})
    names, methods, seeds, opts = gridworld_selection(cells, _tuning_selection(run),
                                                      check=_grid_check(SECTION, knobs))
    _tune(SECTION, names, methods, seeds, run, knobs, opts, "cpu", "last-10 success")


@tune_app.command("mujoco")
@run_options(3, 10_000, runs_help=RUNS_HELP)
@named_cells("--task", MUJOCO_TASKS, MUJOCO_METHODS, device="cpu")
@MUJOCO_OPTIONS
def tune_mujoco(cells: SimpleNamespace, run: SimpleNamespace, section: SimpleNamespace,
                grid: Grid = None, setting: Setting = None) -> None:
    """Every setting of a grid x tuning seeds per MuJoCo task, with sensitivity tables.

    Members differing only in the diversity settings, OU sigma or param_delta train as one
    ensemble; sensitivity tables and figures under <runs-dir>/tune/mujoco/<task>/<method>/."""
    from divrepro.sections.mujoco import SECTION, MujocoOptions

    knobs = _points(grid, setting)
    opts = MujocoOptions(**vars(section))
    pairs, seeds = named_selection("mujoco", "--task", cells, _tuning_selection(run), opts,
                                   check=_grid_check(SECTION, knobs))
    names = list(dict.fromkeys(c for c, _ in pairs))
    methods = list(dict.fromkeys(m for _, m in pairs))
    _tune(SECTION, names, methods, seeds, run, knobs, opts, cells.device,
          "last-10 success (last-10 return on a dense task)")


def _points(grid: list[str] | None, setting: list[str] | None) -> list[dict[str, Any]]:
    """The grid points of ``--grid`` (a product) crossed with ``--setting`` (alternatives)."""
    from divrepro.core.knobs import grid_points, parse_grid, parse_settings

    return grid_points(parse_grid(grid or []), parse_settings(setting or []))


def _grid_check(section: Any, points: list[dict[str, Any]]) -> Any:
    """Apply every grid point to every cell's config, so that a value its config refuses is
    one line before any run directory exists."""
    from divrepro.core.knobs import apply_point

    def check(pairs: list[tuple[str, str]], opts: Any) -> None:
        for cell, method in pairs:
            base = section.config(cell, method, 1, opts)
            for point in points:
                apply_point(base, point)

    return check


def _tune(section: Any, names: list[str], methods: list[str], seeds: list[int],
          run: SimpleNamespace, points: list[dict[str, Any]], opts: Any, device: str,
          score: str) -> None:
    """Train and summarise every (cell, method) grid of a ``divrepro tune`` command:
    ``opts`` the section's options, ``device`` where the members train."""
    from divrepro.core.knobs import KNOBS
    from divrepro.report.sensitivity import (
        choose_setting,
        sensitivity_frame,
        tuned_members,
        write_sensitivity,
    )
    from divrepro.tuning import tune_cell

    n_points = len(points)
    knobs = list(dict.fromkeys(k for p in points for k in p))
    table = Table(title=f"Tuning: mean {score} over seeds {seeds[0]}-{seeds[-1]}")
    for col in ("cell", "method", *knobs, "seeds", "score", "active share"):
        table.add_column(col)
    with make_progress() as progress:
        for cell in names:
            for method in methods:
                total = section.resolve_steps(run.budget, cell, run.steps) * n_points * len(seeds)
                bar = progress.add_task(f"tune {cell} {method}", total=total)
                members = tune_cell(section, run.runs_dir, cell, method, points, seeds,
                                    run.budget, run.steps, options=opts, device=device,
                                    checkpoint_every=run.checkpoint_every,
                                    on_steps=lambda k, bar=bar: progress.advance(bar, k),
                                    log=lambda m: progress.console.print(f"divrepro: {m}"))
                progress.update(bar, completed=total)
                out = members[0][2].parent.parent
                df = sensitivity_frame(tuned_members(out))
                all_knobs = [k for k in df.columns if k in KNOBS]
                write_sensitivity(df, all_knobs, out, f"{cell} {method}")
                chosen, active = choose_setting(df, section.config(
                    cell, method, 1, opts).diversity is not None)
                progress.console.print(f"{cell} {method}: the protocol's choice so far is "
                                       f"{chosen}{'' if active else ' (inactive)'}")
                for _, row in df.iterrows():
                    table.add_row(cell, method, *[str(row.get(k, "")) for k in knobs],
                                  str(row["seeds"]), _fmt(row["score_mean"]),
                                  _fmt(row["active_share"]))
    Console().print(table)
    console.print(f"sensitivity tables: {run.runs_dir / 'tune' / section.name}/<cell>/<method>/")


def _fmt(x: object) -> str:
    return "-" if x is None or x != x else f"{float(x):.2f}"  # type: ignore[arg-type]


@tune_app.command("choose")
def tune_choose(
    runs_dir: Annotated[Path, typer.Option(help="The runs directory given to divrepro tune.")]
    = Path("runs"),
    method: Annotated[list[str] | None, typer.Option(
        help="Methods to choose for; repeatable. [default: every tuned method]")] = None,
    section: Annotated[str, typer.Option(
        help="gridworld (Table 1 round 2's rule) or mujoco (MuJoCo round 2's: the same, "
             "unflagged active settings first for Div-DDPG).")] = "gridworld",
) -> None:
    """One preset per method by round 2's rule, over every tuned cell at once.

    Per method: the setting with the best mean last-ten success over all its tuning runs
    (active settings only for a diversity method; for Div-DDPG unflagged ones first), ties to
    more runs finding the goal, then sooner (REPRODUCE.md, "Table 1, round 2" and "MuJoCo,
    round 2"). Writes pooled_<method>.csv and pooled.md beside the cells, under
    <runs-dir>/tune/<section>/."""
    from divrepro.report.pooled_tuning import choose_pooled, pooled_frame, pooled_markdown
    from divrepro.runs import atomic_write_text

    if section not in ("gridworld", "mujoco"):
        raise UserError(f"unknown --section {section!r}; choose gridworld or mujoco")
    root = runs_dir / "tune" / section
    found = sorted({p.name for p in root.glob("*/*") if p.is_dir()}) if root.is_dir() else []
    methods = method or found
    if not methods or any(m not in found for m in methods):
        missing = ", ".join(sorted(set(methods) - set(found))) or "any method"
        raise UserError(f"no tuning runs of {missing} under {root}")
    parts = []
    for m in methods:
        df = pooled_frame(sorted(root.glob(f"*/{m}")), flags=section == "mujoco")
        chosen, active = choose_pooled(df, diversity="div-" in m)
        df.to_csv(root / f"pooled_{m}.csv", index=False)
        parts.append(pooled_markdown(df, m, chosen))
        console.print(f"{m}: {chosen}{'' if active else ' (inactive)'}", markup=False)
    atomic_write_text(root / "pooled.md", "\n".join(parts))
    console.print(f"tables: {root / 'pooled.md'}", markup=False)
