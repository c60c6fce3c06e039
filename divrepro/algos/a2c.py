"""The Atari A2C family (Fig. 4): config, losses and the learner; five plugs.

The training loop (rollouts of the vectorised envs, logs) is algos/a2c_trainer.py; the
diversity term's state (alpha, c, diagnostics) and the priors pi' are core/diversity_term.py.

- ``a2c``: Eq. (3), n-step returns, entropy bonus (Mnih et al. 2016; Baselines' defaults).
- ``noisy-a2c``: independent-Gaussian NoisyLinear policy and value heads, noise drawn anew for
  every rollout (Fortunato et al.'s A3C variant).
- ``curiosity-a2c``: rewards r + r^i with r^i from the ICM (icm.py) on the rollout.
- ``div-a2c-pro`` / ``div-a2c-rea``: Eq. (7), L_D = L - E_s[mean_pi' alpha alpha_pi'
  clip(D_KL(pi(s) || pi'(s)))] over the n = 5 most recent prior policies (frozen copies); each
  alpha_pi' by Eq. (9) (proactive or reactive) from P(pi'), the mean return of the episodes
  finished while pi' acted (at least five; core/diversity_term.PriorPolicies), a tie by
  ``prior_tie``; the common alpha by Eq. (8) (the paper applies both).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch
from torch.nn import functional as F

from divrepro.algos.cnn import ActorCritic, frozen_policy
from divrepro.algos.icm import ICM
from divrepro.core import rng
from divrepro.core.config import DiversityConfig, MethodConfig, check_ranges
from divrepro.core.diversity_term import DiversityTerm, PriorPolicies
from divrepro.core.precision import autocast, check_precision
from divrepro.diversity import PRIOR_TIES, argmax_target_kl, categorical_kl, clip_distance

METHODS = ("a2c", "noisy-a2c", "curiosity-a2c", "div-a2c-pro", "div-a2c-rea")
PRIOR_TARGETS = ("soft", "argmax")


@dataclass(frozen=True)
class A2CConfig(MethodConfig):
    """OpenAI Baselines' A2C defaults (16 x 5 steps as the first author's curiosity-a2c) unless
    REPRODUCE.md says otherwise."""

    methods = METHODS
    # the common alpha follows Eq. (8); each prior's weight Eq. (9) (prior_mode)
    diversity_rules = {"div-a2c-pro": "distance", "div-a2c-rea": "distance"}

    method: str = "a2c"
    total_steps: int = 10_000_000  # agent steps summed over the envs (x4 frames)
    num_envs: int = 16
    n_steps: int = 5
    lr: float = 7e-4
    rms_alpha: float = 0.99
    rms_eps: float = 1e-5
    gamma: float = 0.99
    ent_coef: float = 0.01
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    n_priors: int = 5
    prior_every: int = 100  # updates between two frozen prior policies
    performance_episodes: int = 5  # P(pi') reads at least this many (core/diversity_term.py)
    # Eq. (9) when every prior has the same P: "middle" (each counts as average: proactive 0,
    # reactive 0.5; round 1) or "worst" (each counts as the worst: weight 1 for both)
    prior_tie: str = "worst"
    div: DiversityConfig = field(
        default_factory=lambda: DiversityConfig(alpha_max=10.0, delta=0.01, clip_c=0.1))
    icm_lr: float = 1e-3
    clip_rewards: bool = True
    life_loss_terminal: bool = True
    # Eq. (7)'s pi': "soft", the prior's softmax policy, as the paper writes the KL; "argmax",
    # a one-hot of its greedy action (diversity.argmax_target_kl), as the authors' code does
    prior_target: str = "soft"
    precision: str = "fp32"  # "bf16": the policy's forward passes under autocast (precision.py)

    def __post_init__(self) -> None:
        super().__post_init__()
        check_precision(self.precision)
        check_ranges(self, positive=("num_envs", "n_steps", "rms_eps", "max_grad_norm",
                                     "n_priors", "prior_every", "performance_episodes"),
                     non_negative=("lr", "icm_lr", "ent_coef", "vf_coef"),
                     unit=("gamma", "rms_alpha"))
        if self.prior_tie not in PRIOR_TIES:
            raise ValueError(f"unknown prior tie rule {self.prior_tie!r}; choose from "
                             f"{', '.join(PRIOR_TIES)}")
        if self.prior_target not in PRIOR_TARGETS:
            raise ValueError(f"unknown prior target {self.prior_target!r}; choose from "
                             f"{', '.join(PRIOR_TARGETS)}")

    @property
    def prior_mode(self) -> str:
        """Eq. (9)'s weighting of the prior policies: proactive or reactive."""
        return "proactive" if self.method == "div-a2c-pro" else "reactive"


