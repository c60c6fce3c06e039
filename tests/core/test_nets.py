import numpy as np
import pytest
import torch
from torch import nn

from divrepro.algos.dqn import DQNConfig, DQNLearner
from divrepro.core.config import DiversityConfig
from divrepro.core.nets import EnsembleMLP, seed_generators
from divrepro.core.noisy import EnsembleNoisyLinear, factorised_noise


def test_member_matches_a_plain_torch_mlp():
    net = EnsembleMLP([2, 8, 8, 4], seed_generators([0, 1, 2], 0))
    x = torch.randn(3, 5, 2)
    out = net(x)
    for k in range(3):
        ref = nn.Sequential(nn.Linear(2, 8), nn.ReLU(), nn.Linear(8, 8), nn.ReLU(),
                            nn.Linear(8, 4))
        with torch.no_grad():
            for lin, layer in zip([ref[0], ref[2], ref[4]], net.layers):
                lin.weight.copy_(layer.weight[k].T)
                lin.bias.copy_(layer.bias[k, 0])
        torch.testing.assert_close(out[k], ref(x[k]))


def test_members_depend_only_on_their_seed():
    a = EnsembleMLP([2, 8, 4], seed_generators([3, 7], 0))
    b = EnsembleMLP([2, 8, 4], seed_generators([7], 0))
    torch.testing.assert_close(a.layers[0].weight[1], b.layers[0].weight[0])
    assert not torch.equal(a.layers[0].weight[0], a.layers[0].weight[1])


def test_noisy_linear_noise_shapes_and_reset():
    layer = EnsembleNoisyLinear(3, 2, seed_generators([0, 1], 0), sigma0=0.5)
    assert layer.weight_mu.shape == (2, 3, 2) and layer.weight_sigma.shape == (2, 3, 2)
    assert layer.noise_dim == 5
    assert torch.all(layer.weight_sigma == 0.5 / np.sqrt(3))
    x = torch.randn(2, 4, 3)
    mean_out = torch.baddbmm(layer.bias_mu, x, layer.weight_mu)
    torch.testing.assert_close(layer(x), mean_out)  # zero noise until set
    raw = torch.randn(2, 5)
    layer.set_noise(raw)
    assert layer.eps_in.shape == (2, 3) and layer.eps_out.shape == (2, 2)
    torch.testing.assert_close(layer.eps_in, factorised_noise(raw[:, :3]))
    w = layer.weight_mu + layer.weight_sigma * (layer.eps_in[:, :, None] * layer.eps_out[:, None])
    b = layer.bias_mu + layer.bias_sigma * layer.eps_out[:, None]
    torch.testing.assert_close(layer(x), torch.baddbmm(b, x, w))
    layer.set_noise(torch.randn(2, 5))
    assert not torch.allclose(layer(x), torch.baddbmm(b, x, w))  # new noise, new output


def test_factorised_noise_by_hand():
    assert factorised_noise(torch.tensor([-4.0, 0.0, 9.0])).tolist() == [-2.0, 0.0, 3.0]


def _batch(e: int, b: int = 16, seed: int = 0) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    return {
        "obs": torch.rand(e, b, 2, generator=g) * 2 - 1,
        "next_obs": torch.rand(e, b, 2, generator=g) * 2 - 1,
        "actions": torch.randint(0, 4, (e, b), generator=g),
        "rewards": (torch.rand(e, b, generator=g) < 0.2).float(),
        "terminated": (torch.rand(e, b, generator=g) < 0.2).float(),
        "q_prior": torch.randn(e, b, 4, generator=g) * 0.3,
    }


def _learner(cfg: DQNConfig, seeds: list[int]) -> DQNLearner:
    gens = seed_generators(seeds, 4)
    return DQNLearner(cfg, len(seeds),
                      lambda: EnsembleMLP([2, 64, 64, 4], gens, noisy=cfg.noisy), ensemble=True)


@pytest.mark.parametrize("method", ["dqn", "noisy-dqn", "div-dqn", "div-dqn-linear"])
def test_ensemble_update_equals_single_network_updates(method):
    """Every seed of a batch is bit-identical to its solo run (optim.py's min_block)."""
    seeds = [0, 1, 2, 3, 4]
    cfg = DQNConfig(method=method, div=DiversityConfig(delta=0.0))
    ensemble = _learner(cfg, seeds)
    singles = [_learner(cfg, [s]) for s in seeds]
    noise_dim = ensemble.online.noise_dim
    for step in range(40):
        batch = _batch(len(seeds), seed=step)
        noise = (np.random.default_rng(step).standard_normal((len(seeds), 3, noise_dim))
                 .astype(np.float32) if cfg.noisy else None)
        for k, learner in [(None, ensemble), *enumerate(singles)]:
            part = slice(None) if k is None else slice(k, k + 1)
            if noise is not None:
                learner.online.set_noise(torch.from_numpy(noise[part, 1]))
                learner.target.set_noise(torch.from_numpy(noise[part, 2]))
            learner.update({key: v[part] for key, v in batch.items()}, step)
    for k, single in enumerate(singles):
        for (name, p_e), p_s in zip(ensemble.online.named_parameters(),
                                    single.online.parameters()):
            assert torch.equal(p_e[k : k + 1], p_s), name
        assert ensemble.term.alpha[k] == single.term.alpha[0]


