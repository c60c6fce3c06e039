"""DDPG with plug-in exploration: OU action noise, parameter noise, and diversity (Div-DDPG).

One learner for E seeds at once (E = 1 is the single-seed path), as dqn.py. Methods:
- ``ddpg-ou``: Eq. (2) actor, OU noise on actions (Lillicrap et al. 2016).
- ``ddpg-param``: adaptive parameter-space noise on a layer-normalised actor (Plappert et al.).
- ``ddpg-div-dis`` / ``ddpg-div-linear``: Eq. (6), L = -Q(s, pi(s)) - alpha clip(MSE(pi(s), a')),
  with a' the action stored in the replay, alpha by Eq. (8) or linearly; no action noise.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from divrepro import rng
from divrepro.config import MethodConfig
from divrepro.diversity import (
    action_mse,
    clip_distance,
    diversity_loss,
    scheduled_alpha,
)
from divrepro.nets import EnsembleMLP, seed_generators
from divrepro.optim import LeanAdam
from divrepro.replay import EnsembleReplay

METHODS = ("ddpg-ou", "ddpg-param", "ddpg-div-linear", "ddpg-div-dis")


@dataclass(frozen=True)
class DDPGConfig(MethodConfig):
    """Defaults are OpenAI Baselines' DDPG (FACTS.md) unless REPRODUCE.md says otherwise."""

    methods = METHODS
    diversity_rules = {"ddpg-div-dis": "distance", "ddpg-div-linear": "linear"}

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
                 act_scale: float, device: torch.device | str = "cpu") -> None:
        self.cfg, self.n, self.act_scale = cfg, len(seeds), act_scale
        self.device = torch.device(device)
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
        for net in (self.actor, self.actor_target, self.perturbed, self.critic,
                    self.critic_target):
            net.to(self.device)  # initialised on the CPU, so every device gets the same weights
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
        x = torch.from_numpy(obs).unsqueeze(1).to(self.device)
        return self.pi(self.perturbed if perturbed else self.actor, x).squeeze(1).cpu().numpy()

    @torch.no_grad()
    def perturb(self, members: np.ndarray, normals: list[np.ndarray]) -> None:
        """Perturbed actor for ``members``: theta + sigma_k N(0, I), one flat draw per member."""
        for k, z in zip(members, normals):
            start = 0
            for p_src, p_dst in zip(self.actor.parameters(), self.perturbed.parameters()):
                size = p_src[k].numel()
                noise = torch.from_numpy(z[start : start + size]).to(self.device).view_as(p_src[k])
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
            alpha = torch.from_numpy(self.alpha.astype(np.float32)).to(self.device)
            loss_a = diversity_loss(loss_a, clip_distance(distance, cfg.clip_c), alpha)
            mean_distance = distance.detach().mean(dim=-1).cpu().numpy().astype(np.float64)
            self.last_distance = mean_distance
            self.alpha = scheduled_alpha(
                cfg.diversity, self.alpha, mean_distance, step, delta=cfg.delta,
                alpha_min=cfg.alpha_min, alpha_max=cfg.alpha_max, alpha_init=cfg.alpha_init,
                decay_steps=int(cfg.alpha_decay_fraction * cfg.total_steps))
        self.actor_opt.zero_grad()
        loss_a.sum().backward()
        self.actor_opt.step()
        self._soft_update()

    @torch.no_grad()
    def adapt_param_noise(self, obs: torch.Tensor) -> None:
        d = action_rms_distance(self.pi(self.perturbed, obs), self.pi(self.actor, obs))
        self.last_distance = d.cpu().numpy().astype(np.float64)
        self.param_sigma = adapt_param_sigma(self.param_sigma, self.last_distance,
                                             self.cfg.param_delta)

    @torch.no_grad()
    def _soft_update(self) -> None:
        tau = self.cfg.tau
        for net, tgt in ((self.actor, self.actor_target), (self.critic, self.critic_target)):
            torch._foreach_lerp_(list(tgt.parameters()), list(net.parameters()), tau)


def _time_limit(env: gym.Env) -> Any:
    w = env
    while not hasattr(w, "_elapsed_steps") and hasattr(w, "env"):
        w = w.env
    return w


def env_state(env: gym.Env) -> dict[str, Any]:
    """What a MuJoCo (or classic-control) env needs to continue exactly: physics, clock, RNG."""
    u = env.unwrapped
    out: dict[str, Any] = {"elapsed": getattr(_time_limit(env), "_elapsed_steps", None),
                           "rng": u.np_random.bit_generator.state}
    if hasattr(u, "model") and hasattr(u, "data"):
        import mujoco

        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        phys = np.empty(mujoco.mj_stateSize(u.model, spec))
        mujoco.mj_getState(u.model, u.data, phys, spec)
        out["physics"] = phys
        if hasattr(u, "task_state"):
            out["task"] = u.task_state()
    elif hasattr(u, "state"):
        out["state"] = np.array(u.state, copy=True)
        out["last_u"] = getattr(u, "last_u", None)
    else:
        raise TypeError(f"cannot checkpoint {type(u).__name__}: not a MuJoCo env")
    return out


