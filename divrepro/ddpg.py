"""DDPG with plug-in exploration: OU action noise, parameter noise, and diversity (Div-DDPG).

One learner for E seeds at once (E = 1 is the single-seed path), as dqn.py. Methods:
- ``ddpg-ou``: Eq. (2) actor, OU noise on actions (Lillicrap et al. 2016).
- ``ddpg-param``: adaptive parameter-space noise on a layer-normalised actor (Plappert et al.).
- ``ddpg-div-dis`` / ``ddpg-div-linear``: Eq. (6), L = -Q(s, pi(s)) - alpha clip(MSE(pi(s), a')),
  with a' the action stored in the replay, alpha by Eq. (8) or linearly; no action noise.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from divrepro import rng
from divrepro.diversity import (
    action_mse,
    clip_distance,
    distance_based_alpha,
    diversity_loss,
    linear_alpha,
)
from divrepro.nets import EnsembleMLP, seed_generators
from divrepro.optim import LeanAdam
from divrepro.replay import EnsembleReplay

METHODS = ("ddpg-ou", "ddpg-param", "ddpg-div-linear", "ddpg-div-dis")


@dataclass(frozen=True)
class DDPGConfig:
    """Defaults are OpenAI Baselines' DDPG (FACTS.md) unless REPRODUCE.md says otherwise."""

    method: str = "ddpg-ou"
    total_steps: int = 100_000
    hidden: tuple[int, ...] = (64, 64)
    actor_lr: float = 1e-4
    critic_lr: float = 1e-3
    gamma: float = 0.99
    tau: float = 0.01
    batch_size: int = 64
    buffer_size: int = 1_000_000
    learning_starts: int = 1_000
    ou_sigma: float = 0.2
    ou_theta: float = 0.15
    ou_dt: float = 1e-2
    param_sigma_init: float = 0.2
    param_delta: float = 0.2
    param_adapt_every: int = 50
    alpha_init: float = 1.0
    alpha_min: float = 1e-3
    alpha_max: float = 100.0
    delta: float = 0.04
    clip_c: float = 0.5
    alpha_decay_fraction: float = 1.0

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"unknown method {self.method!r}; choose from {', '.join(METHODS)}")

    @property
    def diversity(self) -> str | None:
        return {"ddpg-div-dis": "distance", "ddpg-div-linear": "linear"}.get(self.method)

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["hidden"] = list(self.hidden)
        return d


def ou_step(x: np.ndarray, theta: float, sigma: float, dt: float, normal: np.ndarray) -> np.ndarray:
    """One Ornstein-Uhlenbeck step towards 0: x + theta (0 - x) dt + sigma sqrt(dt) N(0, 1)."""
    return x - theta * x * dt + sigma * math.sqrt(dt) * normal


def adapt_param_sigma(sigma: np.ndarray, distance: np.ndarray, delta: float) -> np.ndarray:
    """Adaptive parameter noise (Plappert et al. 2018): x1.01 if d <= delta, else /1.01."""
    return np.where(np.asarray(distance) <= delta, sigma * 1.01, sigma / 1.01)


