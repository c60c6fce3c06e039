"""The golden report: `divrepro report` over the committed results/ rebuilds the committed
tables/ exactly (the verdict kinds these results reach, gzipped progress logs, all three
sections), with the runs directories of REPRODUCE.md's regeneration command."""

import re
from pathlib import Path

import pandas as pd

from divrepro.report.build import build_report

ROOT = Path(__file__).resolve().parents[2]


def regeneration_command() -> str:
    """The bash block of the command at the top of REPRODUCE.md."""
    text = (ROOT / "REPRODUCE.md").read_text()
    block = text[text.index("Every committed table and figure is regenerated"):]
    return block[block.index("```bash"):block.index("```", block.index("```bash") + 7)]


def regeneration_dirs() -> list[Path]:
    """The --runs-dir arguments of that command."""
    return [Path(d) for d in re.findall(r"--runs-dir (\S+)", regeneration_command())]


def regeneration_references() -> Path:
    """The --references argument of that command."""
    [path] = re.findall(r"--references (\S+)", regeneration_command())
    return Path(path)


def test_report_over_the_committed_results_rebuilds_the_committed_tables(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)  # the command runs from the repository's root (machines.md)
    dirs = regeneration_dirs()
    assert len(dirs) >= 7 and all(d.is_dir() for d in dirs)
    assert any(p.suffix == ".gz" for p in dirs[0].rglob("progress.csv.gz"))
    written = build_report(dirs, tmp_path, pages=False, figures_too=False,
                           references=regeneration_references())
    tables = sorted(p.name for p in written if p.parent.name == "tables")
    committed = sorted(p.name for p in (ROOT / "tables").iterdir())
    assert tables == committed
    for name in tables:
        ours = (tmp_path / "tables" / name).read_text()
        assert ours == (ROOT / "tables" / name).read_text(), name
    verdicts = pd.read_csv(ROOT / "tables" / "summary.csv")["verdict"]
    kinds = ("supported", "contradicted", "inconclusive", "not a test", "undecided")
    assert all(v.startswith(kinds) for v in verdicts)  # no verdict outside the rule's kinds
    # the kinds these results reach (since Freeway's round 2 replaced round 1's inactive Pro
    # cell, no committed claim is "not a test"; tests/report/test_claims.py renders that one)
    for kind in ("supported", "contradicted", "inconclusive", "undecided"):
        assert verdicts.str.startswith(kind).any(), kind
