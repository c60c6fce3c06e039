"""scripts/lanes.sh, the long-run scripts' shared shell helpers, through bash: resuming copies
back only finished runs and survives a rerun, a bad LANES is refused, a failed lane fails."""

import subprocess
from pathlib import Path

LANES = Path(__file__).resolve().parents[1] / "scripts" / "lanes.sh"


def _bash(script: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", "-c", f"set -euo pipefail; source {LANES}; {script}"],
                          cwd=cwd, capture_output=True, text=True, timeout=60)


def test_resume_from_copies_finished_runs_only_and_can_run_twice(tmp_path):
    done, partial = tmp_path / "res/a/seed-0", tmp_path / "res/a/seed-1"
    done.mkdir(parents=True)
    partial.mkdir(parents=True)
    (done / "result.json").write_text("{}")
    (done / "progress.csv.gz").write_text("x")
    (partial / "progress.csv.gz").write_text("x")  # no result.json: not a finished run
    mine = tmp_path / "runs/a/seed-0"
    mine.mkdir(parents=True)
    (tmp_path / "runs/a/seed-2").mkdir()
    # twice: the second finds every file in place (where `cp -rn` failed from coreutils 9.2)
    r = _bash("resume_from res runs; resume_from res runs; resume_from missing runs; echo end",
              tmp_path)
    assert r.returncode == 0 and r.stdout.strip() == "end", r.stderr
    assert (mine / "result.json").exists() and (mine / "progress.csv.gz").exists()
    assert not (tmp_path / "runs/a/seed-1").exists()


def test_check_lanes_takes_0_and_or_1_only(tmp_path):
    for ok in ("0", "1", "0 1"):
        assert _bash(f"read -ra l <<< '{ok}'; check_lanes \"${{l[@]}}\"", tmp_path
                     ).returncode == 0, ok
    for bad in ("", "2", "0 0", "0 1 2"):
        r = _bash(f"read -ra l <<< '{bad}'; check_lanes \"${{l[@]}}\"", tmp_path)
        assert r.returncode == 2 and "LANES takes" in r.stderr, bad


def test_wait_all_waits_for_every_lane_and_fails_if_one_did(tmp_path):
    r = _bash("(exit 3) & a=$!; (sleep 0.5; touch late) & b=$!; "
              "wait_all $a $b || echo \"failed, then found: $(ls)\"", tmp_path)
    assert r.stdout.strip() == "failed, then found: late"  # it waited for the slow lane
    assert _bash("true & a=$!; wait_all $a", tmp_path).returncode == 0


def test_a_failed_export_is_reported_and_the_lane_goes_on(tmp_path):
    # no divrepro on this PATH: the export fails, the lane does not
    r = _bash("PATH=/usr/bin:/bin; export_runs runs out; echo next", tmp_path)
    assert r.returncode == 0 and r.stdout.strip() == "next"
    assert "exporting runs to out failed" in r.stderr


def test_run_lanes_runs_each_lane_asked_for_with_its_arguments(tmp_path):
    fn = "f() { touch \"lane-$1-$2\"; }; "
    assert _bash(fn + "run_lanes f x", tmp_path).returncode == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lane-0-x", "lane-1-x"]
    r = _bash(fn + "LANES=1 run_lanes f y; ls lane-*-y", tmp_path)
    assert r.stdout.split() == ["lane-1-y"]
    assert _bash(fn + "LANES=2 run_lanes f z", tmp_path).returncode == 2
