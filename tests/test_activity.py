"""The *active* rule (activity.py) on hand-made windows."""

import numpy as np
import pandas as pd
import pytest

from divrepro.activity import active_share, cap_share, cell_activity, window_active


def test_window_active_by_hand():
    got = window_active(np.array([0.5, 0.005, 0.5, np.nan]), np.array([0.0, 0.0, 0.6, 0.0]))
    assert got.tolist() == [True, False, False, False]


def test_active_share_weights_updates_in_the_exploration_phase():
    progress = pd.DataFrame({
        "step": [100, 200, 300, 900],
        "updates": [0, 50, 150, 600],
        "grad_share": [None, 0.2, 0.001, 0.9],
        "alpha_floor_share": [None, 0.0, 0.0, 0.0],
    })
    # phase = first 30% of 1,000 steps: rows at 200 (active, 50) and 300 (inactive, 150)
    assert active_share(progress, 1_000) == pytest.approx(50 / 200)
    assert active_share(progress.drop(columns="grad_share"), 1_000) is None


def test_cap_share_weights_updates_in_the_exploration_phase():
    progress = pd.DataFrame({
        "step": [200, 300, 900], "updates": [50, 150, 600],
        "alpha_cap_share": [1.0, 0.2, 0.0],
    })
    # the phase's rows at 200 and 300: (50 x 1.0 + 150 x 0.2) / 200; the row at 900 is outside
    assert cap_share(progress, 1_000) == pytest.approx(80 / 200)
    assert cap_share(progress.drop(columns="alpha_cap_share"), 1_000) is None
    assert cap_share(progress.drop(columns="updates"), 1_000) is None


def test_cell_activity_is_the_median_seed():
    assert cell_activity([0.9, 0.2, 0.6]) == (0.6, True)
    assert cell_activity([0.9, 0.2, 0.1]) == (0.2, False)
    assert cell_activity([None]) == (None, None)
    # seeds without diagnostics beside logged ones: the logged seeds do not decide
    assert cell_activity([0.9, None, 0.8]) == (pytest.approx(0.85), None)


@pytest.mark.parametrize("members", [True, False])
def test_gradient_share_by_hand(members):
    """L = sum(a * y), alpha E[clip D] = sum(b * y): the gradients are a and b, so the share is
    |b| / (|a| + |b|) = 5 / (sqrt(2) + 5). A one-member output may lack the member axis."""
    import torch

    from divrepro.core.diagnostics import gradient_share

    y = torch.ones((1, 2, 2) if members else (2, 2), requires_grad=True)
    a = torch.tensor([[1.0, 0.0], [0.0, 1.0]])
    b = torch.tensor([[3.0, 0.0], [4.0, 0.0]])
    share = gradient_share((y * a).sum()[None], (y * b).sum()[None], y)
    assert share.tolist() == pytest.approx([5.0 / (2 ** 0.5 + 5.0)])


def test_saturation_and_pinned_flags_by_hand():
    import pandas as pd

    from divrepro.activity import cell_flags, saturated_share

    # ten episodes over 1,000 steps: the exploration phase (first 30%) is the first three
    p = pd.DataFrame({"step": [100 * k for k in range(1, 11)],
                      "saturated_share": [0.9, 0.6, 0.3] + [0.0] * 7})
    assert saturated_share(p, 1_000) == pytest.approx(0.6)
    assert saturated_share(p.drop(columns="saturated_share"), 1_000) is None
    assert cell_flags([0.6, 0.7, 0.1], [0.0, 0.0, 0.0]) == ["actor saturated"]
    assert cell_flags([0.1, 0.2, 0.9], [0.95, 0.5, 0.2]) == ["alpha pinned at its cap"]
    assert cell_flags([None, None], [None, None]) == []
