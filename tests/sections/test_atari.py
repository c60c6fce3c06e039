"""Atari section: ICM, NoisyLinear, Eq. 7 and n-step returns by hand; the frame-once replay;
every method at the smoke budget (learning CartPole is in test_atari_learning.py)."""

import json
import math

import numpy as np
import pandas as pd
import pytest
import torch
from support import atari_config, atari_dqn_config, run_atari

from divrepro.algos import a2c, a2c_trainer, dqn_trainer
from divrepro.algos.icm import ICM, forward_loss, icm_loss, intrinsic_reward, inverse_loss
from divrepro.core.frame_replay import FrameReplay
from divrepro.core.noisy import NoisyLinear, factorised_noise
from divrepro.envs.atari import EpisodeTracker, make_env
from divrepro.sections import atari as ar


def test_icm_losses_and_intrinsic_reward_by_hand():
    phi_hat = torch.tensor([[1.0, 2.0], [0.0, 0.0]])
    phi = torch.tensor([[0.0, 0.0], [3.0, 4.0]])
    assert forward_loss(phi_hat, phi).tolist() == pytest.approx([2.5, 12.5])  # (1+4)/2, 25/2
    assert intrinsic_reward(phi_hat, phi, eta=0.01).tolist() == pytest.approx([0.025, 0.125])
    logits = torch.tensor([[0.0, 0.0], [math.log(3.0), 0.0]])
    # -log softmax: ln 2 for a uniform pair; -log(3/4) for action 0 of [ln 3, 0]
    assert inverse_loss(logits, torch.tensor([1, 0])).tolist() == pytest.approx(
        [math.log(2.0), -math.log(0.75)])
    assert icm_loss(torch.tensor([1.0, 3.0]), torch.tensor([10.0, 0.0]), beta=0.2).item() == (
        pytest.approx(0.8 * 2.0 + 0.2 * 5.0))


def test_icm_module_shapes_and_detached_reward():
    icm = ICM((4, 84, 84), 6)
    obs = torch.randint(0, 255, (3, 4, 84, 84), dtype=torch.uint8)
    loss, r_int, l_fwd = icm(obs, obs.flip(0), torch.tensor([0, 1, 5]))
    assert icm.features == 288 and r_int.shape == (3,) and not r_int.requires_grad
    assert torch.allclose(r_int, 0.01 * l_fwd.detach())
    loss.backward()
    assert all(p.grad is not None for p in icm.parameters())


def test_noisy_linear_by_hand():
    assert factorised_noise(torch.tensor([4.0, -9.0, 0.0])).tolist() == [2.0, -3.0, 0.0]
    layer = NoisyLinear(2, 1, factorised=True, sigma0=0.5)
    assert layer.weight_sigma.flatten().tolist() == pytest.approx([0.5 / math.sqrt(2)] * 2)
    with torch.no_grad():
        layer.weight_mu.copy_(torch.tensor([[1.0, 2.0]]))
        layer.bias_mu.fill_(0.5)
        layer.weight_sigma.fill_(0.1)
        layer.bias_sigma.fill_(0.2)
        layer.weight_eps.copy_(torch.tensor([[1.0, -1.0]]))
        layer.bias_eps.fill_(2.0)
    x = torch.tensor([[3.0, 4.0]])
    # (1.1 * 3 + 1.9 * 4) + (0.5 + 0.4)
    assert layer(x).item() == pytest.approx(3.3 + 7.6 + 0.9)
    wide = NoisyLinear(4, 3, factorised=True)
    wide.reset_noise(torch.Generator().manual_seed(0))
    rows = wide.weight_eps / wide.bias_eps[:, None]  # eps_w = f(eps_out) f(eps_in)^T: rank one
    assert torch.allclose(rows, rows[0].expand_as(rows))
    independent = NoisyLinear(3, 2, factorised=False)
    assert independent.weight_sigma.flatten().tolist() == pytest.approx([0.017] * 6)


