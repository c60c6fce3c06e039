"""``divrepro report``: tables, figures, index.html and README.md from whatever runs exist."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pandas as pd

from divrepro.core.errors import UserError
from divrepro.envs.reference import do_nothing_returns
from divrepro.report import figures, scores
from divrepro.report.claims import claim_frame, claims_markdown, readings, verdict_frame
from divrepro.report.gap import write_gap_table
from divrepro.report.load import find_runs, is_section_run, no_runs_error
from divrepro.report.machines import machines_frame, machines_markdown
from divrepro.report.page import page_html
from divrepro.report.summary import summary_claims, summary_markdown
from divrepro.report.table1 import table1_frame, table1_latex, table1_markdown
from divrepro.report.two_claims import two_claims_frame, two_claims_markdown
from divrepro.runs import atomic_write_text


def _prepare(out: Path) -> tuple[Path, Path]:
    tables, figs = out / "tables", out / "figures"
    try:
        tables.mkdir(parents=True, exist_ok=True)
        figs.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise UserError(f"cannot write report to {out}: {err.strerror}") from err
    return tables, figs


def per_reading(runs: list, frame: Callable[[list, str], pd.DataFrame]) -> pd.DataFrame:
    """``frame(runs, reading)`` for every gridworld input reading, stacked with a column."""
    return pd.concat([frame(runs, r).assign(reading=r) for r in readings(runs)],
                     ignore_index=True)


def build_report(runs_dir: Path | list[Path], out: Path, pages: bool = True,
                 figures_too: bool = True, references: Path | None = None) -> list[Path]:
    """Read every finished run below ``runs_dir`` and write the report into ``out``.

    ``references``: scripts/reference_returns.py's JSON; the do-nothing policy's mean return
    is drawn on each MuJoCo return panel of its tasks, and each dense claim counts the seeds
    a side that end above it.

    ``pages=False`` writes only ``tables/`` and ``figures/`` (how the committed copies at the
    repository's top level are regenerated without touching its README.md);
    ``figures_too=False`` leaves the figures out (the golden test of the tables).
    """
    # read first: a bad file is refused before any run is read or any output written
    do_nothing = None if references is None else do_nothing_returns(references)
    dirs = [Path(runs_dir)] if isinstance(runs_dir, (str, Path)) else [Path(d) for d in runs_dir]
    every = [run for d in dirs for run in find_runs(d, tuning=True)]
    runs = [r for r in every if is_section_run(r)]
    if not runs:
        raise no_runs_error(dirs[0])
    where = ", ".join(str(d) for d in dirs)
    tables_dir, figs_dir = _prepare(Path(out))
    written: list[Path] = []

    gap_files, gap_md = write_gap_table(every, out)  # the baseline-gap study, if given
    written += gap_files
    df = table1_frame(runs)
    md = table1_markdown(df)
    for name, text in (("table1.md", md), ("table1.tex", table1_latex(df)),
                       ("table1.csv", df.to_csv(index=False, float_format="%.4f"))):
        atomic_write_text(tables_dir / name, text)
        written.append(tables_dir / name)

    claims = claims_markdown(runs)
    two_claims = two_claims_markdown(runs)
    for name, text in (("claims.md", claims), ("two_claims.md", two_claims),
                       ("two_claims.csv", per_reading(runs, two_claims_frame).to_csv(
                           index=False, float_format="%.4f")),
                       ("verdicts.csv", per_reading(runs, verdict_frame).to_csv(
                           index=False, float_format="%.4f")),
                       ("claims.csv", per_reading(runs, claim_frame).to_csv(
                           index=False, float_format="%.4f"))):
        atomic_write_text(tables_dir / name, text)
        written.append(tables_dir / name)

    section_md: dict[str, str] = {}  # mujoco / atari: their tables' Markdown
    for section, title, budget_note in (
            ("mujoco", "MuJoCo final scores (Fig. 5 tasks)",
             "Mean over seeds of each seed's mean return over its last ten training episodes; "
             "'mean during training' averages the running last-10 return over all episodes "
             "(higher: scored earlier); 'last-10 success' is the share of the last ten "
             "episodes with any reward (the sparse tasks); 'active share' is a Div cell's "
             "median share of exploration-phase updates with its diversity term active "
             "(REPRODUCE.md; '-' for a baseline or a run older than the diagnostics); "
             "'network' is the DDPG network the runs trained (round 1's, or Baselines' of "
             "2018 for every method: REPRODUCE.md, 'MuJoCo, round 2'); 'saturated actor' the "
             "median over seeds of the exploration phase's share of action dimensions at the "
             "tanh bound, 'alpha at its cap' that of updates with alpha at its cap ('-': not "
             "logged); 'episode length' the median over seeds of the mean length of the last "
             "ten episodes (a Humanoid that falls ends its episode early), and 'torso height / "
             "lean' the Humanoid's means over its last ten episodes (metres, radians from "
             "upright; REPRODUCE.md); "
             "'seeds ending on their back' counts a half-cheetah cell's seeds whose last ten "
             "episodes spent, at the median, most of their steps with the torso upside down "
             "(the paper's HalfCheetah local optimum), of the seeds that logged it ('-' "
             "elsewhere or for runs older than the log); 'seeds finding the reward' counts "
             "a sparse cell's seeds with any rewarded episode, and gives the median over them "
             "of the env step at the end of the first one."),
            ("atari", "Atari final scores (Figs. 3 and 4 games)",
             "Mean over seeds of each seed's mean unclipped return over its last ten training "
             "episodes (full games, all lives); 'active share' as in the MuJoCo table.")):
        df = scores.final_scores(runs, section)
        if df.empty:
            continue
        md_s = f"## {title}\n\n{budget_note}\n\n" + scores.scores_markdown(df, section)
        section_md[section] = md_s + "\n"
        for name, text in ((f"{section}_scores.md", md_s + "\n"),
                           (f"{section}_scores.csv", df.to_csv(index=False, float_format="%.4f"))):
            atomic_write_text(tables_dir / name, text)
            written.append(tables_dir / name)
    agg = scores.atari_aggregate(runs)
    if not agg.empty:
        md_a = ("## Atari aggregate\n\nInterquartile mean of human-normalised final scores "
                "across games, 95% stratified-bootstrap CI (rliable).\n\n"
                + scores.aggregate_markdown(agg))
        section_md["atari"] = section_md.get("atari", "") + md_a + "\n"
        for name, text in (("atari_aggregate.md", md_a + "\n"),
                           ("atari_aggregate.csv", agg.to_csv(index=False, float_format="%.4f"))):
            atomic_write_text(tables_dir / name, text)
            written.append(tables_dir / name)

    images = []
    for reading in readings(runs) if figures_too else []:  # Fig. 2, the term's evidence
        part = [r for r in runs if r.section == "gridworld" and r.reading == reading]
        suffix = "" if reading == "scaled" else f"_{reading}"
        images += (figures.heatmaps(part, figs_dir, suffix)
                   + figures.learning_curves(part, figs_dir, suffix=suffix)
                   + figures.diversity_evidence(part, figs_dir, suffix=suffix)
                   + figures.seed_success(part, figs_dir, suffix=suffix))
    if figures_too:
        images += (figures.mujoco_curves(runs, figs_dir, do_nothing=do_nothing)
                   + figures.mujoco_curves(runs, figs_dir, y="on_back_share")
                   + figures.atari_curves(runs, figs_dir))
    written += images

    summary = summary_claims(runs, do_nothing)
    claims_summary = summary_markdown(summary)
    for name, text in (("summary.md", "# The paper's claims and our verdicts\n\n"
                        + claims_summary),
                       ("summary.csv", pd.DataFrame([vars(c) for c in summary]).to_csv(
                           index=False))):
        atomic_write_text(tables_dir / name, text)
        written.append(tables_dir / name)
    machines_md = machines_markdown(machines_frame(runs, dirs))
    atomic_write_text(tables_dir / "machines.md", machines_md)
    written.append(tables_dir / "machines.md")
    if not pages:
        return written
    rel = [p.relative_to(out) for p in images]
    intro = (f"Built from {len(runs)} finished runs in `{where}`. Each claim of the paper with "
             "our verdict, its statistic, the budget and seeds it rests on, and whether the "
             "method ran as intended; then each table beside its figures.")

    def figs(*prefixes: str) -> list[Path]:
        return [p for p in rel if p.stem.startswith(prefixes)]

    blocks = [("Table 1 (gridworld)", md, figs("heatmap_", "gridworld_curves")),
              ("Table 1 as two claims: finding the goal and keeping it", two_claims,
               figs("gridworld_seed_success")),
              ("Table 1 verdicts and Div-DQN minus each baseline", claims,
               figs("gridworld_diversity"))]
    if gap_md:
        blocks.append(("The baseline gap: what makes our DQN strong", gap_md, []))
    blocks += [(title, text, figs(f"{key}_")) for key, title in
               (("mujoco", "MuJoCo"), ("atari", "Atari"))
               if (text := section_md.get(key))]
    blocks.append(("The machines behind the runs", machines_md, []))
    readme = ["# divrepro report", "", intro, "", "## The paper's claims and our verdicts", "",
              claims_summary]
    for heading, text, images_ in blocks:
        readme += [f"## {heading}", "", text, ""]
        readme += [f"![{p.stem}]({p.as_posix()})" for p in images_] + [""]
    atomic_write_text(Path(out) / "README.md", "\n".join(readme) + "\n")
    atomic_write_text(Path(out) / "index.html",
                      page_html("divrepro report", intro, claims_summary, blocks))
    written += [Path(out) / "README.md", Path(out) / "index.html"]
    return written
