"""The report's first screen: each claim of the paper, our verdict with its statistic, the
budget and the seeds it rests on, and the evidence that the method ran as intended."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from divrepro.activity import (
    PHASE,
    cell_activity,
    cell_flags,
    late_active_share,
    saturated_share,
)
from divrepro.paper import (
    ATARI_PAPER_STEPS,
    MUJOCO_DENSE_STEPS,
    MUJOCO_DENSE_TASKS,
    MUJOCO_SPARSE_STEPS,
)
from divrepro.report.claims import (
    claim_strata,
    gridworld_cells,
    readings,
    stratified_permutation_p,
)
from divrepro.report.load import NETWORK_NOTES, Run, condition_label
from divrepro.report.scores import ends_on_back, first_reward_step, last_ten_mean
from divrepro.report.two_claims import finding, found, keeping
from divrepro.stats import MIN_SEEDS, first_success_fraction, stratified_diff_ci

# the paper's gridworld claims (Sec. 4.2), each read two ways (REPRODUCE.md, "Table 1, round
# 2"): reward setting -> (finding the goal, keeping it)
GRIDWORLD_CLAIMS = {
    "sparse": ("Div-DQN finds the sparse goal sooner than {base}",
               "Div-DQN keeps the sparse goal more often than {base} (last ten episodes)"),
    "deceptive": ("Div-DQN gets past the deceptive rewards to the goal sooner than {base}",
                  "Div-DQN escapes the deceptive rewards more often than {base} (last ten "
                  "episodes)"),
}
BASELINES = {"dqn": "DQN", "noisy-dqn": "Noisy-DQN"}


@dataclass(frozen=True)
class Claim:
    section: str
    claim: str
    statistic: str
    verdict: str
    budget: str
    seeds: str
    evidence: str


# per method in a stratum: a claim is decided only with at least MIN_SEEDS (5) seeds a side
# (with 3 a side a one-sided permutation p cannot fall below 0.05, and a bootstrap interval of
# 3 values is too narrow to trust); fewer read "undecided"


def verdict_of_interval(lo: float, hi: float) -> str:
    """Our verdict on "Div beats the baseline" from the 95% CI of Div minus baseline."""
    if lo > 0:
        return "supported"
    if hi < 0:
        return "contradicted"
    return "inconclusive"


def pooled_claim(section: str, claim: str, strata: list[tuple[np.ndarray, np.ndarray]],
                 what: str, digits: int, inactive: str, budget: str, seeds: str,
                 evidence: str) -> Claim:
    """The verdict on ``claim`` from the (Div, baseline) seed values of its active strata:
    the stratified bootstrap CI of the difference and the permutation p, from the strata with
    at least MIN_SEEDS seeds a side; "not a test: ``inactive``" when no active stratum is
    left, "undecided" when none of them has enough seeds."""
    if not strata:
        return Claim(section, claim, "-", f"not a test: {inactive}", budget, seeds, evidence)
    # a stratum with too few seeds on a side (one has no spread at all: a zero-width interval)
    # would "decide" anything, so it takes no part in a verdict
    strata = [(a, b) for a, b in strata if min(len(a), len(b)) >= MIN_SEEDS]
    if not strata:
        return Claim(section, claim, "-", f"undecided: fewer than {MIN_SEEDS} seeds per method",
                     budget, seeds, evidence)
    est, lo, hi = stratified_diff_ci(strata)
    p = stratified_permutation_p(strata)
    stat = (f"{what}: {est:+.{digits}f} (95% CI {lo:+.{digits}f}, {hi:+.{digits}f}), "
            f"one-sided p = {p:.3f}")
    return Claim(section, claim, stat, verdict_of_interval(lo, hi), budget, seeds, evidence)


def gridworld_claims(runs: list[Run]) -> list[Claim]:
    """Each Sec. 4.2 claim under each condition, as finding and as keeping, pooled over the
    grid sizes with runs of both methods (stratified bootstrap CI and permutation p over the
    sizes whose Div-DQN term was active, activity.py). Finding's statistic is the baseline's
    mean first-success fraction minus Div-DQN's (positive: Div-DQN sooner)."""
    out = []
    for reading in readings(runs):
        cells = gridworld_cells(runs, reading)
        for reward, (find_words, keep_words) in GRIDWORLD_CLAIMS.items():
            for base, label in BASELINES.items():
                sizes = sorted(s for (r, s, m) in cells if r == reward and m == "div-dqn"
                               and (r, s, base) in cells)
                if not sizes:
                    continue
                div_runs = [run for s in sizes for run in cells[(reward, s, "div-dqn")]]
                shares = [r.active_share for r in div_runs if r.active_share is not None]
                steps = sorted({r.budget_steps for r in div_runs})
                budget = f"{', '.join(f'{s:,}' for s in steps)} steps per seed"
                n = min(len(cells[(reward, s, m)]) for s in sizes for m in ("div-dqn", base))
                seeds = f"{n} per cell; sizes {', '.join(map(str, sizes))}"
                hits = {m: sum(found(r) for s in sizes for r in cells[(reward, s, m)])
                         for m in ("div-dqn", base)}
                total = {m: sum(len(cells[(reward, s, m)]) for s in sizes)
                         for m in ("div-dqn", base)}
                late = [late_active_share(r.progress, r.budget_steps) for r in div_runs]
                late = [x for x in late if x is not None]
                n_active = len(claim_strata(runs, base, reading, reward, keeping))
                evidence = (f"Div-DQN term active in {n_active} of {len(sizes)} cells"
                            + (f" (median active share {np.median(shares):.2f} over the "
                               "exploration phase" + (f", {np.median(late):.2f} over the last "
                                                      "10%" if late else "") + ")"
                               if shares else " (no diagnostics)"))
                for words, stat, flip, what, digits, note in (
                        (find_words, finding, True,
                         f"mean first-success fraction, {label} minus Div-DQN", 2,
                         f"; seeds that found the goal: Div-DQN {hits['div-dqn']} of "
                         f"{total['div-dqn']}, {label} {hits[base]} of {total[base]}"),
                        (keep_words, keeping, False, f"last-ten return, Div-DQN minus {label}",
                         3, "")):
                    strata = claim_strata(runs, base, reading, reward, stat)
                    if flip:  # lower is sooner: baseline minus Div-DQN, positive for Div-DQN
                        strata = [(b, a) for a, b in strata]
                    out.append(pooled_claim(
                        "gridworld", f"{words.format(base=label)} ({condition_label(reading)})",
                        strata, what, digits, "the diversity term was inactive or not logged",
                        budget, seeds, evidence + note))
    return out


