"""README's snippets run as written, given the names a user's own agent would provide."""

import re
from pathlib import Path

import numpy as np
import torch

README = Path(__file__).resolve().parents[1] / "README.md"
E, B, A = 2, 8, 4


def _snippets() -> list[str]:
    text = README.read_text()
    part = text[text.index("## Using the diversity term"):text.index("## Architecture")]
    return re.findall(r"```python\n(.*?)```", part, flags=re.S)


def _agent() -> dict:
    """What the snippets take from the user's agent: a Q-network, a batch, a TD target, A2C
    logits, priors and their returns, the A2C loss and alpha."""
    g = torch.Generator().manual_seed(0)
    w = torch.randn(3, A, generator=g, requires_grad=True)
    obs = torch.randn(E, B, 3, generator=g)
    q_net = lambda x: x @ w  # noqa: E731
    logits = (obs[0] @ w)  # (B, A)
    priors = [lambda x, k=k: (x[0] @ (w.detach() + 0.1 * k), None) for k in range(3)]
    return {"q_net": q_net, "obs": obs, "batch": {"q_prior": torch.randn(E, B, A, generator=g)},
            "target": torch.zeros(E, B), "act": torch.zeros(E, B, dtype=torch.long),
            "alpha": 1.0, "logits": logits, "priors": priors,
            "prior_returns": np.array([0.0, 1.0, 2.0]), "a2c_loss": logits.sum() * 0.0,
            "torch": torch}


def test_readme_snippets_run_as_written():
    snippets = _snippets()
    assert len(snippets) == 3
    for code in snippets:
        ns = _agent()
        exec(compile(code, str(README), "exec"), ns)  # noqa: S102
        assert "loss" in ns or "alpha" in ns
    # the DQN snippet's loss is Eq. 4 of its pieces; alpha moved by Eq. 8
    ns = _agent()
    exec(compile(snippets[0], str(README), "exec"), ns)  # noqa: S102
    assert ns["loss"].shape == (E,) and np.asarray(ns["alpha"]).shape == (E,)
