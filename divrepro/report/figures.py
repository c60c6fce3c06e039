"""Fig. 2-style state-visitation heatmaps and median/IQR learning curves."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from divrepro.envs.gridworld import deceptive_bounds  # noqa: E402
from divrepro.paper import METHOD_LABELS  # noqa: E402
from divrepro.report.load import Run, condition_label  # noqa: E402
from divrepro.stats import curve_on_grid, median_iqr, running_last_k_mean  # noqa: E402

COLORS = {"dqn": "tab:blue", "noisy-dqn": "tab:orange", "div-dqn": "tab:green",
          "div-dqn-linear": "tab:olive"}


def _gridworld_groups(runs: list[Run]) -> dict[tuple[str, int], dict[str, list[Run]]]:
    groups: dict[tuple[str, int], dict[str, list[Run]]] = {}
    for run in runs:
        if run.section == "gridworld":
            key = (run.spec["env"]["reward"], int(run.spec["env"]["size"]))
            groups.setdefault(key, {}).setdefault(run.method, []).append(run)
    return groups


def _method_order(methods: list[str]) -> list[str]:
    known = [m for m in COLORS if m in methods]
    return known + sorted(set(methods) - set(known))


def heatmaps(runs: list[Run], out_dir: Path, suffix: str = "") -> list[Path]:
    """One figure per (reward, size): methods side by side, a log colour scale shared in it.
    ``suffix`` tells apart the input readings' figures (``_raw``)."""
    written = []
    for (reward, size), by_method in sorted(_gridworld_groups(runs).items()):
        methods = _method_order(list(by_method))
        counts = {m: sum(r.visits() for r in by_method[m]) for m in methods}
        vmax = max(float(c.max()) for c in counts.values())
        norm = LogNorm(vmin=1, vmax=max(vmax, 10))
        fig, axes = plt.subplots(1, len(methods), figsize=(4 * len(methods) + 1, 4.2),
                                 squeeze=False)
        for ax, m in zip(axes[0], methods):
            c = np.ma.masked_equal(counts[m], 0)
            im = ax.imshow(c, norm=norm, cmap="viridis", interpolation="nearest")
            covered = (counts[m] > 0).mean()
            ax.set_title(f"{METHOD_LABELS.get(m, m)} ({len(by_method[m])} seeds)\n"
                         f"{covered:.0%} of cells visited", fontsize=10)
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_facecolor("black")
            if reward == "deceptive":
                lo, hi = deceptive_bounds(size)
                ax.add_patch(Rectangle((lo - 0.5, lo - 0.5), hi - lo, hi - lo, fill=False,
                                       edgecolor="orange", linestyle="--", linewidth=1))
            ax.plot([0], [0], "s", color="white", markersize=4)
            ax.plot([size - 1], [size - 1], "*", color="red", markersize=8)
        fig.colorbar(im, ax=axes[0].tolist(), shrink=0.85, label="visits (summed over seeds)")
        fig.suptitle(f"State visitation, {reward} {size}x{size}{_reading(suffix)} (start: white "
                     "square, goal: red star, deceptive area dashed, never visited: black)",
                     fontsize=10)
        path = out_dir / f"heatmap_{reward}_{size}{suffix}.png"
        fig.savefig(path, dpi=110, bbox_inches="tight")
        plt.close(fig)
        written.append(path)
    return written


def _reading(suffix: str) -> str:
    return f", {condition_label(suffix.lstrip('_'))}" if suffix else ""