# Sec. 4.4's sparse tasks at the paper's budget; the statistic is the last-ten success rate,
# the paper's "succeed" on these tasks
MUJOCO_SPARSE = MUJOCO_SPARSE_STEPS
DIV_DDPG = {"ddpg-div-linear": "Div-DDPG (Linear)", "ddpg-div-dis": "Div-DDPG (Dis)"}
DDPG_BASELINES = {"ddpg-ou": "DDPG with OU noise", "ddpg-param": "DDPG with parameter noise"}


def mujoco_claims(runs: list[Run]) -> list[Claim]:
    """Each Div-DDPG variant against each baseline on the sparse tasks at the paper's budget,
    per DDPG network (round 1's or Baselines'), as two claims pooled over the tasks with runs
    of both whose Div cell was active (stratified bootstrap CI and permutation p): *finding*
    a reward (the first rewarded episode's step / budget, 1 if none; baseline minus Div) and
    *keeping* it (last-ten success, Div minus baseline). The flags of activity.cell_flags
    (a saturated actor, alpha pinned at its cap) are shown beside."""
    cells = _mujoco_cells(runs, MUJOCO_SPARSE)
    out = []
    for network in sorted({k[0] for k in cells}):
        where = NETWORK_NOTES[network]
        for div, div_label in DIV_DDPG.items():
            for base, base_label in DDPG_BASELINES.items():
                tasks = sorted(t for t in MUJOCO_SPARSE if (network, t, div) in cells
                               and (network, t, base) in cells)
                if not tasks:
                    continue
                keep, find, tested, notes = [], [], [], []
                for t in tasks:
                    div_runs, base_runs = cells[(network, t, div)], cells[(network, t, base)]
                    active, note = _div_cell_evidence(div_runs)
                    notes.append(f"{t} {note}")
                    if active:
                        tested.append(t)
                        keep.append((_successes(div_runs), _successes(base_runs)))
                        find.append((_first_fractions(base_runs), _first_fractions(div_runs)))
                shown = tested or tasks  # what the verdict rests on; every task if none active
                n = min(len(cells[(network, t, m)]) for t in shown for m in (div, base))
                budget = ", ".join(f"{t} {MUJOCO_SPARSE[t]:,}" for t in shown) + " steps per seed"
                evidence = "active share " + "; ".join(notes)
                for claim, strata, what in (
                        (f"{div_label} finds the sparse reward sooner than {base_label}{where}",
                         find, f"first-reward fraction, {base_label} minus {div_label}"),
                        (f"{div_label} succeeds more often than {base_label} on the sparse "
                         f"tasks (last ten episodes){where}", keep,
                         f"last-10 success, {div_label} minus baseline")):
                    out.append(pooled_claim("mujoco", claim, strata, what, 2,
                                            "the diversity term was inactive or not logged",
                                            budget, f"{n} per cell", evidence))
    return out