def nstep_returns(rewards: np.ndarray, dones: np.ndarray, last_value: np.ndarray,
                  gamma: float) -> np.ndarray:
    """G_t = r_t + gamma (1 - done_t) G_{t+1}, bootstrapped from V(s_T): (T, N) -> (T, N)."""
    out = np.zeros_like(rewards)
    g = last_value
    for t in range(len(rewards) - 1, -1, -1):
        g = rewards[t] + gamma * (1.0 - dones[t]) * g
        out[t] = g
    return out


def a2c_loss(logits: torch.Tensor, values: torch.Tensor, actions: torch.Tensor,
             returns: torch.Tensor, ent_coef: float, vf_coef: float) -> torch.Tensor:
    """Eq. (3) as a loss: -log pi(a|s) (G - V(s)) - beta H(pi) + c_v (G - V(s))^2."""
    logp = F.log_softmax(logits, dim=-1)
    adv = returns - values
    pg = -(logp.gather(1, actions[:, None]).squeeze(1) * adv.detach()).mean()
    entropy = -(logp.exp() * logp).sum(-1).mean()
    return pg - ent_coef * entropy + vf_coef * (adv ** 2).mean()


def eq7_distances(logits: torch.Tensor, prior_logits: Sequence[torch.Tensor] | torch.Tensor,
                  target: str = "soft") -> torch.Tensor:
    """Eq. (7)'s D for every prior: D_KL(pi(s) || pi'(s)), logits (B, A), n priors of (B, A)
    -> (n, B). ``target`` "argmax" replaces each pi' by a one-hot of its greedy action
    (diversity.argmax_target_kl), as the authors' code does."""
    kl = categorical_kl if target == "soft" else argmax_target_kl
    return torch.stack([kl(logits, p) for p in prior_logits])