def test_eq7_diversity_by_hand():
    logits = torch.log(torch.tensor([[0.5, 0.5]]))
    priors = [torch.log(torch.tensor([[0.25, 0.75]])), torch.log(torch.tensor([[0.5, 0.5]]))]
    kl = 0.5 * math.log(0.5 / 0.25) + 0.5 * math.log(0.5 / 0.75)  # about 0.1438
    div, mean_kl, share = a2c.eq7_diversity(logits, priors, np.array([1.0, -1.0]), clip_c=10.0)
    assert div.item() == pytest.approx((1.0 * kl + -1.0 * 0.0) / 2)
    assert mean_kl.item() == pytest.approx(kl / 2)
    assert share.item() == 0.0
    clipped, _, share = a2c.eq7_diversity(logits, priors, np.array([1.0, 1.0]), clip_c=0.1)
    assert clipped.item() == pytest.approx(0.1 / 2)
    assert share.item() == 0.5  # the first prior's KL (0.144) is above c, the second's (0) not


def test_the_learners_term_equals_eq7_diversity():
    """Div-A2C's learner computes Eq. 7 through core/diversity_term.DiversityTerm; the pure
    eq7_diversity of README gives the same term, clipped share and mean KL."""
    from divrepro.core.diversity_term import DiversityTerm

    g = torch.Generator().manual_seed(0)
    logits = torch.randn(16, 4, generator=g, requires_grad=True)
    priors = [torch.randn(16, 4, generator=g) for _ in range(3)]
    weights = np.array([1.0, 0.0, -1.0])
    cfg = a2c.A2CConfig(method="div-a2c-pro")
    term = DiversityTerm([cfg])
    alpha = float(term.alpha[0])
    div, mean_kl, share = a2c.eq7_diversity(logits, priors, weights, cfg.div.clip_c)
    w = torch.as_tensor(weights, dtype=torch.float32)[:, None]
    base = torch.zeros(1)
    loss = term.loss(base, a2c.eq7_distances(logits, priors)[None], logits, 0, 1, w[None])
    assert loss.item() == pytest.approx(-alpha * div.item(), rel=1e-6)
    window = term.window.pop(0)
    assert window["distance_mean"] == pytest.approx(mean_kl.item(), rel=1e-6)
    assert window["clipped_share"] == pytest.approx(share.item())


def test_eq7_with_the_argmax_target_by_hand():
    """target "argmax": each prior becomes a one-hot of its greedy action, D = -log pi(a'|s).
    pi = (0.2, 0.8); prior 1 prefers action 0, prior 2 action 1."""
    logits = torch.log(torch.tensor([[0.2, 0.8]]))
    priors = [torch.log(torch.tensor([[0.9, 0.1]])), torch.log(torch.tensor([[0.3, 0.7]]))]
    div, mean_kl, _ = a2c.eq7_diversity(logits, priors, np.array([1.0, 1.0]), clip_c=10.0,
                                        target="argmax")
    d = [-math.log(0.2), -math.log(0.8)]
    assert mean_kl.item() == pytest.approx(sum(d) / 2)
    assert div.item() == pytest.approx(sum(d) / 2)
    with pytest.raises(ValueError, match="prior target"):
        a2c.A2CConfig(method="div-a2c-pro", prior_target="hard")


def test_nstep_returns_by_hand():
    r = np.array([[1.0], [0.0], [2.0]])
    d = np.array([[0.0], [1.0], [0.0]])
    out = a2c.nstep_returns(r, d, last_value=np.array([10.0]), gamma=0.5)
    assert out[:, 0].tolist() == pytest.approx([1.0 + 0.5 * 0.0, 0.0, 2.0 + 0.5 * 10.0])


