"""The A2C training loop (Fig. 4): rollouts of ``num_envs`` vectorised envs, one update each.

The learner (config, losses, update, state) is algos/a2c.py; this module acts, steps the
envs, tracks episodes and writes the progress rows.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch.nn import functional as F

from divrepro.algos.a2c import A2CConfig, A2CLearner
from divrepro.core import rng
from divrepro.core.noisy import reset_noise
from divrepro.core.precision import autocast
from divrepro.core.progress import with_diagnostics
from divrepro.core.trainer import Trainer
from divrepro.envs.atari import FRAME_SKIP, EpisodeTracker, as_batch, obs_shape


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
        self.learner = A2CLearner(cfg, self.shape, self.n_actions, seed, self.device)
        # actions are sampled from RANDOM_ACTION; Noisy-A2C's noise from NOISE (core/rng.py)
        self.gen = rng.torch_stream(seed, rng.RANDOM_ACTION)
        self.noise_gen = rng.torch_stream(seed, rng.NOISE)
        self.episodes = 0
        self._start_episodes()

    def _start_episodes(self) -> None:
        self.obs = as_batch(self.env.reset(seed=self.seed + 1000 * self.learner.updates)[0])
        self.tracker = EpisodeTracker(self.cfg.num_envs)

    def rollout(self) -> dict[str, Any]:
        cfg, n, model = self.cfg, self.cfg.num_envs, self.learner.model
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
                logits, values = model(torch.as_tensor(self.obs, device=self.device))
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

    def advance(self) -> None:
        """One rollout of every env, then one update."""
        if self.cfg.method == "noisy-a2c":
            reset_noise(self.learner.model, self.noise_gen)
        self.learner.update(self.rollout(), self.step)

    def _log(self, ret: float, length: int) -> None:
        self.episodes += 1
        self.learner.priors.record(ret, self.step)  # P(pi') of the next prior frozen
        self.rows[0].append({
            "step": self.step, "frames": self.step * FRAME_SKIP, "episode": self.episodes,
            "return": ret, "length": length, "success": None, "epsilon": None,
            **self.learner.term.log_columns(0), "wall_time": round(self.wall(), 3)})

    def seed_state(self) -> dict[str, Any]:
        """Everything but the envs' own state: a resumed run starts fresh episodes."""
        st = {**self.learner.state(), "gen": self.gen.get_state(),
              "noise_gen": self.noise_gen.get_state(), "episodes": self.episodes}
        return {"state": [st]}

    def load_seed_state(self, per_seed: dict[str, Any], shared: dict[str, Any]) -> None:
        st = per_seed["state"][0]
        self.learner.load(st)
        self.gen.set_state(st["gen"])
        self.noise_gen.set_state(st["noise_gen"])
        self.episodes = st["episodes"]
        self._start_episodes()

    def close(self) -> None:
        self.env.close()