def eq7_diversity(logits: torch.Tensor, prior_logits: list[torch.Tensor],
                  prior_alpha: np.ndarray, clip_c: float, target: str = "soft"
                  ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """E_s[mean_pi' alpha_pi' clip(D_KL(pi(s) || pi'(s)))] (Eq. 7 without the common alpha),
    the unclipped mean KL for Eq. (8), and the share of (prior, state) KLs clipped: the term
    for an agent of your own (README). logits (B, A), n priors of (B, A), prior_alpha (n,).
    The learner below computes the same through core/diversity_term.DiversityTerm."""
    kls = eq7_distances(logits, prior_logits, target)  # (n, B)
    w = torch.as_tensor(prior_alpha, dtype=kls.dtype, device=kls.device)[:, None]
    clipped_share = (kls.detach().abs() > clip_c).float().mean()
    return (w * clip_distance(kls, clip_c)).mean(), kls.detach().mean(), clipped_share


class A2CLearner:
    """The actor-critic, RMSprop, the optional ICM, and for Div-A2C the priors and the
    diversity term; :meth:`update` is one gradient step on a rollout (a2c_trainer.py)."""

    def __init__(self, cfg: A2CConfig, shape: tuple[int, ...], n_actions: int, seed: int,
                 device: torch.device) -> None:
        self.cfg, self.shape, self.device = cfg, shape, device
        with rng.torch_init(seed):  # default initialisers draw from the seed's INIT stream
            self.model = ActorCritic(shape, n_actions,
                                     noisy=cfg.method == "noisy-a2c").to(device)
            self.icm = ICM(shape, n_actions).to(device) if cfg.method == (
                "curiosity-a2c") else None
        self.opt = torch.optim.RMSprop(self.model.parameters(), lr=cfg.lr, alpha=cfg.rms_alpha,
                                       eps=cfg.rms_eps, foreach=True)
        self.icm_opt = torch.optim.Adam(self.icm.parameters(), lr=cfg.icm_lr) if self.icm else None
        self.priors = PriorPolicies(cfg.n_priors, cfg.performance_episodes, cfg.prior_mode,
                                    cfg.prior_tie)
        self.term = DiversityTerm([cfg], device)  # the common alpha of Eq. (7), by Eq. (8)
        self.updates = 0
        self._frozen: dict[int, Callable[[torch.Tensor], torch.Tensor]] = {}  # prior_logits'

    def _t(self, x: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(x, device=self.device)

    def update(self, ro: dict[str, Any], step: int) -> None:
        """One step of Eq. (3), or of Eq. (7) once priors exist, on a rollout ``ro``: obs
        (T + 1, N, ...), actions, rewards, dones, firsts (T, N), and the acting pass's logits
        and values (T N, .), whose graph the loss reuses."""
        cfg = self.cfg
        T, n = ro["actions"].shape
        obs = self._t(ro["obs"][:-1].reshape(T * n, *self.shape))
        actions = self._t(ro["actions"].reshape(-1))
        rewards = ro["rewards"]
        if self.icm is not None:
            # pairs whose successor is a new episode's first state carry no transition
            nxt = self._t(ro["obs"][1:].reshape(T * n, *self.shape))
            icm_loss, r_int, _ = self.icm(obs, nxt, actions)
            self.icm_opt.zero_grad()
            icm_loss.backward()
            self.icm_opt.step()
            r_int = r_int.cpu().numpy().reshape(T, n) * (1.0 - ro["firsts"])
            rewards = rewards + r_int
        amp = autocast(self.device, cfg.precision)
        with torch.no_grad(), amp:
            _, last_v = self.model(self._t(ro["obs"][-1]))
        last_v = last_v.float()
        returns = nstep_returns(rewards, ro["dones"], last_v.cpu().numpy(), cfg.gamma)
        logits, values = ro["logits"], ro["values"]  # pi(s_t), V(s_t) of the rollout, (T n, .)
        loss = a2c_loss(logits, values, actions, self._t(returns.reshape(-1)), cfg.ent_coef,
                        cfg.vf_coef)
        if self.term.active and len(self.priors):  # Eq. (7) with Eq. (9)'s weights
            prior_logits = self.prior_logits(obs)
            distance = eq7_distances(logits, prior_logits, cfg.prior_target)  # (n, B)
            w = torch.as_tensor(self.priors.weights(), dtype=distance.dtype,
                                device=distance.device)[:, None]
            loss = self.term.loss(loss[None], distance[None], logits, step, self.updates,
                                  weights=w[None])[0]
        self.opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(self.model.parameters(), cfg.max_grad_norm)
        self.opt.step()
        self.updates += 1
        if self.term.active and self.updates % cfg.prior_every == 0:
            self.priors.freeze(self.model)

    @torch.no_grad()
    def prior_logits(self, obs: torch.Tensor) -> torch.Tensor:
        """Every prior's logits on the rollout in one pass over the shared input: the frames
        are preprocessed once (a sixth of a Nature-CNN forward pass), then each prior runs
        its own torso and policy head (no value head): (n, B, A), float32.

        On the CPU at fp32 each prior runs as a frozen TorchScript graph (built once per
        prior): the same kernels and bits as the eager pass (tested), about a fifth faster,
        as its weights are constants. Why not one grouped convolution for all priors: at a
        rollout of 80 frames the convolutions are compute-bound (about 60 GFLOP/s of one
        EPYC core), and oneDNN's grouped kernels ran the five priors slower than five plain
        passes (REPRODUCE.md, Atari throughput)."""
        priors = self.priors.modules()
        with autocast(self.device, self.cfg.precision):
            x = self.model.torso.preprocess(obs)
            if self.device.type != "cpu" or self.cfg.precision != "fp32":
                return torch.stack([p.policy_logits(x).float() for p in priors])
        self._frozen = {id(p): self._frozen.get(id(p)) or frozen_policy(p, x) for p in priors}
        return torch.stack([self._frozen[id(p)](x) for p in priors])

    def state(self) -> dict[str, Any]:
        st = {"model": self.model.state_dict(), "opt": self.opt.state_dict(),
              **self.priors.state(), **self.term.state(), "updates": self.updates}
        if self.icm is not None:
            st["icm"], st["icm_opt"] = self.icm.state_dict(), self.icm_opt.state_dict()
        return st

    def load(self, st: dict[str, Any]) -> None:
        self.model.load_state_dict(st["model"])
        self.opt.load_state_dict(st["opt"])
        self.priors.load(st, self.model)
        self.term.load(st)
        self.updates = st["updates"]
        if self.icm is not None:
            self.icm.load_state_dict(st["icm"])
            self.icm_opt.load_state_dict(st["icm_opt"])