def test_a2c_loss_by_hand():
    logits = torch.zeros(1, 2)  # uniform: log pi = -ln 2, entropy ln 2
    loss = a2c.a2c_loss(logits, torch.tensor([1.0]), torch.tensor([0]), torch.tensor([3.0]),
                        ent_coef=0.1, vf_coef=0.5)
    assert loss.item() == pytest.approx(math.log(2) * 2.0 - 0.1 * math.log(2) + 0.5 * 4.0)


def test_frame_replay_stores_each_frame_once_and_rebuilds_stacks():
    rb = FrameReplay(capacity=16, frame_shape=(2, 2), stack=3, n_actions=2)
    assert rb.frames.nbytes == 16 * 2 * 2  # one uint8 frame per transition
    # two episodes: frames 1, 2, 3 (done after 3), then 4, 5; the env zero-pads new episodes
    stacks = []
    for t, (value, first, done) in enumerate([(1, True, False), (2, False, False),
                                              (3, False, True), (4, True, False),
                                              (5, False, False)]):
        prev = stacks[-1] if stacks and not first else np.zeros((3, 2, 2), np.uint8)
        obs = np.concatenate([prev[1:], np.full((1, 2, 2), value, np.uint8)])
        stacks.append(obs)
        rb.add_state(obs, first)
        rb.record(action=t % 2, reward=float(t), done=done, q_prior=np.array([t, -t]))
    for idx in range(4):
        assert np.array_equal(rb._states(np.array([idx]))[0], stacks[idx])
    batch = {k: v[0].numpy() for k, v in rb.sample(np.random.default_rng(0), 64).items()}
    assert set(batch["rewards"].tolist()) <= {0.0, 1.0, 2.0, 3.0}  # never the newest slot
    for k in range(64):
        t = int(batch["rewards"][k])
        assert np.array_equal(batch["obs"][k], stacks[t])
        if t != 2:  # after the episode's end the successor is masked anyway
            assert np.array_equal(batch["next_obs"][k], stacks[t + 1])
        assert batch["q_prior"][k].tolist() == [t, -t]


def test_episode_tracker_sums_unclipped_returns_across_lives():
    tr = EpisodeTracker(1)
    lost, ended = tr.step(np.array([5.0]), np.array([False]), {"lives": np.array([3])})
    assert not lost[0] and ended == []
    lost, ended = tr.step(np.array([20.0]), np.array([False]), {"lives": np.array([2])})
    assert lost[0] and ended == []
    lost, ended = tr.step(np.array([1.0]), np.array([True]), {"lives": np.array([3])})
    assert ended == [(0, 26.0, 3)]


@pytest.mark.parametrize("method", ar.METHODS)
def test_every_method_trains_on_freeway(method, tmp_path):
    """200 agent steps: past learning starts (50) for the DQN family, two A2C updates (16 envs x
    5 steps each) with a prior frozen after the first. The smoke budget itself (500) runs in
    test_atari_cli.py."""
    out = run_atari(tmp_path, "Freeway", method, [0], "smoke", steps=200, device="cpu")
    assert out[0].status == "trained"
    progress = pd.read_csv(out[0].path / "progress.csv")
    assert list(progress.columns[:2]) == ["step", "frames"]
    result = json.loads((out[0].path / "result.json").read_text())
    assert result["steps"] == 200


def test_div_a2c_freezes_priors_keeps_the_latest_five():
    cfg = a2c.A2CConfig(method="div-a2c-pro", total_steps=8 * 5 * 30, num_envs=8, prior_every=5)
    trainer = a2c_trainer.A2CTrainer(cfg, lambda n: make_env("CartPole-v1", n), 0)
    trainer.run()
    priors = trainer.learner.priors.priors
    assert len(priors) == 5  # 30 updates, one prior every 5, the 5 most recent kept
    assert not any(p.requires_grad for prior, _ in priors for p in prior.parameters())
    assert math.isfinite(trainer.learner.term.last_distance[0])


