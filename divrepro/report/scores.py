"""Final-score tables for the MuJoCo and Atari sections, and the Atari aggregate (IQM of
human-normalised scores with stratified-bootstrap CIs, by rliable)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from divrepro.activity import CELL_ACTIVE_MIN, cell_activity, saturated_share
from divrepro.paper import ATARI_REFERENCE
from divrepro.report.load import ENV_ACTIONS, Run
from divrepro.stats import LAST_EPISODES, running_last_k_mean

CELL_KEY = {"mujoco": "task", "atari": "game"}


def final_scores(runs: list[Run], section: str) -> pd.DataFrame:
    """One row per (task or game, method): seeds, budget and the mean of the last ten training
    episodes' returns per seed (mean, sd, median over seeds), plus MuJoCo's success rate."""
    key = CELL_KEY[section]
    rows = []
    for run in runs:
        if run.section != section:
            continue
        sparse = _sparse(str(run.spec["env"][key]))
        rows.append({key: run.spec["env"][key], "method": run.method, "label": run.label,
                     "seed": run.seed,
                     "steps": int(run.result.get("steps", 0)),
                     "episodes": int(run.result.get("episodes", 0)),
                     "last10": run.result.get("last10_return"),
                     "during": _mean_during_training(run),
                     # "any reward in the episode" only means success on the sparse tasks
                     "success": run.result.get("last10_success") if sparse and
                     section == "mujoco" else None,
                     # None for a baseline, or a run older than the diagnostics
                     "active": run.active_share,
                     "on_back": ends_on_back(run),
                     "sparse": sparse,
                     "first_reward": first_reward_step(run) if sparse else np.nan,
                     "network": run.network if section == "mujoco" else "-",
                     # exploration-phase shares: the actor at its tanh bound, alpha at its cap
                     "saturated": saturated_share(run.progress, run.budget_steps),
                     "cap": run.cap_share,
                     "length": last_ten_mean(run, "length"),
                     "height": last_ten_mean(run, "torso_height"),
                     "lean": last_ten_mean(run, "torso_lean")})
    if not rows:
        return pd.DataFrame()
    df = pd.DataFrame(rows)
    # one row per budget too: a short run and a paper-budget run of a cell are not one sample
    # and one per label: Div-A2C's rounds of Eq. 9 (load.Run.label) are not one sample either
    out = df.groupby([key, "network", "method", "label", "steps"], sort=True).agg(
        seeds=("seed", "count"), episodes=("episodes", "sum"),
        mean=("last10", "mean"), sd=("last10", "std"), median=("last10", "median"),
        success=("success", "mean"), during=("during", "mean"),
        active_share=("active", _median_share),
        on_back=("on_back", "sum"), on_back_logged=("on_back", "count"),
        sparse=("sparse", "all"), found=("first_reward", "count"),
        first_reward=("first_reward", "median"),
        saturated=("saturated", _median_known), cap=("cap", _median_known),
        length=("length", _median_known), height=("height", _median_known),
        lean=("lean", _median_known)).reset_index()
    if section != "mujoco":  # the torso, the network and the actor's bound are MuJoCo's
        out = out.drop(columns=["on_back", "on_back_logged", "network", "saturated", "cap",
                                "length", "height", "lean"])
    # seeds right after the method, before steps, as the tables always had
    out.insert(list(out.columns).index("method") + 1, "seeds", out.pop("seeds"))
    return out


# the games where a first point is the news: Freeway's one reward across the road, and the two
# hard-exploration games whose early episodes score nothing (Sec. 4.3)
SPARSE_GAMES = ("Freeway", "Venture", "MontezumaRevenge")


def _sparse(cell: str) -> bool:
    """Whether a task or game has a reward to discover: the sparse MuJoCo tasks, SPARSE_GAMES."""
    return cell.startswith("Sparse") or cell in SPARSE_GAMES


def last_ten_mean(run: Run, column: str) -> float | None:
    """The mean of ``column`` over the run's last ten episodes (None if it logs none)."""
    if column not in run.progress.columns or not len(run.progress):
        return None
    values = pd.to_numeric(run.progress[column], errors="coerce").dropna().tail(LAST_EPISODES)
    return None if values.empty else float(values.mean())


def _median_known(values: pd.Series) -> float:
    """The median over the seeds that logged the value (NaN if none did)."""
    known = [float(v) for v in values if v is not None and v == v]
    return float(np.median(known)) if known else np.nan


def _median_share(shares: pd.Series) -> float:
    """A cell's active share: the median over its seeds, NaN unless every seed logged
    diagnostics (activity.cell_activity: the logged seeds do not decide for the others)."""
    median, active = cell_activity([None if x is None or x != x else float(x) for x in shares])
    return np.nan if median is None or active is None else median


def first_reward_step(run: Run) -> float:
    """The env (agent) step at the end of the run's first episode with any reward (NaN if
    none): when a sparse task's reward, or Freeway's first point, was first found."""
    found = run.progress.loc[run.progress["return"] > 0, "step"] if len(run.progress) else []
    return float(found.iloc[0]) if len(found) else np.nan


def ends_on_back(run: Run) -> float | None:
    """1.0 if the run's last ten episodes spent, at the median, most of their steps with the
    torso on its back (the paper's HalfCheetah local optimum, envs/posture.py), 0.0 if not;
    None off the half-cheetahs or for a run older than the posture columns."""
    if not len(run.progress) or "on_back_share" not in run.progress:
        return None
    last = pd.to_numeric(run.progress["on_back_share"], errors="coerce").dropna().tail(
        LAST_EPISODES)
    return None if last.empty else float(last.median() > 0.5)