def load_env_state(env: gym.Env, st: dict[str, Any]) -> None:
    u = env.unwrapped
    if st["elapsed"] is not None:
        _time_limit(env)._elapsed_steps = st["elapsed"]
    u.np_random.bit_generator.state = st["rng"]
    if "physics" in st:
        import mujoco

        mujoco.mj_setState(u.model, u.data, st["physics"], mujoco.mjtState.mjSTATE_INTEGRATION)
        mujoco.mj_forward(u.model, u.data)
        if "task" in st:
            u.load_task_state(st["task"])
    else:
        u.state = np.array(st["state"], copy=True)
        u.last_u = st["last_u"]


class DDPGTrainer:
    """The DDPG training loop for E = len(seeds) copies of ``make_env()``, resumable."""

    def __init__(self, cfg: DDPGConfig, make_env: Callable[[], gym.Env], seeds: list[int],
                 device: torch.device | str = "cpu") -> None:
        self.cfg, self.seeds = cfg, seeds
        self.envs = [make_env() for _ in seeds]
        self.space = space = self.envs[0].action_space
        obs_dim, act_dim = self.envs[0].observation_space.shape[0], space.shape[0]
        n = len(seeds)
        self.learner = DDPGLearner(cfg, seeds, obs_dim, act_dim, float(np.max(space.high)),
                                   device)
        self.replay = EnsembleReplay(n, min(cfg.buffer_size, cfg.total_steps), obs_dim,
                                     action_dim=act_dim)
        self.streams = {"replay": rng.SeedStreams(seeds, rng.REPLAY, (cfg.batch_size,)),
                        "ou": rng.SeedStreams(seeds, rng.NOISE, (act_dim,), kind="normal")}
        self.perturb_rngs = [np.random.default_rng([s, rng.NOISE + 10]) for s in seeds]
        self.obs = np.stack([e.reset(seed=s)[0] for e, s in zip(self.envs, seeds)]).astype(
            np.float32)
        self.ou = np.zeros((n, act_dim))
        self.rows: list[list[dict[str, Any]]] = [[] for _ in seeds]
        self.ep_ret, self.ep_len = np.zeros(n), np.zeros(n, dtype=np.int64)
        self.ep_hits = np.zeros(n, dtype=bool)
        self.episodes = np.zeros(n, dtype=np.int64)
        self.param = cfg.method == "ddpg-param"
        self.step, self.elapsed = 0, 0.0
        if self.param:
            self._perturb(np.arange(n))

    @property
    def finished(self) -> bool:
        return self.step >= self.cfg.total_steps

    def _perturb(self, members: np.ndarray) -> None:
        count = self.learner.actor_param_count
        self.learner.perturb(members, [self.perturb_rngs[k].standard_normal(count, dtype=np.float32)
                                       for k in members])

    def run(self, until: int | None = None, on_steps: Callable[[int], None] | None = None,
            report_every: int = 1000, should_stop: Callable[[], bool] | None = None) -> None:
        cfg, learner, replay, space = self.cfg, self.learner, self.replay, self.space
        end = cfg.total_steps if until is None else min(until, cfg.total_steps)
        started = time.perf_counter() - self.elapsed
        reported = self.step
        for step in range(self.step, end):
            actions = learner.act(self.obs, perturbed=self.param)
            if cfg.method == "ddpg-ou":
                self.ou = ou_step(self.ou, cfg.ou_theta, cfg.ou_sigma, cfg.ou_dt,
                                  self.streams["ou"].next())
                actions = actions + self.ou
            actions = np.clip(actions, space.low, space.high).astype(np.float32)
            results = [e.step(a) for e, a in zip(self.envs, actions)]
            next_obs = np.stack([r[0] for r in results]).astype(np.float32)
            reward = np.array([r[1] for r in results], dtype=np.float64)
            term = np.array([r[2] for r in results])
            done = term | np.array([r[3] for r in results])
            replay.add(self.obs, actions, reward, next_obs, term)
            self.ep_ret += reward
            self.ep_len += 1
            self.ep_hits |= reward > 0
            self.obs = next_obs
            if done.any():
                self._end_episodes(step, done, time.perf_counter() - started)
            if step >= cfg.learning_starts:
                batch = replay.sample(self.streams["replay"].next())
                if learner.device.type != "cpu":
                    batch = {k: v.to(learner.device, non_blocking=True) for k, v in batch.items()}
                learner.update(batch, step)
                if self.param and step % cfg.param_adapt_every == 0:
                    learner.adapt_param_noise(batch["obs"])
            self.step = step + 1
            if on_steps is not None and self.step % report_every == 0:
                on_steps(self.step - reported)
                reported = self.step
            if should_stop is not None and should_stop():
                break
        self.elapsed = time.perf_counter() - started
        if on_steps is not None and self.step > reported:
            on_steps(self.step - reported)

    def _end_episodes(self, step: int, done: np.ndarray, wall: float) -> None:
        cfg, learner = self.cfg, self.learner
        idx = np.flatnonzero(done)
        for k in idx:
            self.episodes[k] += 1
            self.rows[k].append({
                "step": step + 1, "episode": int(self.episodes[k]),
                "return": float(self.ep_ret[k]), "length": int(self.ep_len[k]),
                "success": int(self.ep_hits[k]), "epsilon": None,
                "alpha": float(learner.alpha[k]) if cfg.diversity else None,
                "distance": (float(learner.last_distance[k])
                             if cfg.diversity or self.param else None),
                "wall_time": round(wall, 3),
            })
            self.obs[k] = self.envs[k].reset()[0]
            self.ou[k] = 0.0
        self.ep_ret[done], self.ep_len[done], self.ep_hits[done] = 0.0, 0, False
        if self.param:
            self._perturb(idx)

    _NETS = ("actor", "actor_target", "perturbed", "critic", "critic_target")

    def state_dict(self) -> dict[str, Any]:
        """{"shared", "per_seed"} with seeds first on every per-seed leaf (see checkpoint.py)."""
        L = self.learner
        replay = self.replay.state()
        per_seed: dict[str, Any] = {name: dict(getattr(L, name).state_dict())
                                    for name in self._NETS}
        for opt in ("actor_opt", "critic_opt"):
            o = getattr(L, opt)
            per_seed[opt] = {"exp_avgs": list(o.exp_avgs), "exp_avg_sqs": list(o.exp_avg_sqs)}
        per_seed.update({
            "alpha": L.alpha.copy(), "param_sigma": L.param_sigma.copy(),
            "last_distance": L.last_distance.copy(),
            "replay": {k: v for k, v in replay.items() if isinstance(v, np.ndarray)},
            "streams": {k: {"rngs": st["rngs"], "buf": st["buf"]}
                        for k, st in ((k, s.state()) for k, s in self.streams.items())},
            "perturb_rngs": [r.bit_generator.state for r in self.perturb_rngs],
            "envs": [env_state(e) for e in self.envs],
            "obs": self.obs.copy(), "ou": self.ou.copy(), "ep_ret": self.ep_ret.copy(),
            "ep_len": self.ep_len.copy(), "ep_hits": self.ep_hits.copy(),
            "episodes": self.episodes.copy(), "rows": [list(r) for r in self.rows],
        })
        shared = {"step": self.step, "elapsed": self.elapsed, "seeds": list(self.seeds),
                  "adam_steps": {opt: [t.clone() for t in getattr(L, opt).steps]
                                 for opt in ("actor_opt", "critic_opt")},
                  "replay_ptr": replay["ptr"], "replay_size": replay["size"],
                  "stream_pos": {k: s.state()["pos"] for k, s in self.streams.items()}}
        return {"shared": shared, "per_seed": per_seed}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        shared, ps = state["shared"], state["per_seed"]
        if list(shared["seeds"]) != list(self.seeds):
            raise ValueError(f"checkpoint holds seeds {shared['seeds']}, not {self.seeds}")
        L = self.learner
        for name in self._NETS:
            getattr(L, name).load_state_dict(ps[name])
        for opt in ("actor_opt", "critic_opt"):
            getattr(L, opt).load_state_dict({**ps[opt], "steps": shared["adam_steps"][opt]})
        L.alpha = np.array(ps["alpha"], dtype=np.float64)
        L.param_sigma = np.array(ps["param_sigma"], dtype=np.float64)
        L.last_distance = np.array(ps["last_distance"], dtype=np.float64)
        self.replay.load_state({**ps["replay"], "ptr": shared["replay_ptr"],
                                "size": shared["replay_size"]})
        for k, stream in self.streams.items():
            stream.load_state({**ps["streams"][k], "pos": shared["stream_pos"][k]})
        for r, st in zip(self.perturb_rngs, ps["perturb_rngs"]):
            r.bit_generator.state = st
        for e, st in zip(self.envs, ps["envs"]):
            load_env_state(e, st)
        self.obs, self.ou = np.array(ps["obs"]), np.array(ps["ou"])
        self.ep_ret, self.ep_len = np.array(ps["ep_ret"]), np.array(ps["ep_len"])
        self.ep_hits, self.episodes = np.array(ps["ep_hits"]), np.array(ps["episodes"])
        self.rows = [list(r) for r in ps["rows"]]
        self.step, self.elapsed = int(shared["step"]), float(shared["elapsed"])

    def close(self) -> None:
        for e in self.envs:
            e.close()


def train_ddpg(
    cfg: DDPGConfig,
    make_env: Callable[[], gym.Env],
    seeds: list[int],
    on_steps: Callable[[int], None] | None = None,
    report_every: int = 1000,
) -> list[list[dict[str, Any]]]:
    """Train one DDPG variant on E = len(seeds) copies of ``make_env()``; rows per seed."""
    trainer = DDPGTrainer(cfg, make_env, seeds)
    trainer.run(on_steps=on_steps, report_every=report_every)
    trainer.close()
    return trainer.rows
