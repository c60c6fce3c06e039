"""DQN with plug-in exploration: vanilla (epsilon-greedy), noisy nets, and diversity (Div-DQN).

One learner, read top to bottom. It trains E seeds at once as an ensemble (E = 1 is the
single-seed path); each seed keeps its own network, replay, random streams, epsilon and alpha.

Methods (``DQNConfig.method``):
- ``dqn``: Eq. (1) with epsilon-greedy exploration.
- ``noisy-dqn``: Eq. (1) with factorised NoisyLinear layers and no epsilon.
- ``div-dqn``: Eq. (5), alpha by the distance-based rule (Eq. 8), D clipped to [-c, c].
- ``div-dqn-linear``: Eq. (5), alpha linearly annealed.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import torch

from divrepro import rng
from divrepro.config import MethodConfig
from divrepro.diversity import (
    clip_distance,
    diversity_loss,
    linear_schedule,
    scheduled_alpha,
    softmax_policy_kl,
)
from divrepro.nets import EnsembleMLP, seed_generators
from divrepro.optim import LeanAdam
from divrepro.replay import EnsembleReplay

METHODS = ("dqn", "noisy-dqn", "div-dqn", "div-dqn-linear")


@dataclass(frozen=True)
class DQNConfig(MethodConfig):
    """Hyper-parameters; defaults are OpenAI Baselines' deepq defaults unless REPRODUCE.md says."""

    methods = METHODS
    diversity_rules = {"div-dqn": "distance", "div-dqn-linear": "linear"}

    method: str = "dqn"
    total_steps: int = 100_000
    hidden: tuple[int, ...] = (64, 64)
    lr: float = 5e-4
    gamma: float = 0.99
    buffer_size: int = 50_000
    batch_size: int = 32
    learning_starts: int = 1_000
    train_freq: int = 1
    target_update: int = 500
    exploration_fraction: float = 0.1
    eps_start: float = 1.0
    eps_final: float = 0.02
    noisy_sigma0: float = 0.5
    alpha_init: float = 1.0
    alpha_min: float = 1e-3
    alpha_max: float = 100.0
    delta: float = 1e-5
    clip_c: float = 1e-3
    alpha_decay_fraction: float = 1.0

    @property
    def noisy(self) -> bool:
        return self.method == "noisy-dqn"



class VecEnv(Protocol):
    """What the loop needs of an environment: E copies stepped at once, auto-reset."""

    n: int

    def reset(self) -> np.ndarray: ...

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]: ...


