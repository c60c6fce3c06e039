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

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import torch

from divrepro import rng
from divrepro.diversity import (
    clip_distance,
    distance_based_alpha,
    diversity_loss,
    linear_alpha,
    linear_schedule,
    softmax_policy_kl,
)
from divrepro.nets import EnsembleMLP, seed_generators
from divrepro.optim import LeanAdam
from divrepro.replay import EnsembleReplay

METHODS = ("dqn", "noisy-dqn", "div-dqn", "div-dqn-linear")


@dataclass(frozen=True)
class DQNConfig:
    """Hyper-parameters; defaults are OpenAI Baselines' deepq defaults unless REPRODUCE.md says."""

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

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"unknown method {self.method!r}; choose from {', '.join(METHODS)}")

    @property
    def noisy(self) -> bool:
        return self.method == "noisy-dqn"

    @property
    def diversity(self) -> str | None:
        return {"div-dqn": "distance", "div-dqn-linear": "linear"}.get(self.method)

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["hidden"] = list(self.hidden)
        return d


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
        if cfg.diversity == "distance":
            alpha = distance_based_alpha(self.alpha, mean_distance, cfg.delta)
            return np.clip(alpha, cfg.alpha_min, cfg.alpha_max)
        decay = int(cfg.alpha_decay_fraction * cfg.total_steps)
        return np.full(self.n, linear_alpha(step, cfg.alpha_init, decay))

    def sync_target(self) -> None:
        self.target.load_state_dict(self.online.state_dict())


StepCallback = Callable[[int], None]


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
    """Train one DQN variant on E = len(seeds) envs at once; returns progress rows per seed.

    ``encode`` maps raw observations (E, ...) to float32 network inputs (E, obs_dim).
    ``on_steps(k)`` is called every ``report_every`` steps with the number of new steps.
    """
    n = len(seeds)
    if env.n != n:
        raise ValueError(f"env has {env.n} copies but {n} seeds were given")
    learner = DQNLearner(cfg, seeds, obs_dim, n_actions)
    replay = EnsembleReplay(n, cfg.buffer_size, obs_dim, n_actions)
    eps_draws = rng.SeedStreams(seeds, rng.EPSILON, ())
    action_draws = rng.SeedStreams(seeds, rng.RANDOM_ACTION, ())
    replay_draws = rng.SeedStreams(seeds, rng.REPLAY, (cfg.batch_size,))
    noise_draws = (
        rng.SeedStreams(seeds, rng.NOISE, (3, learner.online.noise_dim), kind="normal")
        if cfg.noisy
        else None
    )
    rows: list[list[dict[str, Any]]] = [[] for _ in seeds]
    ep_return = np.zeros(n)
    ep_length = np.zeros(n, dtype=np.int64)
    episodes = np.zeros(n, dtype=np.int64)
    start_time = time.perf_counter()
    explore_steps = int(cfg.exploration_fraction * cfg.total_steps)

    obs = encode(env.reset())
    for step in range(cfg.total_steps):
        noise = noise_draws.next() if noise_draws is not None else None
        q = learner.q_values(obs, None if noise is None else noise[:, 0])
        actions = q.argmax(axis=1)
        if not cfg.noisy:
            epsilon = linear_schedule(step, cfg.eps_start, cfg.eps_final, explore_steps)
            explore = eps_draws.next() < epsilon
            random_actions = (action_draws.next() * n_actions).astype(np.int64)
            actions = np.where(explore, random_actions, actions)
        raw_next, reward, terminated, truncated, raw_obs = env.step(actions)
        next_obs = encode(raw_next)
        replay.add(obs, actions, reward, next_obs, terminated, q)
        obs = encode(raw_obs)

        ep_return += reward
        ep_length += 1
        done = terminated | truncated
        if done.any():
            wall = time.perf_counter() - start_time
            for k in np.flatnonzero(done):
                episodes[k] += 1
                rows[k].append(
                    {
                        "step": step + 1,
                        "episode": int(episodes[k]),
                        "return": float(ep_return[k]),
                        "length": int(ep_length[k]),
                        "success": int(bool(terminated[k]) and reward[k] >= 1.0),
                        "epsilon": None if cfg.noisy else round(epsilon, 6),
                        "alpha": float(learner.alpha[k]) if cfg.diversity else None,
                        "distance": (
                            float(learner.last_distance[k]) if cfg.diversity else None
                        ),
                        "wall_time": round(wall, 3),
                    }
                )
            ep_return[done] = 0.0
            ep_length[done] = 0

        if step >= cfg.learning_starts and step % cfg.train_freq == 0:
            batch = replay.sample(replay_draws.next())
            learner.update(batch, step, noise)
        if step % cfg.target_update == 0:
            learner.sync_target()
        if on_steps is not None and (step + 1) % report_every == 0:
            on_steps(report_every)
    if on_steps is not None:
        on_steps(cfg.total_steps % report_every)
    return rows
