import json

import numpy as np
import pytest
from support import run_gridworld as run_cell

from divrepro import runs
from divrepro.core.errors import UserError
from divrepro.core.progress import DIAGNOSTIC_COLUMNS


def test_run_contract_skip_and_refuse(tmp_path):
    out = run_cell(tmp_path, "sparse", 6, "dqn", [0, 1], "smoke", steps=300)
    assert [o.status for o in out] == ["trained", "trained"]
    d = tmp_path / "gridworld" / "sparse-6" / "dqn" / "seed-1"
    cfg = json.loads((d / "config.json").read_text())
    assert cfg["run"]["seed"] == 1 and cfg["run"]["budget"] == "smoke"
    assert cfg["run"]["agent"]["total_steps"] == 300
    assert {"versions", "git_commit", "created"} <= set(cfg["meta"])
    with np.load(d / "visits.npz") as f:
        assert int(f["size"]) == 6 and f["cells"].dtype == np.int64
        assert (np.diff(f["cells"]) > 0).all() and f["counts"].sum() > 300  # + the resets
    from divrepro.report.load import load_run

    visits = load_run(d).visits()
    assert visits.dtype == np.int64 and visits.shape == (6, 6) and visits.sum() > 300
    header = (d / "progress.csv").read_text().splitlines()[0].split(",")
    # the common columns, the diversity diagnostics (empty for DQN), wall_time last
    assert header == [*runs.PROGRESS_COLUMNS[:-1], *DIAGNOSTIC_COLUMNS, "wall_time"]

    before = (d / "progress.csv").read_bytes()
    again = run_cell(tmp_path, "sparse", 6, "dqn", [0, 1], "smoke", steps=300)
    assert [o.status for o in again] == ["skipped", "skipped"]
    assert (d / "progress.csv").read_bytes() == before

    with pytest.raises(UserError, match="different configuration"):
        run_cell(tmp_path, "sparse", 6, "dqn", [1], "smoke", steps=400)
    assert (d / "progress.csv").read_bytes() == before


def test_atomic_write_leaves_no_temporaries(tmp_path):
    runs.atomic_write_json(tmp_path / "a.json", {"x": 1})
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]


@pytest.mark.parametrize(("umask", "mode"), [(0o022, 0o644), (0o027, 0o640)])
def test_run_files_follow_the_umask(tmp_path, umask, mode):
    """Temp file + rename must not leave runs 0600: a group sharing a runs dir reads them."""
    import os
    import stat

    old = os.umask(umask)
    try:
        run_cell(tmp_path, "sparse", 6, "dqn", [0], "smoke", steps=300, checkpoint_every=100)
    finally:
        os.umask(old)
    files = [p for p in (tmp_path / "gridworld").rglob("*") if p.is_file()]
    assert {"config.json", "progress.csv", "result.json", "visits.npz"} <= {p.name for p in files}
    assert {p.name: stat.S_IMODE(p.stat().st_mode) for p in files} == {
        p.name: mode for p in files}
