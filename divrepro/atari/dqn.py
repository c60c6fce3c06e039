"""The Atari DQN family (Fig. 3): one learner, one loop, five plugs.

- ``dqn``: Eq. (1) (Huber TD loss, as Baselines and the Nature DQN), epsilon-greedy.
- ``noisy-dqn``: factorised NoisyLinear in both fully connected layers, no epsilon.
- ``curiosity-dqn``: the TD target uses r + r^i, r^i from the ICM (icm.py) on the same batch.
- ``div-dqn-linear`` / ``div-dqn-dis``: Eq. (5), L_D = L - alpha clip(D_KL(softmax Q ||
  softmax Q')), Q' stored in the replay when the transition was collected; alpha linearly
  decayed or by Eq. (8).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch.nn import functional as F

from divrepro.atari.envs import FRAME_SKIP, EpisodeTracker, as_batch, obs_shape
from divrepro.atari.icm import ICM
from divrepro.atari.nets import QNetwork, reset_noise
from divrepro.atari.replay import FrameReplay
from divrepro.config import MethodConfig
from divrepro.diversity import clip_distance, diversity_loss, linear_schedule, scheduled_alpha
from divrepro.diversity import softmax_policy_kl as eq5_distance

METHODS = ("dqn", "noisy-dqn", "curiosity-dqn", "div-dqn-linear", "div-dqn-dis")


@dataclass(frozen=True)
class AtariDQNConfig(MethodConfig):
    """Nature DQN / CleanRL dqn_atari defaults unless REPRODUCE.md says otherwise."""

    methods = METHODS
    diversity_rules = {"div-dqn-dis": "distance", "div-dqn-linear": "linear"}

    method: str = "dqn"
    total_steps: int = 10_000_000  # agent steps (x4 frames)
    lr: float = 1e-4
    gamma: float = 0.99
    buffer_size: int = 1_000_000
    batch_size: int = 32
    learning_starts: int = 80_000
    train_freq: int = 4
    target_update: int = 1_000
    exploration_fraction: float = 0.1
    eps_start: float = 1.0
    eps_final: float = 0.01
    alpha_init: float = 1.0
    alpha_min: float = 1e-3
    alpha_max: float = 100.0
    delta: float = 1e-5
    clip_c: float = 1e-3
    alpha_decay_fraction: float = 1.0
    clip_rewards: bool = True
    life_loss_terminal: bool = True



def td_loss(q_taken: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Eq. (1) with the Huber loss: E[huber(y - Q(s, a))], y = r + gamma max_a' Q^-(s', a')."""
    return F.smooth_l1_loss(q_taken, target)