def mujoco_dense_claims(runs: list[Run], do_nothing: dict[str, float] | None = None
                        ) -> list[Claim]:
    """Fig. 5's dense panels at the paper's 1M steps, per DDPG network: each Div-DDPG variant
    against each baseline on each task, "ends with higher rewards" read as each seed's mean
    return over its last ten episodes, Div minus baseline (bootstrap CI and permutation p of
    the one stratum; REPRODUCE.md, "MuJoCo, round 2", Evaluation). Not a test from an inactive
    Div cell; beside it the flags, the behaviour the paper describes on the task and, given
    ``do_nothing``, how many seeds a side end above the do-nothing policy's mean return."""
    cells = _mujoco_cells(runs, {t: MUJOCO_DENSE_STEPS for t in MUJOCO_DENSE_TASKS})
    out = []
    for network in sorted({k[0] for k in cells}):
        where = NETWORK_NOTES[network]
        for task in [t for t in MUJOCO_DENSE_TASKS if any(k[:2] == (network, t) for k in cells)]:
            for div, div_label in DIV_DDPG.items():
                for base, base_label in DDPG_BASELINES.items():
                    if (network, task, div) not in cells or (network, task, base) not in cells:
                        continue
                    div_runs, base_runs = cells[(network, task, div)], cells[(network, task, base)]
                    active, note = _div_cell_evidence(div_runs)
                    evidence = ("active share " + note
                                + _behaviour(task, div_label, div_runs, base_label, base_runs)
                                + _above_do_nothing(task, do_nothing, div_label, div_runs,
                                                    base_label, base_runs))
                    strata = [(_last_ten_returns(div_runs), _last_ten_returns(base_runs))]
                    out.append(pooled_claim(
                        "mujoco", f"{div_label} ends with a higher return than {base_label} on "
                        f"{task} (last ten episodes){where}", strata if active else [],
                        f"last-10 return, {div_label} minus baseline", 1,
                        "the diversity term was inactive or not logged",
                        f"{task} {MUJOCO_DENSE_STEPS:,} steps per seed",
                        f"{min(len(div_runs), len(base_runs))} per cell", evidence))
    return out


def _mujoco_cells(runs: list[Run], budgets: dict[str, int]
                  ) -> dict[tuple[str, str, str], list[Run]]:
    """(network, task, method) -> its MuJoCo runs, for the tasks in ``budgets`` and only the
    runs at that task's budget (a short run is not a sample of the paper's)."""
    cells: dict[tuple[str, str, str], list[Run]] = {}
    for r in runs:
        task = r.spec["env"].get("task")
        if r.section == "mujoco" and int(r.result.get("steps", 0)) == budgets.get(task):
            cells.setdefault((r.network, task, r.method), []).append(r)
    return cells


def _div_cell_evidence(div_runs: list[Run]) -> tuple[bool | None, str]:
    """A Div cell's verdict on activity (activity.cell_activity) and its note: the active
    share, alpha's cap share, and activity.cell_flags' flags."""
    share, active = cell_activity([r.active_share for r in div_runs])
    flags = cell_flags([saturated_share(r.progress, r.budget_steps) for r in div_runs],
                       [r.cap_share for r in div_runs])
    return active, (_activity_note(div_runs, share, active)
                    + "".join(f"; flagged: {f}" for f in flags))