def learning_curves(runs: list[Run], out_dir: Path, points: int = 100, suffix: str = ""
                    ) -> list[Path]:
    """Median and IQR over seeds of the last-ten-episode average return, one panel per cell."""
    groups = _gridworld_groups(runs)
    if not groups:
        return []
    rewards = sorted({k[0] for k in groups})
    sizes = sorted({k[1] for k in groups})
    fig, axes = plt.subplots(len(rewards), len(sizes), figsize=(4.5 * len(sizes),
                             3.4 * len(rewards)), squeeze=False)
    for i, reward in enumerate(rewards):
        for j, size in enumerate(sizes):
            ax = axes[i][j]
            by_method = groups.get((reward, size), {})
            for m in _method_order(list(by_method)):
                seeds = by_method[m]
                total = max(int(r.result.get("steps", r.progress["step"].max())) for r in seeds)
                grid = np.linspace(0, total, points)
                curves = np.stack([
                    curve_on_grid(r.progress["step"].to_numpy(),
                                  running_last_k_mean(r.progress["return"].to_numpy()), grid)
                    for r in seeds])
                med, lo, hi = median_iqr(curves)
                color = COLORS.get(m)
                ax.plot(grid, med, color=color, label=f"{METHOD_LABELS.get(m, m)} "
                        f"(n={len(seeds)})")
                ax.fill_between(grid, lo, hi, color=color, alpha=0.2)
            ax.set_title(f"{reward} {size}x{size}", fontsize=10)
            ax.set_xlabel("env steps")
            ax.set_ylabel("last-10-episode return")
            ax.set_ylim(-0.05, 1.05)
            if by_method:
                ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(f"Gridworld{_reading(suffix)}: median and IQR over seeds\nof the "
                 "last-10-episode return", fontsize=10)
    fig.tight_layout()
    path = out_dir / f"gridworld_curves{suffix}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [path]


def diversity_evidence(runs: list[Run], out_dir: Path, points: int = 50, suffix: str = ""
                       ) -> list[Path]:
    """What the diversity term did, per cell: the median over seeds of its gradient share and of
    the share of updates with alpha at its floor, against env steps; the dotted line ends the
    exploration phase of activity.py."""
    from divrepro.activity import GRAD_SHARE_MIN, PHASE

    groups = {k: v for k, v in _gridworld_groups(runs).items()
              if any("grad_share" in r.progress for rs in v.values() for r in rs)}
    if not groups:
        return []
    keys = sorted(groups)
    fig, axes = panel_grid(len(keys), (4.2, 3.2), max_cols=3)
    for ax, (reward, size) in zip(axes, keys):
        for m, seeds in sorted(groups[(reward, size)].items()):
            seeds = [r for r in seeds if "grad_share" in r.progress
                     and r.progress["grad_share"].notna().any()]
            if not seeds:
                continue
            total = max(int(r.result.get("steps", 0)) for r in seeds)
            grid = np.linspace(0, total, points)
            for col, style in (("grad_share", "-"), ("alpha_floor_share", "--")):
                curves = np.stack([curve_on_grid(
                    r.progress["step"].to_numpy(),
                    r.progress[col].astype(float).ffill().fillna(0).to_numpy(), grid)
                    for r in seeds])
                ax.plot(grid, np.median(curves, axis=0), style, color=COLORS.get(m),
                        label=f"{METHOD_LABELS.get(m, m)}: {col}")
            ax.axvline(PHASE * total, color="gray", linestyle=":", linewidth=1)
        ax.axhline(GRAD_SHARE_MIN, color="red", linewidth=0.6)
        ax.set_title(f"{reward} {size}x{size}", fontsize=10)
        ax.set_xlabel("env steps")
        ax.set_ylim(-0.05, 1.05)
        ax.legend(fontsize=6)
    fig.suptitle(f"Diversity term{_reading(suffix)}: median over seeds of its gradient share "
                 "(solid; red line: the 1% threshold) and of alpha at its floor (dashed)",
                 fontsize=9)
    fig.tight_layout()
    path = out_dir / f"gridworld_diversity{suffix}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [path]