def td_loss(q_sa: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """L_DQN = E[(y - Q(s, a; theta))^2] (Eq. 1). Shapes (E, B), (E, B) -> (E,)."""
    return ((target - q_sa) ** 2).mean(dim=-1)


def td_target(
    reward: torch.Tensor, terminated: torch.Tensor, q_next: torch.Tensor, gamma: float
) -> torch.Tensor:
    """y = r + gamma max_a' Q(s', a'; theta^-), with no bootstrap past a terminal state (Eq. 1).

    Shapes: (E, B), (E, B), (E, B, A) -> (E, B). Time-limit truncation still bootstraps.
    """
    return reward + gamma * (1.0 - terminated) * q_next.max(dim=-1).values


@dataclass
class EpisodeLog:
    """Rows of progress.csv for each seed."""

    rows: list[list[dict[str, Any]]] = field(default_factory=list)


class DQNLearner:
    """Networks, optimiser and per-seed alpha for E seeds."""

    def __init__(self, cfg: DQNConfig, seeds: list[int], obs_dim: int, n_actions: int) -> None:
        self.cfg, self.n = cfg, len(seeds)
        sizes = [obs_dim, *cfg.hidden, n_actions]
        gens = seed_generators(seeds, rng.INIT)
        self.online = EnsembleMLP(sizes, gens, noisy=cfg.noisy, sigma0=cfg.noisy_sigma0)
        self.target = EnsembleMLP(sizes, gens, noisy=cfg.noisy, sigma0=cfg.noisy_sigma0)
        self.target.load_state_dict(self.online.state_dict())
        self.target.requires_grad_(False)
        self.optimizer = LeanAdam(list(self.online.parameters()), lr=cfg.lr)
        self.alpha = np.full(self.n, cfg.alpha_init if cfg.diversity else 0.0)
        self.last_distance = np.full(self.n, np.nan)

    @torch.no_grad()
    def q_values(self, obs: np.ndarray, noise: np.ndarray | None = None) -> np.ndarray:
        """Q(s, .) for one observation per seed: (E, obs_dim) -> (E, A)."""
        if noise is not None:
            self.online.set_noise(torch.from_numpy(noise))
        return self.online(torch.from_numpy(obs).unsqueeze(1)).squeeze(1).numpy()

    def update(
        self, batch: dict[str, torch.Tensor], step: int, noise: np.ndarray | None = None
    ) -> None:
        """One gradient step of Eq. (1), or of Eq. (5) for the diversity methods."""
        cfg = self.cfg
        if noise is not None:
            self.online.set_noise(torch.from_numpy(noise[:, 1]))
            self.target.set_noise(torch.from_numpy(noise[:, 2]))
        q_all = self.online(batch["obs"])
        q_sa = q_all.gather(2, batch["actions"].unsqueeze(2)).squeeze(2)
        with torch.no_grad():
            y = td_target(batch["rewards"], batch["terminated"], self.target(batch["next_obs"]),
                          cfg.gamma)
        loss = td_loss(q_sa, y)
        if cfg.diversity is not None:
            distance = softmax_policy_kl(q_all, batch["q_prior"])
            alpha = torch.from_numpy(self.alpha.astype(np.float32))
            loss = diversity_loss(loss, clip_distance(distance, cfg.clip_c), alpha)
            mean_distance = distance.detach().mean(dim=-1).numpy().astype(np.float64)
            self.last_distance = mean_distance
            self.alpha = self.next_alpha(mean_distance, step)
        self.optimizer.zero_grad()
        loss.sum().backward()
        self.optimizer.step()

    def next_alpha(self, mean_distance: np.ndarray, step: int) -> np.ndarray:
        """alpha for the next update: Eq. (8) (bounded) or the linear schedule."""
        cfg = self.cfg
        return scheduled_alpha(
            cfg.diversity, self.alpha, mean_distance, step, delta=cfg.delta,
            alpha_min=cfg.alpha_min, alpha_max=cfg.alpha_max, alpha_init=cfg.alpha_init,
            decay_steps=int(cfg.alpha_decay_fraction * cfg.total_steps))

    def sync_target(self) -> None:
        self.target.load_state_dict(self.online.state_dict())


StepCallback = Callable[[int], None]


class DQNTrainer:
    """The training loop for E = len(seeds) envs at once, resumable from :meth:`state_dict`.

    ``encode`` maps raw observations (E, ...) to float32 network inputs (E, obs_dim).
    """

    def __init__(
        self,
        cfg: DQNConfig,
        env: VecEnv,
        seeds: list[int],
        encode: Callable[[np.ndarray], np.ndarray],
        obs_dim: int,
        n_actions: int,
    ) -> None:
        n = len(seeds)
        if env.n != n:
            raise ValueError(f"env has {env.n} copies but {n} seeds were given")
        self.cfg, self.env, self.seeds, self.encode = cfg, env, seeds, encode
        self.n_actions = n_actions
        self.learner = DQNLearner(cfg, seeds, obs_dim, n_actions)
        self.replay = EnsembleReplay(n, cfg.buffer_size, obs_dim, n_actions)
        self.streams = {
            "epsilon": rng.SeedStreams(seeds, rng.EPSILON, ()),
            "action": rng.SeedStreams(seeds, rng.RANDOM_ACTION, ()),
            "replay": rng.SeedStreams(seeds, rng.REPLAY, (cfg.batch_size,)),
        }
        if cfg.noisy:
            self.streams["noise"] = rng.SeedStreams(
                seeds, rng.NOISE, (3, self.learner.online.noise_dim), kind="normal")
        self.rows: list[list[dict[str, Any]]] = [[] for _ in seeds]
        self.ep_return = np.zeros(n)
        self.ep_length = np.zeros(n, dtype=np.int64)
        self.episodes = np.zeros(n, dtype=np.int64)
        self.step = 0
        self.elapsed = 0.0
        self.obs = encode(env.reset())

    def run(
        self,
        until: int | None = None,
        on_steps: StepCallback | None = None,
        report_every: int = 1000,
        should_stop: Callable[[], bool] | None = None,
    ) -> None:
        """Train up to step ``until`` (default: the budget), or until ``should_stop()``.

        ``on_steps(k)`` is called every ``report_every`` steps with the number of new steps.
        """
        cfg, learner, replay, env = self.cfg, self.learner, self.replay, self.env
        end = cfg.total_steps if until is None else min(until, cfg.total_steps)
        explore_steps = int(cfg.exploration_fraction * cfg.total_steps)
        noise_draws = self.streams.get("noise")
        started = time.perf_counter() - self.elapsed
        reported = self.step
        obs = self.obs
        epsilon = 0.0
        for step in range(self.step, end):
            noise = noise_draws.next() if noise_draws is not None else None
            q = learner.q_values(obs, None if noise is None else noise[:, 0])
            actions = q.argmax(axis=1)
            if not cfg.noisy:
                epsilon = linear_schedule(step, cfg.eps_start, cfg.eps_final, explore_steps)
                explore = self.streams["epsilon"].next() < epsilon
                random_actions = (self.streams["action"].next() * self.n_actions).astype(np.int64)
                actions = np.where(explore, random_actions, actions)
            raw_next, reward, terminated, truncated, raw_obs = env.step(actions)
            replay.add(obs, actions, reward, self.encode(raw_next), terminated, q)
            obs = self.encode(raw_obs)

            self.ep_return += reward
            self.ep_length += 1
            done = terminated | truncated
            if done.any():
                self._log_episodes(step, done, terminated, reward, epsilon,
                                   time.perf_counter() - started)

            if step >= cfg.learning_starts and step % cfg.train_freq == 0:
                batch = replay.sample(self.streams["replay"].next())
                learner.update(batch, step, noise)
            if step % cfg.target_update == 0:
                learner.sync_target()
            self.step = step + 1
            if on_steps is not None and self.step % report_every == 0:
                on_steps(self.step - reported)
                reported = self.step
            if should_stop is not None and should_stop():
                break
        self.obs = obs
        self.elapsed = time.perf_counter() - started
        if on_steps is not None and self.step > reported:
            on_steps(self.step - reported)

    @property
    def finished(self) -> bool:
        return self.step >= self.cfg.total_steps

    def _log_episodes(
        self, step: int, done: np.ndarray, terminated: np.ndarray, reward: np.ndarray,
        epsilon: float, wall: float,
    ) -> None:
        cfg, learner = self.cfg, self.learner
        for k in np.flatnonzero(done):
            self.episodes[k] += 1
            self.rows[k].append({
                "step": step + 1,
                "episode": int(self.episodes[k]),
                "return": float(self.ep_return[k]),
                "length": int(self.ep_length[k]),
                "success": int(bool(terminated[k]) and reward[k] >= 1.0),
                "epsilon": None if cfg.noisy else round(epsilon, 6),
                "alpha": float(learner.alpha[k]) if cfg.diversity else None,
                "distance": float(learner.last_distance[k]) if cfg.diversity else None,
                "wall_time": round(wall, 3),
            })
        self.ep_return[done] = 0.0
        self.ep_length[done] = 0

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue bit-identically: {"shared": ..., "per_seed": ...}.

        Every ``per_seed`` value has the seeds on its first axis (arrays, tensors, lists), so a
        checkpoint can be split into one file per seed and merged again (see checkpoint.py).
        """
        learner, env = self.learner, self.env
        replay = self.replay.state()
        per_seed: dict[str, Any] = {
            "online": dict(learner.online.state_dict()),
            "target": dict(learner.target.state_dict()),
            "exp_avgs": list(learner.optimizer.exp_avgs),
            "exp_avg_sqs": list(learner.optimizer.exp_avg_sqs),
            "alpha": learner.alpha.copy(),
            "last_distance": learner.last_distance.copy(),
            "replay": {k: v for k, v in replay.items() if isinstance(v, np.ndarray)},
            "env": env.state(),
            "obs": self.obs.copy(),
            "ep_return": self.ep_return.copy(),
            "ep_length": self.ep_length.copy(),
            "episodes": self.episodes.copy(),
            "rows": [list(r) for r in self.rows],
            "streams": {},
        }
        shared: dict[str, Any] = {
            "step": self.step, "elapsed": self.elapsed, "seeds": list(self.seeds),
            "adam_steps": [t.clone() for t in learner.optimizer.steps],
            "replay_ptr": replay["ptr"], "replay_size": replay["size"], "stream_pos": {},
        }
        for name, stream in self.streams.items():
            st = stream.state()
            per_seed["streams"][name] = {"rngs": st["rngs"], "buf": st["buf"]}
            shared["stream_pos"][name] = st["pos"]
        return {"shared": shared, "per_seed": per_seed}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        shared, per_seed = state["shared"], state["per_seed"]
        if list(shared["seeds"]) != list(self.seeds):
            raise ValueError(f"checkpoint holds seeds {shared['seeds']}, not {self.seeds}")
        learner = self.learner
        learner.online.load_state_dict(per_seed["online"])
        learner.target.load_state_dict(per_seed["target"])
        learner.optimizer.load_state_dict({"exp_avgs": per_seed["exp_avgs"],
                                           "exp_avg_sqs": per_seed["exp_avg_sqs"],
                                           "steps": shared["adam_steps"]})
        learner.alpha = np.array(per_seed["alpha"], dtype=np.float64)
        learner.last_distance = np.array(per_seed["last_distance"], dtype=np.float64)
        self.replay.load_state({**per_seed["replay"], "ptr": shared["replay_ptr"],
                                "size": shared["replay_size"]})
        self.env.load_state(per_seed["env"])
        self.obs = np.array(per_seed["obs"])
        self.ep_return = np.array(per_seed["ep_return"])
        self.ep_length = np.array(per_seed["ep_length"])
        self.episodes = np.array(per_seed["episodes"])
        self.rows = [list(r) for r in per_seed["rows"]]
        for name, stream in self.streams.items():
            st = per_seed["streams"][name]
            stream.load_state({"rngs": st["rngs"], "buf": st["buf"],
                               "pos": shared["stream_pos"][name]})
        self.step = int(shared["step"])
        self.elapsed = float(shared["elapsed"])


def train_dqn(
    cfg: DQNConfig,
    env: VecEnv,
    seeds: list[int],
    encode: Callable[[np.ndarray], np.ndarray],
    obs_dim: int,
    n_actions: int,
    on_steps: StepCallback | None = None,
    report_every: int = 1000,
) -> list[list[dict[str, Any]]]:
    """Train one DQN variant on E = len(seeds) envs at once; returns progress rows per seed."""
    trainer = DQNTrainer(cfg, env, seeds, encode, obs_dim, n_actions)
    trainer.run(on_steps=on_steps, report_every=report_every)
    return trainer.rows