def test_priors_logits_in_one_pass_equal_each_priors_own_forward_pass():
    """Div-A2C's priors on a rollout of frames: preprocessed once, each prior's frozen graph,
    the logits bit for bit each prior's eager forward pass, and a float input is not
    scaled in place."""
    cfg = a2c.A2CConfig(method="div-a2c-rea")
    learner = a2c.A2CLearner(cfg, (4, 84, 84), 3, 0, torch.device("cpu"))
    for k in range(3):
        with torch.no_grad():
            for p in learner.model.parameters():
                p.add_(0.01 * (k + 1))
        learner.priors.freeze(learner.model)
    frames = torch.randint(0, 256, (12, 4, 84, 84), dtype=torch.uint8)
    got = learner.prior_logits(frames)
    with torch.no_grad():
        want = torch.stack([p(frames)[0] for p in learner.priors.modules()])
    assert got.shape == (3, 12, 3) and torch.equal(got, want)
    assert not torch.equal(want[0], want[2])  # the priors really differ
    assert learner.prior_logits(frames[:5]).shape == (3, 5, 3)  # another batch size
    floats = frames.float()
    from divrepro.algos.cnn import NatureCNN
    NatureCNN.preprocess(floats)
    assert torch.equal(floats, frames.float())


@pytest.mark.parametrize(("method", "weights"), [
    ("div-a2c-pro", [1.0, 0.0, -1.0]),  # Eq. 9 proactive: toward the best prior, from the worst
    ("div-a2c-rea", [1.0, 0.5, 0.0])])  # reactive: away from the worst prior most
@pytest.mark.parametrize(("delta", "factor"), [(1e9, 1.01), (-1.0, 0.99)])
def test_div_a2c_weights_priors_by_eq9_and_moves_alpha_by_eq8(monkeypatch, method, weights,
                                                                delta, factor):
    """Priors with mean returns 0, 5 and 10: the weights handed to Eq. 7 are Eq. 9's, and the
    common alpha follows Eq. 8 exactly (E[D] < delta: x1.01 per update; above: x0.99)."""
    from dataclasses import replace

    cfg = a2c.A2CConfig(method=method, total_steps=10**6, num_envs=4, prior_every=10**6)
    cfg = replace(cfg, div=replace(cfg.div, delta=delta))
    trainer = a2c_trainer.A2CTrainer(cfg, lambda n: make_env("CartPole-v1", n), 0)
    for perf in (0.0, 5.0, 10.0):
        trainer.learner.priors.freeze(trainer.learner.model)
        trainer.learner.priors.priors[-1] = (trainer.learner.priors.priors[-1][0], perf)
    seen = []
    term = trainer.learner.term
    real = term.loss

    def spy(base_loss, distance, output, step, update, weights=None):
        seen.append(weights.flatten().tolist())  # (1, n, 1): one weight per prior
        return real(base_loss, distance, output, step, update, weights)

    monkeypatch.setattr(term, "loss", spy)
    for _ in range(3):
        trainer.learner.update(trainer.rollout(), trainer.step)
    assert seen == [weights] * 3
    alpha = trainer.learner.term.alpha[0]
    assert alpha == pytest.approx(cfg.div.alpha_init * factor ** 3, rel=1e-12)
    # the diagnostics saw the three updates (windows close at each logged episode); the
    # gradient share is sampled on the first (GRAD_EVERY), where the priors are copies of pi,
    # so the KL's gradient is (about) 0
    windows = [r for r in trainer.rows[0] if r["updates"]] + [trainer.learner.term.window.pop(0)]
    assert sum(w["updates"] for w in windows) == 3
    assert all(w["distance_mean"] > -1e-6 for w in windows if w["updates"])
    shares = [w["grad_share"] for w in windows if w["grad_share"] is not None]
    assert len(shares) == 1 and 0 <= shares[0] < 1e-3


