"""The Atari A2C family (Fig. 4): one synchronous learner over vectorised envs, five plugs.

- ``a2c``: Eq. (3), n-step returns, entropy bonus (Mnih et al. 2016; Baselines' defaults).
- ``noisy-a2c``: independent-Gaussian NoisyLinear policy and value heads, noise drawn anew for
  every rollout (Fortunato et al.'s A3C variant).
- ``curiosity-a2c``: rewards r + r^i with r^i from the ICM (icm.py) on the rollout.
- ``div-a2c-pro`` / ``div-a2c-rea``: Eq. (7), L_D = L - E_s[mean_pi' alpha alpha_pi'
  clip(D_KL(pi(s) || pi'(s)))] over the n = 5 most recent prior policies (frozen copies); each
  alpha_pi' by Eq. (9) (proactive or reactive) from P(pi'), the mean return of the last five
  episodes finished when pi' was frozen; the common alpha by Eq. (8) (the paper applies both).
"""

from __future__ import annotations

import copy
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch.nn import functional as F

from divrepro.algos.cnn import ActorCritic
from divrepro.algos.icm import ICM
from divrepro.core import rng
from divrepro.core.config import DiversityConfig, MethodConfig
from divrepro.core.diagnostics import GRAD_EVERY, DiversityWindow, gradient_share, with_diagnostics
from divrepro.core.noisy import reset_noise
from divrepro.core.precision import autocast, check_precision
from divrepro.core.trainer import Trainer
from divrepro.diversity import (
    argmax_target_kl,
    categorical_kl,
    clip_distance,
    performance_based_alpha,
)
from divrepro.envs.atari import FRAME_SKIP, EpisodeTracker, as_batch, obs_shape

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
    performance_episodes: int = 5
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