def _above_do_nothing(task: str, do_nothing: dict[str, float] | None, div_label: str,
                      div_runs: list[Run], base_label: str, base_runs: list[Run]) -> str:
    """"; do nothing scores R: seeds above it, Div k of n, baseline k of n", or "" where the
    task has no reference: a verdict between two sides that both end below it ranks policies
    that learnt nothing (REPRODUCE.md, "What doing nothing scores")."""
    if not do_nothing or task not in do_nothing:
        return ""
    ref = do_nothing[task]

    def above(rs: list[Run]) -> str:
        return f"{int((_last_ten_returns(rs) > ref).sum())} of {len(rs)}"

    return (f"; do nothing scores {ref:.1f}: seeds above it, {div_label} {above(div_runs)}, "
            f"{base_label} {above(base_runs)}")


def _last_ten_returns(runs: list[Run]) -> np.ndarray:
    """Each run's mean return over its last ten episodes (n,), from its result.json."""
    return np.array([r.result["last10_return"] for r in runs], dtype=np.float64)


def _behaviour(task: str, div_label: str, div_runs: list[Run], base_label: str,
               base_runs: list[Run]) -> str:
    """What the paper says the baselines do on ``task``, measured for both sides: the
    half-cheetah's seeds ending on their back; the humanoid's last-ten episode length (a fall
    ends an episode) and torso height, medians over seeds; "" elsewhere."""
    sides = ((div_label, div_runs), (base_label, base_runs))
    if task == "HalfCheetah":
        def on_back(rs: list[Run]) -> str:
            known = [x for x in map(ends_on_back, rs) if x is not None]
            return f"{int(sum(known))} of {len(known)}" if known else "not logged"
        return "; seeds ending on their back: " + ", ".join(
            f"{label} {on_back(rs)}" for label, rs in sides)
    if task == "Humanoid":
        def median_of(rs: list[Run], column: str, fmt: str) -> str:
            known = [x for x in (last_ten_mean(r, column) for r in rs) if x is not None]
            return format(float(np.median(known)), fmt) if known else "not logged"
        return "; last-ten episode length / torso height (median seed): " + ", ".join(
            f"{label} {median_of(rs, 'length', '.0f')} / {median_of(rs, 'torso_height', '.2f')}"
            for label, rs in sides)
    return ""


def _first_fractions(runs: list[Run]) -> np.ndarray:
    """Each run's first rewarded episode's env step / budget, 1.0 for a run with none (n,)."""
    return np.array([first_success_fraction(r.progress["step"].to_numpy(),
                                            r.progress["return"].to_numpy() > 0,
                                            r.budget_steps) for r in runs])


def _activity_note(runs: list[Run], share: float | None, active: bool | None) -> str:
    """'0.95 (alpha at its cap in 3% of updates)' for a Div cell: its median active share, and
    the median share of its exploration phase's updates with alpha at its cap (a term at its
    cap is active but may swamp the loss it is added to)."""
    if share is None:
        return "no diagnostics"
    caps = [r.cap_share for r in runs if r.cap_share is not None]
    mark = {True: "", False: " (inactive)"}.get(active, " (not logged in every seed)")
    return (f"{share:.2f}" + mark
            + (f" (alpha at its cap in {np.median(caps):.0%} of updates)" if caps else ""))


def _successes(runs: list[Run]) -> np.ndarray:
    """The runs' last-ten success rates (n,); a run without one is an error, not a failure."""
    values = [r.result.get("last10_success") for r in runs]
    if any(v is None for v in values):
        raise ValueError("a sparse MuJoCo run has no last10_success in its result.json")
    return np.array(values, dtype=np.float64)


# the paper's Freeway claim (Sec. 4.3): "our agents are able to quickly discover the only
# reward at the other side of the road, while the other methods remain at the starting position"
FREEWAY = "Freeway"
DIV_A2C = ("div-a2c-pro", "div-a2c-rea")