def _mean_during_training(run: Run) -> float | None:
    """Mean of the running last-10 return over all episodes: how early a method scores."""
    if not len(run.progress):
        return None
    return float(np.mean(running_last_k_mean(run.progress["return"].to_numpy())))


def scores_markdown(df: pd.DataFrame, section: str) -> str:
    if df.empty:
        return ""
    key = CELL_KEY[section]
    mujoco = section == "mujoco"
    head = [f"| {key} |" + (" network |" if mujoco else "") + " method | seeds | steps/seed |"
            " mean last-10 return | sd | median | mean during training |"
            + (" last-10 success |" if mujoco else "") + " active share |"
            + (" saturated actor | alpha at its cap | seeds ending on their back |"
               " episode length, last 10 | torso height / lean, last 10 |" if mujoco else "")
            + " seeds finding the reward (median step of the first) |"]
    head.append("|" + "---|" * (17 if mujoco else 10))
    for r in df.itertuples():
        def fmt(v: float) -> str:
            return "-" if v is None or not np.isfinite(v) else f"{v:.2f}"

        net = f" {NETWORK_LABELS.get(r.network, r.network)} |" if mujoco else ""
        line = (f"| {getattr(r, key)} |{net} {r.label} | {r.seeds} | {r.steps:,} | "
                f"{fmt(r.mean)} | {fmt(r.sd)} | {fmt(r.median)} | {fmt(r.during)} |")
        if mujoco:
            line += f" {fmt(r.success)} |"
        line += f" {_share(r.active_share)} |"
        if mujoco:
            line += f" {fmt(r.saturated)} | {fmt(r.cap)} |"
            line += (f" {int(r.on_back)} of {r.on_back_logged} |" if r.on_back_logged
                     else " - |")
            line += f" {fmt(r.length)} |"
            line += (f" {r.height:.2f} / {r.lean:.2f} |" if np.isfinite(r.height)
                     and np.isfinite(r.lean) else " - |")
        line += f" {_found(r.found, r.seeds, r.first_reward)} |" if r.sparse else " - |"
        head.append(line)
    return "\n".join(head)


NETWORK_LABELS = {"round1": "round 1", "baselines": "Baselines",
                  ENV_ACTIONS: "Baselines, env action units"}


def _found(found: int, seeds: int, first: float) -> str:
    """'k of n (step)' for a sparse cell: seeds that found the reward, their median first step."""
    return f"{found} of {seeds}" + (f" ({first:,.0f})" if found else "")


def _share(share: float) -> str:
    """A Div cell's active share, marked when its term was off (activity.py); '-' without."""
    if share is None or not np.isfinite(share):
        return "-"
    return f"{share:.2f}" + ("" if share >= CELL_ACTIVE_MIN else " (inactive: not a test)")


def human_normalised(score: float, game: str) -> float:
    random, human = ATARI_REFERENCE[game]
    return (score - random) / (human - random)


def atari_aggregate(runs: list[Run], reps: int = 2000, seed: int = 0) -> pd.DataFrame:
    """IQM of human-normalised last-10 returns across games, per method and budget (runs of
    different lengths are never pooled), with 95% stratified bootstrap CIs (rliable). Each row
    is aggregated over the games that method has runs on at that budget (the ``games`` column
    says how many), its seed count cut to its smallest over those games (rliable wants a full
    runs x games matrix)."""
    scores: dict[tuple[str, str, int], dict[str, list[float]]] = {}
    for run in runs:
        game = run.spec.get("env", {}).get("game")
        last10 = run.result.get("last10_return")
        if run.section != "atari" or game not in ATARI_REFERENCE or last10 is None:
            continue
        key = (run.method, run.label, int(run.result.get("steps", 0)))
        scores.setdefault(key, {}).setdefault(game, []).append(
            human_normalised(float(last10), game))
    rows = []
    for (method, label, steps), by_game in sorted(scores.items()):
        games = sorted(by_game)
        n = min(len(v) for v in by_game.values())
        matrix = np.array([[by_game[g][k] for g in games] for k in range(n)])  # (runs, games)
        point, interval = _iqm_with_ci(matrix, reps, seed)
        rows.append({"method": method, "label": label,
                     "games": len(games), "seeds": n, "iqm": point, "ci_low": interval[0],
                     "ci_high": interval[1], "steps": steps})
    return pd.DataFrame(rows)


def _iqm_with_ci(matrix: np.ndarray, reps: int, seed: int) -> tuple[float, tuple[float, float]]:
    from rliable import library as rly
    from rliable import metrics

    np.random.seed(seed)  # rliable's bootstrap draws from numpy's global state

    def iqm(x: np.ndarray) -> np.ndarray:
        return np.array([metrics.aggregate_iqm(x)])

    point, interval = rly.get_interval_estimates({"m": matrix}, iqm, reps=reps)
    return float(point["m"][0]), (float(interval["m"][0, 0]), float(interval["m"][1, 0]))


def aggregate_markdown(df: pd.DataFrame) -> str:
    if df.empty:
        return ""
    lines = ["| method | games | seeds | IQM human-normalised | 95% CI | steps/seed |",
             "|---|---|---|---|---|---|"]
    for r in df.itertuples():
        lines.append(f"| {r.label} | {r.games} | {r.seeds} | {r.iqm:.3f} | "
                     f"[{r.ci_low:.3f}, {r.ci_high:.3f}] | {r.steps:,} |")
    return "\n".join(lines)