def test_div_dqn_stores_the_acting_q_even_on_random_steps():
    """Eq. 5's Q' is the Q-values of the policy that collected the transition, on every step:
    with every action random (epsilon 1) and no update yet, each sampled q_prior is the online
    network's Q at that state (up to the batch-1 kernel's rounding), not a placeholder."""
    cfg = atari_dqn_config(method="div-dqn-dis", total_steps=60, learning_starts=10_000,
                           eps_start=1.0, eps_final=1.0, buffer_size=100)
    trainer = dqn_trainer.FrameDQNTrainer(cfg, lambda: make_env("CartPole-v1", 1), 0)
    trainer.run()
    batch = trainer.replay.sample(np.random.default_rng(0), 16)
    with torch.no_grad():
        q = trainer.learner.online(batch["obs"])
    assert (batch["q_prior"].abs() > 0).all()
    torch.testing.assert_close(batch["q_prior"], q, rtol=1e-5, atol=1e-6)


def _a2c_trainer(**fields):
    cfg = a2c.A2CConfig(total_steps=10**6, num_envs=4, prior_every=10**6, **fields)
    return a2c_trainer.A2CTrainer(cfg, lambda n: make_env("CartPole-v1", n), 0)


def test_prior_performance_reads_every_episode_that_finished_while_it_acted():
    """P(pi') (Eq. 9's input), fed through the trainer's episode log: Freeway's 16 envs end
    their games in the same step, and only the 4th of them scored (Pro seed 1 of round 1,
    whose point the old last-five rule dropped). Every episode since the previous freeze
    counts; with fewer than five since then, the last five widened to every episode that
    ended with the earliest of them; 0 before any episode ended."""
    trainer = _a2c_trainer(method="div-a2c-pro")
    priors = trainer.learner.priors
    priors.freeze(trainer.learner.model)  # nothing finished yet
    trainer.step = 65_472
    for k in range(16):
        trainer._log(1.0 if k == 3 else 0.0, 2_049)
    priors.freeze(trainer.learner.model)
    assert [perf for _, perf in priors.priors] == [0.0, 1 / 16]  # not 0: the point counts
    # no episode since: the same whole batch again, not its last five
    priors.freeze(trainer.learner.model)
    assert priors.priors[-1][1] == 1 / 16
    # two episodes since, at other steps: the last five reach into the batch, so all of it
    for step, ret in ((70_000, 3.0), (71_000, 5.0)):
        trainer.step = step
        trainer._log(ret, 2_049)
    priors.freeze(trainer.learner.model)
    assert priors.priors[-1][1] == pytest.approx((1.0 + 3.0 + 5.0) / 18)
    # exactly five since the last freeze, the earliest ending with an older episode: those
    # five only (five is enough; the batch is widened only when fewer finished)
    for k, ret in enumerate((2.0, 2.0, 2.0, 2.0, 7.0)):
        trainer.step = 71_000 if k == 0 else 75_000 + k  # the first shares the 5.0's step
        trainer._log(ret, 100)
    priors.freeze(trainer.learner.model)
    assert priors.priors[-1][1] == pytest.approx(15.0 / 5)
    # seven since the last freeze: the mean of all seven (not the max, not the last five)
    for k, ret in enumerate((1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 10.0)):
        trainer.step = 80_000 + k
        trainer._log(ret, 100)
    priors.freeze(trainer.learner.model)
    assert priors.priors[-1][1] == pytest.approx(31.0 / 7)
    # and it survives a checkpoint: a restored learner computes the same next P
    state = priors.state()
    trainer.step = 90_000
    trainer._log(2.0, 100)
    again = _a2c_trainer(method="div-a2c-pro").learner.priors
    again.load(state, trainer.learner.model)
    again.record(2.0, 90_000)
    assert again.performance() == priors.performance()