def atari_claims(runs: list[Run]) -> list[Claim]:
    """Each Div-A2C variant against A2C on Freeway at the largest budget both ran: the step of
    each seed's first point (A2C minus Div: positive when Div is faster), bootstrap CI and
    permutation p, drawn only from an active Div cell (activity.py)."""
    cells: dict[tuple[str, int], list[Run]] = {}
    for r in runs:
        steps = int(r.result.get("steps", 0))
        # a run without a finished result (steps 0) is left out, not counted as never scoring
        if r.section == "atari" and r.spec["env"].get("game") == FREEWAY and steps > 0:
            cells.setdefault((r.method, steps), []).append(r)
    out = []
    for div in DIV_A2C:
        mine = {b: rs for (m, b), rs in cells.items() if m == div and ("a2c", b) in cells}
        if not mine:
            continue
        # Div-A2C's rounds never share a cell (Eq. 9's P and tie rule changed between them;
        # A2C's path did not): the latest round's runs decide, at the largest budget they ran
        newest = max(r.prior_round for rs in mine.values() for r in rs)
        mine = {b: [r for r in rs if r.prior_round == newest] for b, rs in mine.items()}
        b = max(b for b, rs in mine.items() if rs)
        div_runs, base_runs = mine[b], cells[("a2c", b)]
        label = div_runs[0].label  # one name for the cell throughout (load.Run.label)
        names = {"a2c": base_runs[0].label, div: label}
        share, active = cell_activity([r.active_share for r in div_runs])
        # the agent step of each seed's first point, in thousands (NaN: never scored)
        firsts = {m: np.array([first_reward_step(r) for r in rs]) / 1_000
                  for m, rs in (("a2c", base_runs), (div, div_runs))}
        per_seed = "; ".join(
            f"{names[m]} " + ", ".join("none" if np.isnan(v) else f"{v:,.0f}K"
                                       for v in firsts[m])
            for m in ("a2c", div))
        # a seed that never scored enters at the budget: the statistic is the difference in
        # mean first-point step capped at the budget (not a censoring-aware estimate)
        censored = {m: np.nan_to_num(v, nan=b / 1_000) for m, v in firsts.items()}
        strata = [(censored["a2c"], censored[div])] if active else []
        note = _activity_note(div_runs, share, active)
        evidence = (f"{label}: " + ("" if share is None else "active share ") + note
                    + f"; first point per seed: {per_seed}")
        budget = f"{b:,} steps per seed ({b / ATARI_PAPER_STEPS:.0%} of the paper's)"
        seeds = (f"{len(div_runs)} per method" if len(div_runs) == len(base_runs)
                 else f"{len(base_runs)} A2C, {len(div_runs)} {label}")
        out.append(pooled_claim(
            "atari", f"{label} discovers Freeway's reward faster than A2C", strata,
            f"first-point step (thousands), A2C minus {label}", 0,
            "the diversity term was inactive or not logged", budget, seeds, evidence))
        # the secondary statistic (round 2's protocol): how much of the exploration phase's
        # play scores, a seed's share of its episodes ending there with a point
        # a seed with no episode ending in the phase has no share: left out, and said so
        shares = {m: np.array([scoring_share(r, b) for r in rs])
                  for m, rs in (("a2c", base_runs), (div, div_runs))}
        note = "; ".join(f"{names[m]} " + ", ".join(
            "no episode" if np.isnan(v) else f"{v:.2f}" for v in shares[m])
            for m in ("a2c", div))
        shares = {m: v[~np.isnan(v)] for m, v in shares.items()}
        out.append(pooled_claim(
            "atari", f"{label} scores in more of its exploration-phase episodes than A2C",
            [(shares[div], shares["a2c"])] if active else [],
            f"share of episodes scoring in the first {PHASE:.0%} of the budget, {label} minus "
            "A2C", 2, "the diversity term was inactive or not logged", budget, seeds,
            f"{label}: " + ("" if share is None else "active share ")
            + _activity_note(div_runs, share, active) + f"; per seed: {note}"))
    return out


def scoring_share(run: Run, budget: int) -> float:
    """The share of the run's episodes ending in the exploration phase (the first PHASE of
    ``budget``) with any reward (NaN if none ended there)."""
    p = run.progress
    early = p[p["step"] <= PHASE * budget]
    return float((early["return"] > 0).mean()) if len(early) else float("nan")


def summary_claims(runs: list[Run], do_nothing: dict[str, float] | None = None) -> list[Claim]:
    """Every section's claims; ``do_nothing`` (task -> the do-nothing policy's mean return,
    envs/reference.py) puts each dense panel's seeds above it beside the verdict."""
    return (gridworld_claims(runs) + mujoco_claims(runs)
            + mujoco_dense_claims(runs, do_nothing) + atari_claims(runs))


def summary_markdown(claims: list[Claim]) -> str:
    lines = ["| section | the paper's claim | our verdict | statistic | budget | seeds | "
             "did the method run as intended? |", "|---|---|---|---|---|---|---|"]
    for c in claims:
        lines.append(f"| {c.section} | {c.claim} | **{c.verdict}** | {c.statistic} | "
                     f"{c.budget} | {c.seeds} | {c.evidence} |")
    return "\n".join(lines) + "\n"