def action_rms_distance(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """sqrt(mean((a - b)^2)) over batch and action dims: (E, B, A) x2 -> (E,)."""
    return ((a - b) ** 2).mean(dim=(1, 2)).sqrt()


def critic_loss(q: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """E[(y - Q(s, a))^2] with y = r + gamma Q'(s', pi'(s')) (Sec. 2.2). (E, B) -> (E,)."""
    return ((target - q) ** 2).mean(dim=-1)


def actor_loss(q_pi: torch.Tensor) -> torch.Tensor:
    """L_actor = -E_s[Q(s, pi(s))] (Eq. 2). (E, B) -> (E,)."""
    return -q_pi.mean(dim=-1)


class DDPGLearner:
    """Actor, critic, their targets, optimisers, and per-seed alpha / parameter-noise sigma."""

    def __init__(self, cfg: DDPGConfig, seeds: list[int], obs_dim: int, act_dim: int,
                 act_scale: float) -> None:
        self.cfg, self.n, self.act_scale = cfg, len(seeds), act_scale
        ln = cfg.method == "ddpg-param"
        a_sizes, c_sizes = [obs_dim, *cfg.hidden, act_dim], [obs_dim + act_dim, *cfg.hidden, 1]
        ga, gc = seed_generators(seeds, rng.INIT), seed_generators(seeds, rng.INIT + 100)
        self.actor = EnsembleMLP(a_sizes, ga, layer_norm=ln)
        self.actor_target = EnsembleMLP(a_sizes, ga, layer_norm=ln)
        self.perturbed = EnsembleMLP(a_sizes, ga, layer_norm=ln)
        self.critic = EnsembleMLP(c_sizes, gc, layer_norm=ln)
        self.critic_target = EnsembleMLP(c_sizes, gc, layer_norm=ln)
        for net, src in ((self.actor_target, self.actor), (self.critic_target, self.critic),
                         (self.perturbed, self.actor)):
            net.load_state_dict(src.state_dict())
            net.requires_grad_(False)
        self.actor_opt = LeanAdam(list(self.actor.parameters()), lr=cfg.actor_lr)
        self.critic_opt = LeanAdam(list(self.critic.parameters()), lr=cfg.critic_lr)
        self.alpha = np.full(self.n, cfg.alpha_init if cfg.diversity else 0.0)
        self.param_sigma = np.full(self.n, cfg.param_sigma_init)
        self.last_distance = np.full(self.n, np.nan)

    def pi(self, net: EnsembleMLP, obs: torch.Tensor) -> torch.Tensor:
        return torch.tanh(net(obs)) * self.act_scale

    def q(self, net: EnsembleMLP, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        return net(torch.cat([obs, act], dim=-1)).squeeze(-1)

    @torch.no_grad()
    def act(self, obs: np.ndarray, perturbed: bool) -> np.ndarray:
        x = torch.from_numpy(obs).unsqueeze(1)
        return self.pi(self.perturbed if perturbed else self.actor, x).squeeze(1).numpy()

    @torch.no_grad()
    def perturb(self, members: np.ndarray, normals: list[np.ndarray]) -> None:
        """Perturbed actor for ``members``: theta + sigma_k N(0, I), one flat draw per member."""
        for k, z in zip(members, normals):
            start = 0
            for p_src, p_dst in zip(self.actor.parameters(), self.perturbed.parameters()):
                size = p_src[k].numel()
                noise = torch.from_numpy(z[start : start + size]).view_as(p_src[k])
                p_dst[k] = p_src[k] + float(self.param_sigma[k]) * noise
                start += size

    @property
    def actor_param_count(self) -> int:
        return sum(p[0].numel() for p in self.actor.parameters())

    def update(self, batch: dict[str, torch.Tensor], step: int) -> None:
        cfg = self.cfg
        with torch.no_grad():
            q_next = self.q(self.critic_target, batch["next_obs"],
                            self.pi(self.actor_target, batch["next_obs"]))
            y = batch["rewards"] + cfg.gamma * (1.0 - batch["terminated"]) * q_next
        loss_c = critic_loss(self.q(self.critic, batch["obs"], batch["actions"]), y)
        self.critic_opt.zero_grad()
        loss_c.sum().backward()
        self.critic_opt.step()

        pi = self.pi(self.actor, batch["obs"])
        loss_a = actor_loss(self.q(self.critic, batch["obs"], pi))
        if cfg.diversity is not None:
            distance = action_mse(pi, batch["actions"])  # prior actions a' from the replay
            alpha = torch.from_numpy(self.alpha.astype(np.float32))
            loss_a = diversity_loss(loss_a, clip_distance(distance, cfg.clip_c), alpha)
            mean_distance = distance.detach().mean(dim=-1).numpy().astype(np.float64)
            self.last_distance = mean_distance
            if cfg.diversity == "distance":
                self.alpha = np.clip(distance_based_alpha(self.alpha, mean_distance, cfg.delta),
                                     cfg.alpha_min, cfg.alpha_max)
            else:
                decay = int(cfg.alpha_decay_fraction * cfg.total_steps)
                self.alpha = np.full(self.n, linear_alpha(step, cfg.alpha_init, decay))
        self.actor_opt.zero_grad()
        loss_a.sum().backward()
        self.actor_opt.step()
        self._soft_update()

    @torch.no_grad()
    def adapt_param_noise(self, obs: torch.Tensor) -> None:
        d = action_rms_distance(self.pi(self.perturbed, obs), self.pi(self.actor, obs))
        self.last_distance = d.numpy().astype(np.float64)
        self.param_sigma = adapt_param_sigma(self.param_sigma, self.last_distance,
                                             self.cfg.param_delta)

    @torch.no_grad()
    def _soft_update(self) -> None:
        tau = self.cfg.tau
        for net, tgt in ((self.actor, self.actor_target), (self.critic, self.critic_target)):
            torch._foreach_lerp_(list(tgt.parameters()), list(net.parameters()), tau)


def train_ddpg(
    cfg: DDPGConfig,
    make_env: Callable[[], gym.Env],
    seeds: list[int],
    on_steps: Callable[[int], None] | None = None,
    report_every: int = 1000,
) -> list[list[dict[str, Any]]]:
    """Train one DDPG variant on E = len(seeds) copies of ``make_env()``; rows per seed."""
    envs = [make_env() for _ in seeds]
    space = envs[0].action_space
    obs_dim, act_dim = envs[0].observation_space.shape[0], space.shape[0]
    learner = DDPGLearner(cfg, seeds, obs_dim, act_dim, float(np.max(space.high)))
    replay = EnsembleReplay(len(seeds), min(cfg.buffer_size, cfg.total_steps), obs_dim,
                            action_dim=act_dim)
    replay_draws = rng.SeedStreams(seeds, rng.REPLAY, (cfg.batch_size,))
    ou_draws = rng.SeedStreams(seeds, rng.NOISE, (act_dim,), kind="normal")
    perturb_rngs = [np.random.default_rng([s, rng.NOISE + 10]) for s in seeds]
    obs = np.stack([e.reset(seed=s)[0] for e, s in zip(envs, seeds)]).astype(np.float32)
    for e, s in zip(envs, seeds):
        e.action_space.seed(s)
    n = len(seeds)
    ou = np.zeros((n, act_dim))
    rows: list[list[dict[str, Any]]] = [[] for _ in seeds]
    ep_ret, ep_len, ep_hits = np.zeros(n), np.zeros(n, dtype=np.int64), np.zeros(n, dtype=bool)
    episodes = np.zeros(n, dtype=np.int64)
    param = cfg.method == "ddpg-param"
    all_members = np.arange(n)
    if param:
        learner.perturb(all_members, [r.standard_normal(learner.actor_param_count,
                                                        dtype=np.float32) for r in perturb_rngs])
    start = time.perf_counter()
    for step in range(cfg.total_steps):
        actions = learner.act(obs, perturbed=param)
        if cfg.method == "ddpg-ou":
            ou = ou_step(ou, cfg.ou_theta, cfg.ou_sigma, cfg.ou_dt, ou_draws.next())
            actions = actions + ou
        actions = np.clip(actions, space.low, space.high).astype(np.float32)
        results = [e.step(a) for e, a in zip(envs, actions)]
        next_obs = np.stack([r[0] for r in results]).astype(np.float32)
        reward = np.array([r[1] for r in results], dtype=np.float64)
        term = np.array([r[2] for r in results])
        trunc = np.array([r[3] for r in results])
        replay.add(obs, actions, reward, next_obs, term)
        ep_ret += reward
        ep_len += 1
        ep_hits |= reward > 0
        done = term | trunc
        obs = next_obs
        if done.any():
            wall = round(time.perf_counter() - start, 3)
            for k in np.flatnonzero(done):
                episodes[k] += 1
                rows[k].append({
                    "step": step + 1, "episode": int(episodes[k]), "return": float(ep_ret[k]),
                    "length": int(ep_len[k]), "success": int(ep_hits[k]), "epsilon": None,
                    "alpha": float(learner.alpha[k]) if cfg.diversity else None,
                    "distance": (float(learner.last_distance[k])
                                 if cfg.diversity or param else None),
                    "wall_time": wall,
                })
                obs[k] = envs[k].reset()[0]
                ou[k] = 0.0
            ep_ret[done], ep_len[done], ep_hits[done] = 0.0, 0, False
            if param:
                idx = np.flatnonzero(done)
                learner.perturb(idx, [perturb_rngs[k].standard_normal(
                    learner.actor_param_count, dtype=np.float32) for k in idx])
        if step >= cfg.learning_starts:
            batch = replay.sample(replay_draws.next())
            learner.update(batch, step)
            if param and step % cfg.param_adapt_every == 0:
                learner.adapt_param_noise(batch["obs"])
        if on_steps is not None and (step + 1) % report_every == 0:
            on_steps(report_every)
    for e in envs:
        e.close()
    return rows