def seed_success(runs: list[Run], out_dir: Path, bins: int = 50, suffix: str = ""
                 ) -> list[Path]:
    """Each seed's success over training, per cell and method: one row per seed, one column
    per 1/``bins`` of the budget, the colour the share of the episodes ending there that
    reached the goal (white: no episode ended there). Where a seed finds the goal, holds it,
    or loses it."""
    groups = _gridworld_groups(runs)
    if not groups:
        return []
    keys = sorted(groups, key=lambda k: (k[0] != "sparse", k[1]))
    methods = _method_order(sorted({m for v in groups.values() for m in v}))
    fig, axes = plt.subplots(len(keys), len(methods), squeeze=False,
                             figsize=(3.2 * len(methods), 1.3 + 0.16 * 10 * len(keys)))
    image = None
    for row, key in zip(axes, keys):
        for ax, m in zip(row, methods):
            seeds = sorted(groups[key].get(m, []), key=lambda r: r.seed)
            raster = np.full((max(len(seeds), 1), bins), np.nan)
            for i, r in enumerate(seeds):
                p = r.progress
                col = np.minimum((p["step"].to_numpy() - 1) * bins // max(r.budget_steps, 1),
                                 bins - 1)
                sums = np.bincount(col, weights=p["success"].to_numpy(dtype=float),
                                   minlength=bins)
                counts = np.bincount(col, minlength=bins)
                with np.errstate(invalid="ignore", divide="ignore"):
                    raster[i] = np.where(counts > 0, sums / counts, np.nan)
            image = ax.imshow(raster, aspect="auto", cmap="viridis", vmin=0, vmax=1,
                              interpolation="nearest", extent=(0, 1, len(raster) - 0.5, -0.5))
            ax.set_title(f"{key[0]} {key[1]}x{key[1]}: {METHOD_LABELS.get(m, m)}", fontsize=8)
            ax.set_yticks(range(len(seeds)), [str(r.seed) for r in seeds], fontsize=5)
            ax.tick_params(axis="x", labelsize=6)
        row[0].set_ylabel("seed", fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("fraction of the budget", fontsize=7)
    fig.suptitle(f"Success per seed over training{_reading(suffix)}: share of episodes "
                 "reaching the goal in each 2% of the budget", fontsize=9)
    fig.tight_layout(rect=(0, 0, 0.93, 1))
    if image is not None:
        fig.colorbar(image, cax=fig.add_axes((0.945, 0.1, 0.012, 0.8)))
    path = out_dir / f"gridworld_seed_success{suffix}.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return [path]


DDPG_COLORS = {"ddpg-ou": "tab:blue", "ddpg-param": "tab:orange", "ddpg-div-linear": "tab:olive",
               "ddpg-div-dis": "tab:green"}
ATARI_COLORS = {"dqn": "tab:blue", "noisy-dqn": "tab:orange", "curiosity-dqn": "tab:purple",
                "div-dqn-linear": "tab:olive", "div-dqn-dis": "tab:green", "a2c": "tab:blue",
                "noisy-a2c": "tab:orange", "curiosity-a2c": "tab:purple",
                "div-a2c-pro": "tab:green", "div-a2c-rea": "tab:olive"}


def _median_iqr_panel(ax: plt.Axes, by_method: dict[str, list[Run]], colors: dict[str, str],
                      x: str = "step", points: int = 100, y: str = "return") -> None:
    """Median and IQR over seeds of the running last-10-episode mean of ``y`` against ``x``."""
    scale = 4 if x == "frames" else 1
    for m in [m for m in colors if m in by_method]:
        # one curve per label (load.Run.label): Div-A2C's round 1 of Eq. 9 dashed
        by_label: dict[str, list[Run]] = {}
        for r in by_method[m]:
            if len(r.progress):
                by_label.setdefault(r.label, []).append(r)
        for label, seeds in sorted(by_label.items()):
            old = seeds[0].round1_priors  # one label, one round
            total = max(int(r.result.get("steps", r.progress["step"].max()))
                        for r in seeds) * scale
            grid = np.linspace(0, total, points)
            logged = [r.progress[r.progress[y].notna()] for r in seeds]  # rows that logged y
            curves = np.stack([curve_on_grid(p[x].to_numpy(), running_last_k_mean(
                p[y].to_numpy(float)), grid) for p in logged if len(p)])
            med, lo, hi = median_iqr(curves)
            ax.plot(grid, med, color=colors[m], linestyle="--" if old else "-",
                    label=f"{label} (n={len(seeds)})")
            ax.fill_between(grid, lo, hi, color=colors[m], alpha=0.1 if old else 0.2)


def panel_grid(n: int, panel_size: tuple[float, float], max_cols: int = 4
               ) -> tuple[Figure, list[Axes]]:
    """A figure of ``n`` panels, at most ``max_cols`` a row; the unused ones hidden."""
    cols = min(max_cols, n)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(panel_size[0] * cols, panel_size[1] * rows),
                             squeeze=False)
    for ax in axes.flat[n:]:
        ax.axis("off")
    return fig, list(axes.flat[:n])


