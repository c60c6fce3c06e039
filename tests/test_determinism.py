import pandas as pd

from divrepro.sections.gridworld import run_cell


def _progress(path):
    return pd.read_csv(path / "progress.csv").drop(columns="wall_time")


def test_same_seed_same_progress(tmp_path):
    for method in ("dqn", "noisy-dqn", "div-dqn"):
        a = run_cell(tmp_path / "a", "deceptive", 10, method, [3], "smoke", steps=1_500)
        b = run_cell(tmp_path / "b", "deceptive", 10, method, [3], "smoke", steps=1_500)
        pa, pb = _progress(a[0].path), _progress(b[0].path)
        assert len(pa) > 5
        pd.testing.assert_frame_equal(pa, pb)


def test_seed_unaffected_by_its_batch_mates(tmp_path):
    alone = run_cell(tmp_path / "a", "sparse", 10, "dqn", [2], "smoke", steps=800)
    batched = run_cell(tmp_path / "b", "sparse", 10, "dqn", [0, 1, 2], "smoke", steps=800)
    # Before learning starts (200 steps) the two paths act identically; afterwards bmm and
    # mm may round differently, so compare the exploration phase exactly.
    pa, pb = _progress(alone[0].path), _progress(batched[2].path)
    early_a, early_b = pa[pa.step <= 200], pb[pb.step <= 200]
    assert len(early_a) > 0
    pd.testing.assert_frame_equal(early_a, early_b)