def eq7_diversity(logits: torch.Tensor, prior_logits: list[torch.Tensor],
                  prior_alpha: np.ndarray, clip_c: float, target: str = "soft"
                  ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """E_s[mean_pi' alpha_pi' clip(D_KL(pi(s) || pi'(s)))] (Eq. 7 without the common alpha),
    the unclipped mean KL for Eq. (8), and the share of (prior, state) KLs clipped.
    logits (B, A), n priors of (B, A), prior_alpha (n,); ``target`` "argmax" replaces each
    pi' by a one-hot of its greedy action (diversity.argmax_target_kl)."""
    kl = categorical_kl if target == "soft" else argmax_target_kl
    kls = torch.stack([kl(logits, p) for p in prior_logits])  # (n, B)
    w = torch.as_tensor(prior_alpha, dtype=kls.dtype, device=kls.device)[:, None]
    clipped_share = (kls.detach().abs() > clip_c).float().mean()
    return (w * clip_distance(kls, clip_c)).mean(), kls.detach().mean(), clipped_share


class A2CTrainer(Trainer):
    columns = with_diagnostics(("step", "frames", "episode", "return", "length", "success",
                                "epsilon", "alpha", "distance", "wall_time"))

    def __init__(self, cfg: A2CConfig, make_env: Callable[[int], gym.vector.VectorEnv],
                 seed: int, device: torch.device | str = "cpu") -> None:
        super().__init__([seed], cfg.total_steps)
        self.cfg, self.seed, self.device = cfg, seed, torch.device(device)
        self.make_env = make_env
        self.env = make_env(cfg.num_envs)
        self.shape = obs_shape(self.env)
        self.n_actions = int(self.env.single_action_space.n)
        with rng.torch_init(seed):  # default initialisers draw from the seed's INIT stream
            self.model = ActorCritic(self.shape, self.n_actions,
                                     noisy=cfg.method == "noisy-a2c").to(self.device)
            self.icm = ICM(self.shape, self.n_actions).to(self.device) if cfg.method == (
                "curiosity-a2c") else None
        self.opt = torch.optim.RMSprop(self.model.parameters(), lr=cfg.lr, alpha=cfg.rms_alpha,
                                       eps=cfg.rms_eps, foreach=True)
        self.icm_opt = torch.optim.Adam(self.icm.parameters(), lr=cfg.icm_lr) if self.icm else None
        self.priors: deque[tuple[ActorCritic, float]] = deque(maxlen=cfg.n_priors)
        self.recent_returns: deque[float] = deque(maxlen=cfg.performance_episodes)
        # actions are sampled from RANDOM_ACTION; Noisy-A2C's noise from NOISE (core/rng.py)
        self.gen = rng.torch_stream(seed, rng.RANDOM_ACTION)
        self.noise_gen = rng.torch_stream(seed, rng.NOISE)
        self.alpha = float(cfg.initial_alpha(1)[0])
        self.last_distance = float("nan")
        # the diversity term's evidence (core/diagnostics.py), over the updates that have priors
        self.window = DiversityWindow(1)
        self.updates, self.episodes = 0, 0
        self._start_episodes()

    def _start_episodes(self) -> None:
        self.obs = as_batch(self.env.reset(seed=self.seed + 1000 * self.updates)[0])
        self.tracker = EpisodeTracker(self.cfg.num_envs)

    def _t(self, x: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(x, device=self.device)

    def rollout(self) -> dict[str, Any]:
        cfg, n = self.cfg, self.cfg.num_envs
        obs = np.zeros((cfg.n_steps + 1, n, *self.shape), dtype=self.obs.dtype)
        acts = np.zeros((cfg.n_steps, n), dtype=np.int64)
        rews = np.zeros((cfg.n_steps, n), dtype=np.float32)
        dones = np.zeros((cfg.n_steps, n), dtype=np.float32)
        firsts = np.zeros((cfg.n_steps, n), dtype=bool)  # obs[t + 1] starts a new episode
        # the acting forward pass keeps its graph: the update's loss reuses it (the parameters
        # do not change during a rollout), which saves a second forward pass over the batch
        logits_t, values_t = [], []
        for t in range(cfg.n_steps):
            obs[t] = self.obs
            with autocast(self.device, cfg.precision):
                logits, values = self.model(self._t(self.obs))
            logits, values = logits.float(), values.float()
            logits_t.append(logits)
            values_t.append(values)
            with torch.no_grad():
                a = torch.multinomial(F.softmax(logits, -1).cpu(), 1, generator=self.gen)
            acts[t] = a.squeeze(1).numpy()
            next_obs, reward, term, trunc, info = self.env.step(acts[t])
            done = np.logical_or(term, trunc)
            lost, ended = self.tracker.step(reward, done, info)
            rews[t] = np.sign(reward) if cfg.clip_rewards else reward
            dones[t] = done | (lost if cfg.life_loss_terminal else False)
            firsts[t] = done
            self.obs = as_batch(next_obs)
            self.step += n
            for _k, ret, length in ended:
                self._log(ret, length)
        obs[-1] = self.obs
        return {"obs": obs, "actions": acts, "rewards": rews, "dones": dones, "firsts": firsts,
                "logits": torch.cat(logits_t), "values": torch.cat(values_t)}

    def update(self, ro: dict[str, Any]) -> None:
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
        if cfg.diversity is not None and self.priors:
            with torch.no_grad(), amp:
                prior_logits = [p(obs)[0].float() for p, _ in self.priors]
            perf = np.array([perf for _, perf in self.priors])
            prior_alpha = performance_based_alpha(perf, cfg.prior_mode)  # Eq. (9)
            div, mean_kl, clipped = eq7_diversity(logits, prior_logits, prior_alpha,
                                                  cfg.div.clip_c, cfg.prior_target)
            share = None
            if self.updates % GRAD_EVERY == 0:  # at the logits, where both terms meet
                share = gradient_share(loss[None], (self.alpha * div)[None], logits)
                share = share.cpu().numpy()
            loss = loss - self.alpha * div
            self.last_distance = float(mean_kl)
            a, bounds = self.alpha, cfg.div
            self.window.add(np.array([self.last_distance]), np.array([a <= bounds.alpha_min]),
                            np.array([a >= bounds.alpha_max]), np.array([float(clipped)]), share)
            self.alpha = float(cfg.next_alpha(  # Eq. (8), bounded
                np.array([self.alpha]), np.array([self.last_distance]), self.step)[0])
        self.opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(self.model.parameters(), cfg.max_grad_norm)
        self.opt.step()
        self.updates += 1
        if cfg.diversity is not None and self.updates % cfg.prior_every == 0:
            self._freeze_prior()

    def _freeze_prior(self) -> None:
        """pi' := a frozen copy of pi, with P(pi') the mean of the last five episode returns."""
        prior = copy.deepcopy(self.model).requires_grad_(False)
        perf = float(np.mean(self.recent_returns)) if self.recent_returns else 0.0
        self.priors.append((prior, perf))

    def advance(self) -> None:
        """One rollout of every env, then one update."""
        if self.cfg.method == "noisy-a2c":
            reset_noise(self.model, self.noise_gen)
        self.update(self.rollout())

    def _log(self, ret: float, length: int) -> None:
        self.episodes += 1
        self.recent_returns.append(ret)
        self.rows[0].append({
            "step": self.step, "frames": self.step * FRAME_SKIP, "episode": self.episodes,
            "return": ret, "length": length, "success": None, "epsilon": None,
            "alpha": self.alpha if self.cfg.diversity else None,
            "distance": self.last_distance if self.cfg.diversity else None,
            **(self.window.pop(0) if self.cfg.diversity else {}),
            "wall_time": round(self.wall(), 3)})

    def seed_state(self) -> dict[str, Any]:
        """Everything but the envs' own state: a resumed run starts fresh episodes."""
        st = {"model": self.model.state_dict(), "opt": self.opt.state_dict(),
              "priors": [(p.state_dict(), perf) for p, perf in self.priors],
              "recent_returns": list(self.recent_returns), "gen": self.gen.get_state(),
              "noise_gen": self.noise_gen.get_state(),
              "alpha": self.alpha, "last_distance": self.last_distance,
              "window": self.window.state(), "episodes": self.episodes, "updates": self.updates}
        if self.icm is not None:
            st["icm"], st["icm_opt"] = self.icm.state_dict(), self.icm_opt.state_dict()
        return {"state": [st]}

    def load_seed_state(self, per_seed: dict[str, Any], shared: dict[str, Any]) -> None:
        st = per_seed["state"][0]
        self.model.load_state_dict(st["model"])
        self.opt.load_state_dict(st["opt"])
        self.priors.clear()
        for sd, perf in st["priors"]:
            prior = copy.deepcopy(self.model).requires_grad_(False)
            prior.load_state_dict(sd)
            self.priors.append((prior, perf))
        self.recent_returns = deque(st["recent_returns"], maxlen=self.cfg.performance_episodes)
        self.gen.set_state(st["gen"])
        self.noise_gen.set_state(st["noise_gen"])
        self.alpha, self.last_distance = st["alpha"], st["last_distance"]
        if "window" in st:  # checkpoints from before the diagnostics have none
            self.window.load(st["window"])
        self.episodes, self.updates = st["episodes"], st["updates"]
        if self.icm is not None:
            self.icm.load_state_dict(st["icm"])
            self.icm_opt.load_state_dict(st["icm_opt"])
        self._start_episodes()

    def close(self) -> None:
        self.env.close()