def mujoco_panels(runs: list[Run], y: str = "return"
                  ) -> dict[tuple[str, int, str], dict[str, list[Run]]]:
    """Fig. 5's panels: (task, budget, DDPG network) -> method -> its runs. A short run and a
    paper-budget run of a task are not pooled, nor round 1's network and Baselines'; with
    ``y`` other than "return", only runs that logged that column."""
    groups: dict[tuple[str, int, str], dict[str, list[Run]]] = {}
    for run in runs:
        if run.section == "mujoco" and (y == "return" or _logged(run, y)):
            key = (run.spec["env"]["task"], int(run.result.get("steps", 0)), run.network)
            groups.setdefault(key, {}).setdefault(run.method, []).append(run)
    return groups


def mujoco_curves(runs: list[Run], out_dir: Path, points: int = 100, y: str = "return",
                  do_nothing: dict[str, float] | None = None) -> list[Path]:
    """Fig. 5 layout: one panel per :func:`mujoco_panels` key, median and IQR over seeds of the
    last-10 return; with ``y`` = "on_back_share", the half-cheetah panels of the share of
    steps on its back instead (envs/posture.py). ``do_nothing``: task -> the do-nothing
    policy's mean return (envs.reference.do_nothing_returns), drawn as a dotted line on the
    return panels of those tasks, so that a curve below it reads as learning nothing."""
    groups = mujoco_panels(runs, y)
    if not groups:
        return []
    panels = sorted(groups)
    fig, axes = panel_grid(len(panels), (4.5, 3.4))
    for ax, (task, budget, network) in zip(axes, panels):
        _median_iqr_panel(ax, groups[(task, budget, network)], DDPG_COLORS, points=points, y=y)
        if y == "return" and do_nothing and task in do_nothing:
            ax.axhline(do_nothing[task], color="0.4", linestyle=":", linewidth=1.2,
                       label=f"do nothing ({do_nothing[task]:.1f})")
        net = "" if network == "round1" else f", {network} network"
        ax.set_title(f"{task}\n({budget:,} steps per seed{net})", fontsize=9)
        ax.set_xlabel("env steps")
        ax.set_ylabel("last-10-episode " + ("return" if y == "return" else "share on its back"))
        ax.legend(fontsize=7)
    fig.suptitle("MuJoCo (Fig. 5 tasks): median and IQR over seeds; each panel's budget in its "
                 "title" if y == "return" else "Half-cheetah runs: each episode's share of steps "
                 "with the torso\non its back (median and IQR over seeds)", fontsize=10)
    fig.tight_layout()
    path = out_dir / ("mujoco_curves.png" if y == "return" else "mujoco_posture.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [path]


def _logged(run: Run, column: str) -> bool:
    """Whether ``run`` logged ``column`` (the posture columns: half-cheetahs, recent runs)."""
    return column in run.progress and bool(run.progress[column].notna().any())


def atari_curves(runs: list[Run], out_dir: Path, points: int = 100) -> list[Path]:
    """Figs. 3 (DQN family) and 4 (A2C family): one panel per game and budget (a 100K and a 1M
    run of a game are not pooled), median and IQR over seeds of the running mean of the last
    ten unclipped training-episode returns vs frames."""
    from divrepro.envs.atari import GAMES

    written = []
    for fam, fig_no in (("dqn", 3), ("a2c", 4)):
        groups: dict[tuple[str, int], dict[str, list[Run]]] = {}
        for run in runs:
            if run.section == "atari" and run.spec.get("family") == fam and len(run.progress):
                key = (run.spec["env"]["game"], int(run.result.get("steps", 0)))
                groups.setdefault(key, {}).setdefault(run.method, []).append(run)
        if not groups:
            continue
        order = {g: i for i, g in enumerate(GAMES)}
        panels = sorted(groups, key=lambda k: (order.get(k[0], len(order)), k[0], k[1]))
        fig, axes = panel_grid(len(panels), (4.2, 3.2))
        for ax, (game, budget) in zip(axes, panels):
            _median_iqr_panel(ax, groups[(game, budget)], ATARI_COLORS, x="frames",
                              points=points)
            ax.set_title(f"{game} ({budget:,} agent steps per seed)", fontsize=9)
            ax.set_xlabel("frames")
            ax.set_ylabel("last-10-episode return")
            ax.legend(fontsize=6)
        fig.suptitle(f"Atari, {fam.upper()} family (Fig. {fig_no} layout): median and IQR over "
                     "seeds; each panel's budget in its title", fontsize=10)
        fig.tight_layout()
        path = out_dir / f"atari_{fam}_curves.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written