@pytest.mark.parametrize("delta, factor", [(1e9, 1.01), (0.0, 0.99)])
def test_div_dqn_alpha_follows_eq8_exactly(delta, factor):
    """Eq. (8): alpha x1.01 while E[D] <= delta, x0.99 above it (D > 0 here), each update."""
    cfg = DQNConfig(method="div-dqn", div=DiversityConfig(delta=delta, alpha_max=1e6))
    learner = _learner(cfg, [0, 1])
    for step in range(5):
        learner.update(_batch(2, seed=step), step)
        assert np.all(learner.term.last_distance > 0)
        np.testing.assert_allclose(learner.term.alpha, factor ** (step + 1), rtol=1e-12)


def test_lean_adam_matches_torch_adam():
    from divrepro.core.optim import LeanAdam

    torch.manual_seed(0)
    a = nn.Linear(3, 2)
    b = nn.Linear(3, 2)
    b.load_state_dict(a.state_dict())
    opt_a = torch.optim.Adam(a.parameters(), lr=1e-2)
    opt_b = LeanAdam(list(b.parameters()), lr=1e-2)
    for _ in range(5):
        x = torch.randn(4, 3)
        for net, opt in ((a, opt_a), (b, opt_b)):
            opt.zero_grad()
            (net(x) ** 2).sum().backward()
            opt.step()
    for pa, pb in zip(a.parameters(), b.parameters()):
        torch.testing.assert_close(pa, pb)


def test_div_dqn_update_pushes_q_away_from_the_prior_q():
    """Eq. 5's sign inside the learner: from the same weights and batch, one update with a
    large alpha raises KL(softmax Q || softmax Q') and more than the update without it."""
    from divrepro.diversity import softmax_policy_kl

    def ratio(alpha: float) -> float:
        div = DiversityConfig(rule="fixed", alpha_init=alpha, alpha_max=1e6, clip_c=10.0)
        learner = _learner(DQNConfig(method="div-dqn", div=div), [0])
        batch = _batch(1, b=64, seed=1)

        def kl() -> float:
            with torch.no_grad():
                q = learner.online(batch["obs"])
                return float(softmax_policy_kl(q, batch["q_prior"]).mean())

        before = kl()
        learner.update(batch, 0)
        return kl() / before

    pushed, plain = ratio(100.0), ratio(0.0)
    assert pushed > 1.02 and pushed > plain + 0.02, (pushed, plain)  # measured 1.033 vs 0.999


def test_div_dqn_clips_at_c_so_a_term_above_c_has_no_gradient():
    """Sec. 3.4 inside the learner: with c below every sample's D the clipped term is the
    constant c, so the update equals DQN's from the same weights and batch, and the window
    records every sample clipped; with c above them the update differs."""
    batch = _batch(2, b=32, seed=3)

    def updated(method: str, clip_c: float) -> tuple[list[torch.Tensor], dict]:
        div = DiversityConfig(rule="fixed", alpha_init=50.0, alpha_max=100.0, clip_c=clip_c)
        learner = _learner(DQNConfig(method=method, div=div), [0, 1])
        learner.update(batch, 0)
        return [p.detach().clone() for p in learner.online.parameters()], learner.term.window

    plain, _ = updated("dqn", 1e-9)
    clipped, window = updated("div-dqn", 1e-9)
    assert all(torch.equal(a, b) for a, b in zip(plain, clipped))
    assert window.pop(0)["clipped_share"] == 1.0
    free, window = updated("div-dqn", 10.0)
    assert not all(torch.equal(a, b) for a, b in zip(plain, free))
    assert window.pop(0)["clipped_share"] == 0.0


def test_frame_dqn_alpha_follows_eq8_inside_the_atari_learner():
    """The single-network path (Atari, CartPole here) applies Eq. 8 once per update."""
    from dataclasses import replace

    from support import atari_dqn_config

    from divrepro.algos.dqn_trainer import FrameDQNTrainer
    from divrepro.envs.atari import make_env

    cfg = atari_dqn_config(method="div-dqn-dis", total_steps=300, learning_starts=100,
                           buffer_size=300, train_freq=4)
    cfg = replace(cfg, div=replace(cfg.div, delta=1e9, alpha_init=1.0, alpha_max=1e6))
    trainer = FrameDQNTrainer(cfg, lambda: make_env("CartPole-v1", 1), 0)
    trainer.run()
    n = trainer.learner.updates
    assert n == 50  # steps 100, 104, ..., 296
    np.testing.assert_allclose(trainer.learner.term.alpha, [1.01 ** n], rtol=1e-12)
