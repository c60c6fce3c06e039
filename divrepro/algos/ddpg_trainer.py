"""The DDPG training loop (Sec. 4.4) for E seeds of a gymnasium env, in lockstep, resumable."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from divrepro.algos.ddpg import DDPGConfig, DDPGLearner, ou_step
from divrepro.core import rng
from divrepro.core.progress import PROGRESS_COLUMNS, with_diagnostics
from divrepro.core.replay import EnsembleReplay
from divrepro.core.trainer import Trainer
from divrepro.envs.posture import (
    HUMANOID_COLUMNS,
    POSTURE_COLUMNS,
    has_torso,
    humanoid_posture,
    is_humanoid,
    on_back,
    torso_pitch,
)
from divrepro.envs.state import env_state, load_env_state

SATURATED = 0.99  # |a| / a_max above this: the actor's tanh is at its bound


def action_bounds(space: gym.spaces.Box, actions: str
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(low, high) of the learner's actions and the factor that takes them to the env's
    (None: they are the env's already) under DDPGConfig.actions: ``unit`` is [-1, 1] and
    ``space.high``, as Baselines' DDPG, which needs bounds symmetric about 0; ``env`` is the
    space's own bounds."""
    if actions == "env" or np.all(space.high == 1.0) and np.all(space.low == -1.0):
        return space.low, space.high, None
    if not np.array_equal(space.low, -space.high):
        raise ValueError(f"actions 'unit' scales [-1, 1] by the bound, which needs bounds "
                         f"symmetric about 0, not {space.low} to {space.high}")
    ones = np.ones_like(space.high)
    return -ones, ones, space.high.astype(np.float32)