@pytest.mark.parametrize(("tie", "pro", "rea"), [("middle", 0.0, 0.5), ("worst", 1.0, 1.0)])
def test_prior_tie_rule_is_eq9_at_a_tie_and_is_recorded(tie, pro, rea):
    from divrepro.diversity import performance_based_alpha

    p = np.zeros(3)
    assert performance_based_alpha(p, "proactive", tie).tolist() == [pro] * 3
    assert performance_based_alpha(p, "reactive", tie).tolist() == [rea] * 3
    cfg = ar.SECTION.config("Freeway", "div-a2c-pro", 1_000, ar.SECTION.options())
    assert cfg.prior_tie == "worst"  # round 2's reading, in every run's config.json
    with pytest.raises(ValueError, match="tie"):
        a2c.A2CConfig(method="div-a2c-pro", prior_tie="best")


def test_div_a2c_update_pushes_the_policy_away_from_its_prior():
    """Eq. 7's sign inside the learner: from the same weights and rollout, one update with
    the term (reactive, one prior moved off pi: weight 1 by the tie rule) leaves pi farther
    from pi' in KL than the same update at alpha 0; flipping the term's sign would not."""
    from divrepro.core.config import DiversityConfig
    from divrepro.diversity import categorical_kl

    def kl_after_one_update(alpha: float) -> float:
        cfg = a2c.A2CConfig(method="div-a2c-rea", total_steps=10**6, num_envs=4,
                            prior_every=10**6,
                            div=DiversityConfig(rule="fixed", alpha_init=alpha, clip_c=10.0))
        trainer = a2c_trainer.A2CTrainer(cfg, lambda n: make_env("CartPole-v1", n), 0)
        learner = trainer.learner
        learner.priors.freeze(learner.model)
        prior = learner.priors.modules()[0]
        g = torch.Generator().manual_seed(0)
        with torch.no_grad():
            for p in prior.parameters():
                p.add_(0.3 * torch.randn(p.shape, generator=g))
        ro = trainer.rollout()
        obs = torch.as_tensor(ro["obs"][:-1].reshape(-1, *learner.shape))
        learner.update(ro, trainer.step)
        with torch.no_grad():
            return categorical_kl(learner.model(obs)[0], prior(obs)[0]).mean().item()

    assert kl_after_one_update(5.0) > kl_after_one_update(0.0) * 1.001


@pytest.mark.parametrize(("tie", "active"), [("middle", False), ("worst", True)])
def test_div_a2c_with_tied_priors_and_its_diagnostics(tie, active):
    """Eq. 9's tie rule, as on a game where no prior has scored yet (every P = 0): "middle"
    gives every proactive weight 0, so the term has no gradient (share 0); "worst" gives
    weight 1, and the term pushes."""
    trainer = _a2c_trainer(method="div-a2c-pro", prior_tie=tie)
    g = torch.Generator().manual_seed(0)
    for _ in range(2):
        trainer.learner.priors.freeze(trainer.learner.model)
        with torch.no_grad():  # moved off pi, so the KL is not 0
            for p in trainer.learner.priors.priors[-1][0].parameters():
                p.add_(0.05 * torch.randn(p.shape, generator=g))
    assert [perf for _, perf in trainer.learner.priors.priors] == [0.0, 0.0]
    trainer.learner.update(trainer.rollout(), trainer.step)
    w = trainer.learner.term.window.pop(0)
    assert w["updates"] == 1 and w["distance_mean"] > 1e-4
    assert (w["grad_share"] > 1e-3) if active else (w["grad_share"] == 0.0)



def test_div_a2c_smoke_config_uses_priors_on_atari():
    cfg = atari_config("div-a2c-pro", "smoke")
    assert cfg.prior_every == 1 and atari_config("div-a2c-pro", "paper").prior_every == 100
    trainer = a2c_trainer.A2CTrainer(cfg, lambda n: make_env("Freeway", n), 0)
    trainer.run()
    assert len(trainer.learner.priors) == cfg.n_priors
    assert math.isfinite(trainer.learner.term.last_distance[0])
    trainer.close()


def _frame_dqn(seed: int) -> dqn_trainer.FrameDQNTrainer:
    cfg = atari_dqn_config(method="noisy-dqn", total_steps=400, learning_starts=100,
                             train_freq=4, buffer_size=400)
    return dqn_trainer.FrameDQNTrainer(cfg, lambda: make_env("CartPole-v1", 1), seed)


