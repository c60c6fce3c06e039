"""`divrepro export`'s compact copy reads back as the same runs; a corrupt run directory at
report time is one UserError naming it; a locked run is reported busy, not trained."""

import gzip
import json
import shutil

import numpy as np
import pandas as pd
import pytest
from support import run_gridworld

from divrepro.core.errors import UserError
from divrepro.report.export import export_runs
from divrepro.report.load import find_runs
from divrepro.report.table1 import table1_frame


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("export") / "runs"
    run_gridworld(root, "sparse", 6, "div-dqn", [0, 1], "smoke", steps=400, log=lambda m: None)
    return root


def test_export_round_trip_reads_back_the_same_runs(runs, tmp_path):
    out = tmp_path / "out"
    assert export_runs(runs, out) == 2
    original, exported = find_runs(runs), find_runs(out)
    assert [r.path.relative_to(runs) for r in original] == [
        r.path.relative_to(out) for r in exported]
    for a, b in zip(original, exported):
        assert (b.path / "progress.csv.gz").exists() and not (b.path / "progress.csv").exists()
        assert not (b.path / "checkpoint.pt").exists()  # no replay, no checkpoint
        pd.testing.assert_frame_equal(a.progress, b.progress)
        assert a.result == b.result and a.spec == b.spec
        va, vb = a.visits_sparse(), b.visits_sparse()
        assert all(np.array_equal(va[k], vb[k]) for k in ("size", "cells", "counts"))
    pd.testing.assert_frame_equal(table1_frame(original), table1_frame(exported))
    # exporting again (over the copy) is the same copy, byte for byte
    first = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    export_runs(runs, out)
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == first


@pytest.mark.parametrize("damage", ["truncated-gzip", "no-return-column", "result-not-json",
                                    "config-without-run"])
def test_a_corrupt_run_at_report_time_is_one_user_error_naming_it(runs, tmp_path, damage):
    out = tmp_path / "out"
    export_runs(runs, out)
    seed = sorted(out.rglob("seed-1"))[0]
    if damage == "truncated-gzip":
        data = (seed / "progress.csv.gz").read_bytes()
        (seed / "progress.csv.gz").write_bytes(data[: len(data) // 2])
    elif damage == "no-return-column":
        df = pd.read_csv(seed / "progress.csv.gz").drop(columns="return")
        (seed / "progress.csv.gz").write_bytes(gzip.compress(df.to_csv(index=False).encode()))
    elif damage == "result-not-json":
        (seed / "result.json").write_text('{"steps": 4')
    else:
        (seed / "config.json").write_text(json.dumps({"meta": {}}))
    with pytest.raises(UserError, match="malformed") as err:
        find_runs(out)
    assert str(seed) in str(err.value) and "\n" not in str(err.value)


def test_a_run_locked_by_another_process_is_reported_busy_and_left_alone(runs, tmp_path):
    """Deterministic: the lock is held here, by another open file (flock locks are per open
    file, so this process's own second lock is refused as another process's would be)."""
    from divrepro.runs.locks import RunLock

    fresh = tmp_path / "runs"
    shutil.copytree(runs, fresh)
    target = sorted(fresh.rglob("seed-1"))[0]
    (target / "result.json").unlink()  # unfinished: a run would train it
    before = sorted(p.name for p in target.iterdir())
    holder = RunLock(target)
    assert holder.acquire(wait=False)
    try:
        assert not RunLock(target).acquire(wait=False)
        outcomes = run_gridworld(fresh, "sparse", 6, "div-dqn", [0, 1], "smoke", steps=400,
                                 wait_for_lock=False, log=lambda m: None)
    finally:
        holder.release()
    assert [(o.seed, o.status) for o in outcomes] == [(0, "skipped"), (1, "busy")]
    assert sorted(p.name for p in target.iterdir()) == before  # nothing written
    assert RunLock(target).acquire(wait=False)  # released