class AtariDQNTrainer:
    """Trains one seed of one method on one env; resumable (see REPRODUCE.md for what resumes)."""

    columns = ("step", "frames", "episode", "return", "length", "success", "epsilon", "alpha",
               "distance", "wall_time")

    def __init__(self, cfg: AtariDQNConfig, make_env: Callable[[], gym.vector.VectorEnv],
                 seed: int, device: torch.device | str = "cpu") -> None:
        self.cfg, self.seed, self.device = cfg, seed, torch.device(device)
        self.make_env = make_env
        self.env = make_env()
        self.shape = obs_shape(self.env)
        self.n_actions = int(self.env.single_action_space.n)
        torch.manual_seed(seed)
        self.q = QNetwork(self.shape, self.n_actions, noisy=cfg.method == "noisy-dqn").to(
            self.device)
        self.q_target = QNetwork(self.shape, self.n_actions, noisy=cfg.method == "noisy-dqn").to(
            self.device)
        self.q_target.load_state_dict(self.q.state_dict())
        # fused: one kernel for all parameters (about 4x faster than the default on the CPU)
        self.opt = torch.optim.Adam(self.q.parameters(), lr=cfg.lr, eps=1.5e-4, fused=True)
        self.icm = ICM(self.shape, self.n_actions).to(self.device) if cfg.method == (
            "curiosity-dqn") else None
        self.icm_opt = torch.optim.Adam(self.icm.parameters(), lr=cfg.lr) if self.icm else None
        frame = self.shape[1:]
        dtype = np.uint8 if len(self.shape) == 3 else np.float32
        self.replay = FrameReplay(min(cfg.buffer_size, cfg.total_steps), frame, self.shape[0],
                                  self.n_actions, dtype)
        self.rng = np.random.default_rng([seed, 1])
        self.no_prior = np.zeros(self.n_actions, dtype=np.float32)
        self.gen = torch.Generator().manual_seed(seed + 7)
        self.alpha = cfg.alpha_init if cfg.diversity else 0.0
        self.last_distance = float("nan")
        self.rows: list[list[dict[str, Any]]] = [[]]
        self.step, self.elapsed, self.episodes = 0, 0.0, 0
        self._start_episodes()

    def _start_episodes(self) -> None:
        self.obs = as_batch(self.env.reset(seed=self.seed + 1000 * self.episodes)[0])
        self.first = True
        self.tracker = EpisodeTracker(1)
        if self.cfg.method == "noisy-dqn":
            reset_noise(self.q, self.gen)

    @property
    def finished(self) -> bool:
        return self.step >= self.cfg.total_steps

    def epsilon(self, step: int) -> float:
        if self.cfg.method == "noisy-dqn":
            return 0.0
        duration = int(self.cfg.exploration_fraction * self.cfg.total_steps)
        return linear_schedule(step, self.cfg.eps_start, self.cfg.eps_final, duration)

    def update(self, batch: dict[str, np.ndarray], step: int) -> None:
        cfg, dev = self.cfg, self.device
        t = {k: torch.as_tensor(v, device=dev) for k, v in batch.items()}
        rewards = t["rewards"]
        if self.icm is not None:
            icm_loss, r_int, _ = self.icm(t["obs"], t["next_obs"], t["actions"])
            self.icm_opt.zero_grad()
            icm_loss.backward()
            self.icm_opt.step()
            rewards = rewards + r_int
        if cfg.method == "noisy-dqn":
            reset_noise(self.q, self.gen)
            reset_noise(self.q_target, self.gen)
        with torch.no_grad():
            target = rewards + cfg.gamma * (1.0 - t["dones"]) * self.q_target(
                t["next_obs"]).max(dim=1).values
        q_all = self.q(t["obs"])
        loss = td_loss(q_all.gather(1, t["actions"][:, None]).squeeze(1), target)
        if cfg.diversity is not None:
            distance = eq5_distance(q_all, t["q_prior"])  # (B,)
            loss = diversity_loss(loss, clip_distance(distance, cfg.clip_c),
                                  torch.tensor(self.alpha, device=dev))
            self.last_distance = float(distance.detach().mean())
            self.alpha = float(scheduled_alpha(
                cfg.diversity, np.array([self.alpha]), np.array([self.last_distance]), step,
                delta=cfg.delta, alpha_min=cfg.alpha_min, alpha_max=cfg.alpha_max,
                alpha_init=cfg.alpha_init,
                decay_steps=int(cfg.alpha_decay_fraction * cfg.total_steps))[0])
        self.opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(self.q.parameters(), 10.0)
        self.opt.step()

    def run(self, until: int | None = None, on_steps: Callable[[int], None] | None = None,
            report_every: int = 1000, should_stop: Callable[[], bool] | None = None) -> None:
        cfg = self.cfg
        end = cfg.total_steps if until is None else min(until, cfg.total_steps)
        started, reported = time.perf_counter() - self.elapsed, self.step
        for step in range(self.step, end):
            self.replay.add_state(self.obs[0], self.first)
            eps = self.epsilon(step)
            explore = self.rng.random() < eps
            if explore and cfg.diversity is None:
                q = self.no_prior  # only Div-DQN reads Q' back: no forward pass on random steps
            else:
                with torch.no_grad():
                    q = self.q(torch.as_tensor(self.obs, device=self.device))[0].cpu().numpy()
            action = int(self.rng.integers(self.n_actions)) if explore else int(q.argmax())
            next_obs, reward, term, trunc, info = self.env.step(np.array([action]))
            done = np.logical_or(term, trunc)
            lost, ended = self.tracker.step(reward, done, info)
            r = float(np.sign(reward[0])) if cfg.clip_rewards else float(reward[0])
            terminal = bool(done[0] or (cfg.life_loss_terminal and lost[0]))
            self.replay.record(action, r, terminal, q)
            self.obs, self.first = as_batch(next_obs), bool(done[0])
            for _k, ret, length in ended:
                self._log(step, ret, length, eps, time.perf_counter() - started)
            if (step >= cfg.learning_starts and step % cfg.train_freq == 0
                    and self.replay.valid_indices() >= cfg.batch_size):
                self.update(self.replay.sample(self.rng, cfg.batch_size), step)
            if step % cfg.target_update == 0:
                self.q_target.load_state_dict(self.q.state_dict())
            self.step = step + 1
            if on_steps is not None and self.step % report_every == 0:
                on_steps(self.step - reported)
                reported = self.step
            if should_stop is not None and should_stop():
                break
        self.elapsed = time.perf_counter() - started
        if on_steps is not None and self.step > reported:
            on_steps(self.step - reported)

    def _log(self, step: int, ret: float, length: int, eps: float, wall: float) -> None:
        self.episodes += 1
        self.rows[0].append({
            "step": step + 1, "frames": (step + 1) * FRAME_SKIP, "episode": self.episodes,
            "return": ret, "length": length, "success": None,
            "epsilon": None if self.cfg.method == "noisy-dqn" else round(eps, 6),
            "alpha": self.alpha if self.cfg.diversity else None,
            "distance": self.last_distance if self.cfg.diversity else None,
            "wall_time": round(wall, 3)})

    def state_dict(self) -> dict[str, Any]:
        """Everything but the env's own state: a resumed run starts a fresh episode."""
        st = {"q": self.q.state_dict(), "q_target": self.q_target.state_dict(),
              "opt": self.opt.state_dict(), "replay": self.replay.state(),
              "rng": self.rng.bit_generator.state, "gen": self.gen.get_state(),
              "alpha": self.alpha, "last_distance": self.last_distance, "rows": self.rows[0],
              "episodes": self.episodes}
        if self.icm is not None:
            st["icm"], st["icm_opt"] = self.icm.state_dict(), self.icm_opt.state_dict()
        return {"shared": {"step": self.step, "elapsed": self.elapsed, "seeds": [self.seed]},
                "per_seed": {"state": [st]}}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        st = state["per_seed"]["state"][0]
        self.q.load_state_dict(st["q"])
        self.q_target.load_state_dict(st["q_target"])
        self.opt.load_state_dict(st["opt"])
        self.replay.load_state(st["replay"])
        self.rng.bit_generator.state = st["rng"]
        self.gen.set_state(st["gen"])
        self.alpha, self.last_distance = st["alpha"], st["last_distance"]
        self.rows, self.episodes = [list(st["rows"])], st["episodes"]
        if self.icm is not None:
            self.icm.load_state_dict(st["icm"])
            self.icm_opt.load_state_dict(st["icm_opt"])
        self.step, self.elapsed = int(state["shared"]["step"]), float(state["shared"]["elapsed"])
        self._start_episodes()

    def close(self) -> None:
        self.env.close()
