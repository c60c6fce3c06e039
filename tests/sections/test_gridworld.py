
import pandas as pd
import pytest
from support import run_gridworld as run_cell

from divrepro.runs import read_learner_digest


def _progress(path):
    return pd.read_csv(path / "progress.csv").drop(columns="wall_time")


def test_same_seed_same_progress(tmp_path):
    for method in ("dqn", "noisy-dqn", "div-dqn"):
        a = run_cell(tmp_path / "a", "deceptive", 10, method, [3], "smoke", steps=1_500)
        b = run_cell(tmp_path / "b", "deceptive", 10, method, [3], "smoke", steps=1_500)
        pa, pb = _progress(a[0].path), _progress(b[0].path)
        assert len(pa) > 5
        pd.testing.assert_frame_equal(pa, pb)
        assert read_learner_digest(a[0].path) == read_learner_digest(b[0].path)


@pytest.mark.parametrize("method", ["dqn", "noisy-dqn", "div-dqn"])
def test_lone_seed_reproduces_its_row_of_a_five_seed_cell(tmp_path, method):
    """`--seed k` gives row k of a batched 5-seed cell exactly, well past learning starts
    (500 of 2,000 steps), for the first k and for k = 4, the member whose output bias fell in
    fused Adam's scalar tail before core/optim.py padded every tensor to the SIMD block."""
    batched = run_cell(tmp_path / "b", "sparse", 20, method, [0, 1, 2, 3, 4], "smoke",
                       steps=2_000)
    for k in (0, 4):
        alone = run_cell(tmp_path / f"a{k}", "sparse", 20, method, [k], "smoke", steps=2_000)
        pa, pb = _progress(alone[0].path), _progress(batched[k].path)
        assert len(pa) > 5 and pa.step.max() > 1_500
        pd.testing.assert_frame_equal(pa, pb)
        # the final networks and Adam moments too, bit for bit, and no two seeds alike
        assert read_learner_digest(alone[0].path) == read_learner_digest(batched[k].path)
    assert len({read_learner_digest(o.path) for o in batched}) == 5


def test_options_refuse_a_time_limit_below_one_step():
    from divrepro.core.errors import UserError
    from divrepro.sections.gridworld import GridworldOptions

    with pytest.raises(UserError, match="max_steps must be at least 1"):
        GridworldOptions(max_steps=0)
    assert GridworldOptions(max_steps=1).max_steps == 1


def test_presets_by_round_and_convention(monkeypatch):
    """`--preset latest` is round 2's where it has tuned the reading and time-outs, round 1's
    elsewhere; config.json records which; an untuned round 2 is one UserError."""
    from divrepro.core.errors import UserError
    from divrepro.sections import gridworld as gw

    monkeypatch.setattr(gw, "PRESETS_ROUND2", {"bootstrap": {"dqn": {"lr": 1e-3}}})
    boot = gw.GridworldOptions()
    assert (boot.preset_round, boot.preset_name) == ("round2", "round2-scaled")
    assert gw.SECTION.config("sparse-50", "dqn", 1_000, boot).lr == 1e-3
    term = gw.GridworldOptions(timeout_terminal=True)
    assert (term.preset_round, term.preset_name) == ("round1", "scaled")  # not tuned yet
    assert gw.GridworldOptions(obs="raw").preset_name == "raw"
    r1 = gw.GridworldOptions(preset="round1")
    assert gw.SECTION.config("sparse-50", "dqn", 1_000, r1).lr == gw.PRESETS["scaled"]["dqn"]["lr"]
    with pytest.raises(UserError, match="round 2 has not tuned"):
        gw.SECTION.config("sparse-50", "dqn", 1_000,
                          gw.GridworldOptions(timeout_terminal=True, preset="round2"))
    spec = gw.SECTION.run_spec("sparse-50", "dqn", 0, "paper",
                               gw.SECTION.config("sparse-50", "dqn", 1_000, boot), boot)
    assert spec["preset"] == "round2-scaled"
    from divrepro.verify import rebuild

    assert rebuild(spec)[2].preset_round == "round2"
