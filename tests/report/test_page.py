"""index.html: the claims first, each table beside its figures, Markdown rendered, and a real
headless browser draws it at a phone's width (where chromium is installed: README)."""

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from support import run_gridworld as run_cell

from divrepro.report.build import build_report
from divrepro.report.load import Run
from divrepro.report.page import inline_markdown, markdown_html
from divrepro.report.summary import summary_claims, verdict_of_interval


def _cell(method: str, last10s: list[float], grad_share: float | None = None) -> list[Run]:
    """Hand-made sparse-50 runs whose last ten episodes average ``last10s[k]``."""
    out = []
    for seed, v in enumerate(last10s):
        progress = pd.DataFrame({"step": np.arange(1, 11) * 100, "return": np.full(10, v),
                                 "success": 1})  # reached in every episode: finding ties
        if grad_share is not None:
            progress["updates"], progress["grad_share"] = 100, grad_share
            progress["alpha_floor_share"] = 0.0
        out.append(Run(Path("."), {"section": "gridworld", "env": {"reward": "sparse",
                                                                     "size": 50},
                                   "method": method, "seed": seed}, progress, {"steps": 1_000}))
    return out


def test_inline_markdown_renders_and_escapes():
    assert inline_markdown("*reproduced* and **not** `x<1` [t](u.md)") == (
        "<em>reproduced</em> and <strong>not</strong> <code>x&lt;1</code> <a href='u.md'>t</a>")
    assert inline_markdown("2 * 3 * 4 <b>") == "2 * 3 * 4 &lt;b&gt;"  # no stray emphasis


def test_markdown_tables_scroll_and_lists_close():
    out = markdown_html("# T\n\n| a | b |\n|---|---|\n| *x* | 2 |\n\n- one\n- two\ntext")
    assert out.startswith("<h2>T</h2>\n<div class='scroll'><table>")
    assert "<th>a</th>" in out and "<td><em>x</em></td>" in out
    assert "<ul>\n<li>one</li>\n<li>two</li>\n</ul>\n<p>text</p>" in out


def test_verdict_of_interval_and_the_claims_of_hand_made_cells():
    assert [verdict_of_interval(*ci) for ci in [(0.1, 0.5), (-0.5, -0.1), (-0.1, 0.2)]] == [
        "supported", "contradicted", "inconclusive"]
    runs = (_cell("div-dqn", [1.0, 1.0, 0.9, 1.0, 1.0], grad_share=0.2)
            + _cell("dqn", [0.0, 0.1, 0.0, 0.0, 0.0])
            + _cell("noisy-dqn", [1.0, 0.9, 1.0, 1.0, 1.0]))
    claims = {c.claim: c for c in summary_claims(runs)}
    keeps = "Div-DQN keeps the sparse goal more often than {} (last ten episodes) (scaled input)"
    beats_dqn = claims[keeps.format("DQN")]
    assert beats_dqn.verdict == "supported" and "+0.960" in beats_dqn.statistic
    assert beats_dqn.seeds == "5 per cell; sizes 50" and "active in 1 of 1" in beats_dqn.evidence
    assert claims[keeps.format("Noisy-DQN")].verdict == "inconclusive"
    # every seed of every method first succeeds in its first episode: finding is a tie
    finds = claims["Div-DQN finds the sparse goal sooner than DQN (scaled input)"]
    assert finds.verdict == "inconclusive" and "+0.00" in finds.statistic
    # four seeds a side: no verdict (the minimum is five)
    few = {c.claim: c for c in summary_claims(runs[:4] + runs[5:9])}
    assert few[keeps.format("DQN")].verdict == "undecided: fewer than 5 seeds per method"
    inactive = (_cell("div-dqn", [1.0] * 5, grad_share=0.0) + _cell("dqn", [0.0] * 5))
    assert [c.verdict.startswith("not a test") and c.statistic == "-"
            for c in summary_claims(inactive)] == [True, True]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    root = tmp_path_factory.mktemp("page")
    for method in ("dqn", "div-dqn"):
        run_cell(root / "runs", "sparse", 6, method, [0, 1], "smoke", steps=600)
    build_report(root / "runs", root / "out")
    return root / "out"


def test_page_opens_with_the_claims_then_tables_beside_figures(report):
    page = (report / "index.html").read_text()
    assert "name='viewport'" in page
    claims, table1, first_img = (page.index("our verdicts</h2>"), page.index("Table 1 (grid"),
                                 page.index("<img"))
    assert claims < table1 < first_img
    assert "<strong>" in page and "*reproduced*" not in page
    assert page.count("<section class='pair'>") >= 2
    summary = (report / "tables" / "summary.md").read_text()
    assert summary.count("| gridworld |") == 2  # finding and keeping the sparse goal
    assert "keeps the sparse goal more often than DQN" in summary


CHROMIUM = next((shutil.which(b) for b in ("chromium", "chromium-browser", "google-chrome")
                 if shutil.which(b)), None)


@pytest.mark.skipif(CHROMIUM is None, reason="no chromium: apt-get install chromium (README)")
def test_a_headless_browser_renders_the_page_at_a_phone_width(report, tmp_path):
    from matplotlib.image import imread

    shot = tmp_path / "phone.png"
    r = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
                        "--hide-scrollbars", f"--screenshot={shot}", "--window-size=390,1600",
                        (report / "index.html").as_uri()], capture_output=True, text=True,
                       timeout=120)
    assert shot.exists(), r.stderr
    img = imread(shot)
    assert img.shape[:2] == (1600, 390)
    ink = (img[..., :3].mean(axis=2) < 0.5).mean()  # share of dark pixels: text and tables
    assert 0.01 < ink < 0.5, ink
    rows = np.flatnonzero((img[..., :3].mean(axis=2) < 0.5).any(axis=1))
    assert rows.max() > 800  # the page fills the screen, not one cut-off line