def _noisy_a2c(seed: int) -> a2c_trainer.A2CTrainer:
    cfg = a2c.A2CConfig(method="noisy-a2c", total_steps=8 * 5 * 10, num_envs=8)
    return a2c_trainer.A2CTrainer(cfg, lambda n: make_env("CartPole-v1", n), seed)


@pytest.mark.parametrize("make", [_frame_dqn, _noisy_a2c])
def test_frame_trainers_draw_only_from_their_named_streams(make):
    """Building a trainer leaves torch's global generator as it was, and what the global
    generator holds does not change a run: every draw comes from the seed's streams."""
    torch.manual_seed(123)
    before = torch.random.get_rng_state()
    first = make(3)
    assert torch.equal(torch.random.get_rng_state(), before)
    first.run()
    torch.manual_seed(456)
    second = make(3)
    second.run()
    third = make(4)
    third.run()
    assert first.rows[0] and len(first.rows[0]) == len(second.rows[0])
    returns = [[r["return"] for r in t.rows[0]] for t in (first, second, third)]
    assert returns[0] == returns[1] and returns[0] != returns[2]


def test_bf16_runs_the_training_passes_in_bfloat16():
    """Under bf16 the update's forward passes (both families) run in bfloat16 and acting
    stays float32; a bf16 that quietly ran float32 (autocast off on the CPU) fails here."""
    def layer_dtypes(net):
        seen = []
        for m in net.modules():
            if isinstance(m, torch.nn.Linear):
                m.register_forward_hook(lambda mod, inp, out: seen.append(out.dtype))
        return seen

    cfg = atari_dqn_config(method="dqn", total_steps=150, learning_starts=100, train_freq=1,
                           buffer_size=150, precision="bf16")
    trainer = dqn_trainer.FrameDQNTrainer(cfg, lambda: make_env("CartPole-v1", 1), 0)
    seen = layer_dtypes(trainer.learner.online)
    trainer.run(until=100)  # acting only: float32
    assert seen and set(seen) == {torch.float32}
    seen.clear()
    trainer.run()  # 50 updates, each with its training forward pass under autocast
    assert torch.bfloat16 in seen
    cfg = a2c.A2CConfig(method="a2c", total_steps=8 * 5 * 2, num_envs=8, precision="bf16")
    trainer = a2c_trainer.A2CTrainer(cfg, lambda n: make_env("CartPole-v1", n), 0)
    seen = layer_dtypes(trainer.learner.model)
    trainer.run()
    assert torch.bfloat16 in seen


def test_bf16_trains_float32_weights_and_is_recorded():
    """Autocast changes the passes, not the parameters: after bf16 updates every weight, its
    gradient and Adam's moments are float32; the precision is a field of config.json."""
    cfg = atari_dqn_config(method="dqn", total_steps=300, learning_starts=100, train_freq=1,
                             buffer_size=300, precision="bf16")
    trainer = dqn_trainer.FrameDQNTrainer(cfg, lambda: make_env("CartPole-v1", 1), 0)
    before = [p.detach().clone() for p in trainer.learner.online.parameters()]
    trainer.run()
    params = list(trainer.learner.online.parameters())
    assert all(p.dtype == torch.float32 and p.grad.dtype == torch.float32 for p in params)
    assert all(m.dtype == torch.float32 for m in trainer.learner.optimizer.exp_avgs)
    assert any(not torch.equal(a, b) for a, b in zip(before, params))
    assert cfg.to_dict()["precision"] == "bf16"
    bf16 = ar.AtariOptions(precision="bf16")
    assert ar.SECTION.config("Freeway", "a2c", 1000, bf16).precision == "bf16"
    with pytest.raises(ValueError, match="precision"):
        atari_dqn_config(method="dqn", precision="fp16")