class DDPGTrainer(Trainer):
    """E = len(seeds) copies of ``make_env()``: act, store; every ``rollout_steps`` env steps
    (once learning has started), ``train_steps`` updates (Baselines' cycle; 1 and 1 in the
    ``round1`` network: one update per step)."""

    # the posture columns are empty except on the half-cheetahs (envs/posture.py);
    # saturated_share: the share of the episode's action dimensions the actor put at its
    # tanh bound (before exploration noise), every method
    # (humanoid columns: the episode's mean torso height and lean, Humanoid only)
    columns = with_diagnostics((*PROGRESS_COLUMNS[:-1], *POSTURE_COLUMNS, *HUMANOID_COLUMNS,
                                "saturated_share", PROGRESS_COLUMNS[-1]))
    _NETS = ("actor", "actor_target", "perturbed", "critic", "critic_target")

    def __init__(self, cfg: DDPGConfig, make_env: Callable[[], gym.Env], seeds: list[int],
                 device: torch.device | str = "cpu",
                 members: list[DDPGConfig] | None = None) -> None:
        """``members``: one config per seed when they differ (a tuning grid, core/members.py)."""
        super().__init__(seeds, cfg.total_steps)
        self.cfg = cfg
        self.envs = [make_env() for _ in seeds]
        space = self.envs[0].action_space
        obs_dim, act_dim = self.envs[0].observation_space.shape[0], space.shape[0]
        n = len(seeds)
        self.low, self.high, self.env_scale = action_bounds(space, cfg.actions)
        self.act_max = float(np.max(self.high))  # the learner's bound, in its units
        self.learner = DDPGLearner(cfg, seeds, obs_dim, act_dim, self.act_max, device, members)
        self.ou_sigma = np.array([m.ou_sigma for m in self.learner.members])[:, None]  # (E, 1)
        self.replay = EnsembleReplay(n, min(cfg.buffer_size, cfg.total_steps), obs_dim,
                                     action_dim=act_dim)
        self.streams = {"replay": rng.SeedStreams(seeds, rng.REPLAY, (cfg.batch_size,)),
                        "ou": rng.SeedStreams(seeds, rng.NOISE, (act_dim,), kind="normal")}
        self.perturb_rngs = [rng.numpy_stream(s, rng.PERTURB) for s in seeds]
        self.obs = np.stack([e.reset(seed=s)[0] for e, s in zip(self.envs, seeds)]).astype(
            np.float32)
        self.ou = np.zeros((n, act_dim))
        self.ep_return, self.ep_length = np.zeros(n), np.zeros(n, dtype=np.int64)
        self.ep_hits = np.zeros(n, dtype=bool)
        self.episodes = np.zeros(n, dtype=np.int64)
        self.torso = has_torso(self.envs[0])
        self.ep_on_back = np.zeros(n, dtype=np.int64)  # steps of the episode spent on its back
        self.ep_saturated = np.zeros(n)  # summed per step: share of action dims at the bound
        self.humanoid = is_humanoid(self.envs[0])
        self.ep_humanoid = np.zeros((n, 2))  # summed per step: torso height, lean
        self.param = cfg.method == "ddpg-param"
        if self.param:
            self._perturb(np.arange(n))

    def _perturb(self, members: np.ndarray) -> None:
        count = self.learner.actor_param_count
        self.learner.perturb(members, [self.perturb_rngs[k].standard_normal(count, dtype=np.float32)
                                       for k in members])

    def advance(self) -> None:
        cfg, learner, step = self.cfg, self.learner, self.step
        actions = learner.act(self.obs, perturbed=self.param)  # the learner's units (actions)
        self.ep_saturated += (np.abs(actions) > SATURATED * self.act_max).mean(axis=1)
        if cfg.method == "ddpg-ou":
            self.ou = ou_step(self.ou, cfg.ou_theta, self.ou_sigma, cfg.ou_dt,
                              self.streams["ou"].next())
            actions = actions + self.ou
        actions = np.clip(actions, self.low, self.high).astype(np.float32)
        # the env's units (Baselines: max_action * action); x 1 skipped, so a +-1 task's
        # arithmetic is the same under both readings
        env_actions = actions if self.env_scale is None else actions * self.env_scale
        results = [e.step(a) for e, a in zip(self.envs, env_actions)]
        next_obs = np.stack([r[0] for r in results]).astype(np.float32)
        reward = np.array([r[1] for r in results], dtype=np.float64)
        term = np.array([r[2] for r in results])
        done = term | np.array([r[3] for r in results])
        self.replay.add(self.obs, actions, reward, next_obs, term)
        if learner.obs_norm is not None:  # Baselines: updated with every observation stored
            learner.obs_norm.update(self.obs)
        self.ep_return += reward
        self.ep_length += 1
        self.ep_hits |= reward > 0
        if self.torso:
            flipped = np.array([on_back(torso_pitch(e)) for e in self.envs])
            self.ep_on_back += flipped & (self.ep_on_back >= 0)  # -1: not counted, stays so
        if self.humanoid:
            self.ep_humanoid += np.array([humanoid_posture(e) for e in self.envs])
        self.obs = next_obs
        if done.any():
            self._end_episodes(step, done)
        if step >= cfg.learning_starts and (step + 1) % cfg.rollout_steps == 0:
            for _ in range(cfg.train_steps):
                batch = self.replay.sample(self.streams["replay"].next())
                if learner.device.type != "cpu":
                    batch = {k: v.to(learner.device, non_blocking=True)
                             for k, v in batch.items()}
                learner.update(batch, step)
                # every param_adapt_every-th update, from the first: Baselines' interval of
                # 50 train steps is the first update of each cycle (and with one update per
                # step, from step 1,000, every 50th step as before)
                if self.param and (learner.updates - 1) % cfg.param_adapt_every == 0:
                    learner.adapt_param_noise(batch["obs"])
        self.step = step + 1

    def _end_episodes(self, step: int, done: np.ndarray) -> None:
        learner = self.learner
        idx = np.flatnonzero(done)
        for k in idx:
            self.episodes[k] += 1
            diversity = learner.term.log_columns(k)
            if self.param:
                diversity["distance"] = float(learner.param_distance[k])
            self.rows[k].append({
                "step": step + 1, "episode": int(self.episodes[k]),
                "return": float(self.ep_return[k]), "length": int(self.ep_length[k]),
                "success": int(self.ep_hits[k]), "epsilon": None, **diversity,
                **self._posture(k), **self._humanoid(k),
                "saturated_share": round(float(self.ep_saturated[k] / self.ep_length[k]), 4),
                "wall_time": round(self.wall(), 3),
            })
            self.obs[k] = self.envs[k].reset()[0]
            self.ou[k] = 0.0
        self.ep_return[done], self.ep_length[done], self.ep_hits[done] = 0.0, 0, False
        self.ep_on_back[done] = 0
        self.ep_saturated[done] = 0.0
        self.ep_humanoid[done] = 0.0
        if self.param:
            self._perturb(idx)

    def _posture(self, k: int) -> dict[str, Any]:
        """Member k's torso at its episode's end (before the reset) and its share of the
        episode on its back; None off the half-cheetahs."""
        if not self.torso:
            return dict.fromkeys(POSTURE_COLUMNS)
        counted = self.ep_on_back[k] >= 0  # see load_seed_state
        return {"torso_pitch": round(torso_pitch(self.envs[k]), 4),
                "on_back_share": (round(float(self.ep_on_back[k] / self.ep_length[k]), 4)
                                  if counted else None)}

    def _humanoid(self, k: int) -> dict[str, Any]:
        """Member k's mean torso height and lean over its episode; None off the humanoid."""
        if not self.humanoid:
            return dict.fromkeys(HUMANOID_COLUMNS)
        mean = self.ep_humanoid[k] / self.ep_length[k]
        return {"torso_height": round(float(mean[0]), 4), "torso_lean": round(float(mean[1]), 4)}

    def shared_state(self) -> dict[str, Any]:
        L, replay = self.learner, self.replay.state()
        return {"adam_steps": {opt: [t.clone() for t in getattr(L, opt).steps]
                               for opt in ("actor_opt", "critic_opt")},
                "replay_ptr": replay["ptr"], "replay_size": replay["size"],
                **rng.shared_state(self.streams)}

    def seed_state(self) -> dict[str, Any]:
        L, replay = self.learner, self.replay.state()
        per_seed: dict[str, Any] = {name: dict(getattr(L, name).state_dict())
                                    for name in self._NETS}
        for opt in ("actor_opt", "critic_opt"):
            o = getattr(L, opt)
            per_seed[opt] = {"exp_avgs": list(o.exp_avgs), "exp_avg_sqs": list(o.exp_avg_sqs)}
        return {**per_seed, **L.term.state(), "param_sigma": L.param_sigma.copy(),
                "param_distance": L.param_distance.copy(),
                "updates": np.full(len(self.seeds), L.updates),
                "replay": {k: v for k, v in replay.items() if isinstance(v, np.ndarray)},
                "streams": rng.seed_state(self.streams),
                "perturb_rngs": [r.bit_generator.state for r in self.perturb_rngs],
                "envs": [env_state(e) for e in self.envs],
                "obs": self.obs.copy(), "ou": self.ou.copy(),
                "ep_return": self.ep_return.copy(), "ep_length": self.ep_length.copy(),
                "ep_hits": self.ep_hits.copy(),
                "ep_on_back": self.ep_on_back.copy(), "episodes": self.episodes.copy(),
                "ep_saturated": self.ep_saturated.copy(), "ep_humanoid": self.ep_humanoid.copy(),
                **({} if L.obs_norm is None else L.obs_norm.state())}

    def load_seed_state(self, ps: dict[str, Any], shared: dict[str, Any]) -> None:
        L = self.learner
        for name in self._NETS:
            getattr(L, name).load_state_dict(ps[name])
        for opt in ("actor_opt", "critic_opt"):
            getattr(L, opt).load_state_dict({**ps[opt], "steps": shared["adam_steps"][opt]})
        L.term.load(ps)
        L.param_sigma = np.array(ps["param_sigma"], dtype=np.float64)
        # older checkpoints kept parameter noise's distance in last_distance
        L.param_distance = np.array(ps.get("param_distance", ps["last_distance"]),
                                    dtype=np.float64)
        if "window" in ps:  # checkpoints from before the diagnostics have none
            L.updates = int(np.asarray(ps["updates"])[0])
        self.replay.load_state({**ps["replay"], "ptr": shared["replay_ptr"],
                                "size": shared["replay_size"]})
        rng.load_state(self.streams, ps, shared)
        for r, st in zip(self.perturb_rngs, ps["perturb_rngs"]):
            r.bit_generator.state = st
        for e, st in zip(self.envs, ps["envs"]):
            load_env_state(e, st)
        self.obs, self.ou = np.array(ps["obs"]), np.array(ps["ou"])
        # ep_ret / ep_len: their names in checkpoints written before 2026-12-18
        self.ep_return = np.array(ps["ep_return"] if "ep_return" in ps else ps["ep_ret"])
        self.ep_length = np.array(ps["ep_length"] if "ep_length" in ps else ps["ep_len"])
        self.ep_hits, self.episodes = np.array(ps["ep_hits"]), np.array(ps["episodes"])
        # a checkpoint from before the posture columns has no count: the episode under way
        # logs no share (-1) rather than one counted over part of its steps
        self.ep_on_back = np.array(ps.get("ep_on_back", np.full(len(self.seeds), -1)))
        # checkpoints from before the saturation column count the episode from here
        self.ep_saturated = np.array(ps.get("ep_saturated", np.zeros(len(self.seeds))))
        self.ep_humanoid = np.array(ps.get("ep_humanoid", np.zeros((len(self.seeds), 2))))
        if L.obs_norm is not None:
            L.obs_norm.load(ps)

    def close(self) -> None:
        for e in self.envs:
            e.close()
