"""The DQN trainer: the training loop every variant shares, and the two ways it collects.

:class:`DQNTrainer` is the loop every DQN variant shares: act, store, learn every
``train_freq`` steps after ``learning_starts``, copy the target every ``target_update``. Its two
collectors differ in what the env and the replay are:

- :class:`VectorDQNTrainer`: E seeds of a numpy vector env (the gridworld) in lockstep, an
  :class:`EnsembleReplay`, and every random draw from the seed's own named stream (core/rng.py),
  so seed k trains the same alone or batched.
- :class:`FrameDQNTrainer`: one seed on ALE (or CartPole), a :class:`FrameReplay` that stores
  each frame once, clipped rewards and a life loss as terminal (the Nature DQN's protocol).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import gymnasium as gym
import numpy as np
import torch

from divrepro.algos.cnn import QNetwork
from divrepro.algos.dqn import DQNConfig, DQNLearner, SingleNet
from divrepro.algos.icm import ICM
from divrepro.core import rng
from divrepro.core.frame_replay import FrameReplay
from divrepro.core.nets import EnsembleMLP, seed_generators
from divrepro.core.noisy import reset_noise
from divrepro.core.progress import PROGRESS_COLUMNS, with_diagnostics
from divrepro.core.replay import EnsembleReplay
from divrepro.core.trainer import Trainer
from divrepro.diversity import linear_schedule
from divrepro.envs.atari import FRAME_SKIP, EpisodeTracker, as_batch, obs_shape

# progress.csv of a DQN run: the common columns, then the diversity diagnostics
DQN_COLUMNS = with_diagnostics(PROGRESS_COLUMNS)


class VecEnv(Protocol):
    """What the vector collector needs of an environment: E copies stepped at once, auto-reset."""

    n: int

    def reset(self) -> np.ndarray: ...

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]: ...

    def state(self) -> dict[str, Any]: ...

    def load_state(self, state: dict[str, Any]) -> None: ...


class DQNTrainer(Trainer):
    """The shared loop; a collector implements :meth:`collect` and :meth:`sample`."""

    columns = DQN_COLUMNS

    def __init__(self, cfg: DQNConfig, seeds: list[int], learner: DQNLearner) -> None:
        super().__init__(seeds, cfg.total_steps)
        self.cfg, self.learner = cfg, learner
        self.episodes = np.zeros(len(seeds), dtype=np.int64)
        members = learner.members  # each member's own schedule (core/members.py)
        self.eps_start = np.array([m.eps_start for m in members], dtype=np.float64)
        self.eps_final = np.array([m.eps_final for m in members], dtype=np.float64)
        self.eps_steps = np.array([int(m.exploration_fraction * m.total_steps)
                                   for m in members], dtype=np.int64)

    def epsilon(self, step: int) -> np.ndarray:
        """Each member's epsilon at ``step``, decayed linearly (E,): 0 for Noisy-DQN."""
        if self.cfg.noisy:
            return np.zeros(len(self.seeds))
        return np.asarray(linear_schedule(step, self.eps_start, self.eps_final, self.eps_steps))

    def collect(self, step: int) -> None:
        """Act once in every seed's env, store the transitions, log finished episodes."""
        raise NotImplementedError

    def sample(self) -> dict[str, torch.Tensor] | None:
        """A (E, B, ...) batch, or None while the replay cannot give one."""
        raise NotImplementedError

    def advance(self) -> None:
        cfg, step = self.cfg, self.step
        self.collect(step)
        if step >= cfg.learning_starts and step % cfg.train_freq == 0:
            batch = self.sample()
            if batch is not None:
                self.learner.update(batch, step)
        if step % cfg.target_update == 0:
            self.learner.sync_target()
        self.step = step + 1

    def log_episode(self, k: int, step: int, ret: float, length: int, success: int | None,
                    epsilon: float, **extra: Any) -> None:
        self.episodes[k] += 1
        self.rows[k].append({
            "step": step + 1, **extra, "episode": int(self.episodes[k]), "return": ret,
            "length": length, "success": success,
            "epsilon": None if self.cfg.noisy else round(epsilon, 6),
            **self.learner.term.log_columns(k), "wall_time": round(self.wall(), 3)})

    def shared_state(self) -> dict[str, Any]:
        return {"adam_steps": [t.clone() for t in self.learner.optimizer.steps]}

    def seed_state(self) -> dict[str, Any]:
        return {"learner": self.learner.state(), "episodes": self.episodes.copy()}

    def load_seed_state(self, per_seed: dict[str, Any], shared: dict[str, Any]) -> None:
        self.learner.load(per_seed["learner"], shared["adam_steps"])
        self.episodes = np.array(per_seed["episodes"])


class VectorDQNTrainer(DQNTrainer):
    """E seeds of a vector env in lockstep. ``encode`` maps raw observations (E, ...) to
    float32 network inputs (E, obs_dim)."""

    # the gridworld's ReLU MLPs: 25-30% faster, the committed Table 1 logs unchanged
    flush_denormal_floats = True

    def __init__(self, cfg: DQNConfig, env: VecEnv, seeds: list[int],
                 encode: Callable[[np.ndarray], np.ndarray], obs_dim: int,
                 n_actions: int, members: list[DQNConfig] | None = None) -> None:
        n = len(seeds)
        if env.n != n:
            raise ValueError(f"env has {env.n} copies but {n} seeds were given")
        sizes = [obs_dim, *cfg.hidden, n_actions]
        gens = seed_generators(seeds, rng.INIT)
        sigma0s = [m.noisy_sigma0 for m in members] if members else cfg.noisy_sigma0
        learner = DQNLearner(
            cfg, n, lambda: EnsembleMLP(sizes, gens, noisy=cfg.noisy, sigma0=sigma0s),
            ensemble=True, members=members)
        super().__init__(cfg, seeds, learner)
        self.env, self.encode, self.n_actions = env, encode, n_actions
        self.replay = EnsembleReplay(n, cfg.buffer_size, obs_dim, n_actions)
        self.streams = {
            "epsilon": rng.SeedStreams(seeds, rng.EPSILON, ()),
            "action": rng.SeedStreams(seeds, rng.RANDOM_ACTION, ()),
            "replay": rng.SeedStreams(seeds, rng.REPLAY, (cfg.batch_size,)),
        }
        if cfg.noisy:  # per step: acting, online and target noise
            self.streams["noise"] = rng.SeedStreams(
                seeds, rng.NOISE, (3, learner.online.noise_dim), kind="normal")
        self.ep_return = np.zeros(n)
        self.ep_length = np.zeros(n, dtype=np.int64)
        self.obs = encode(env.reset())
        self._noise: np.ndarray | None = None

    def collect(self, step: int) -> None:
        cfg, learner = self.cfg, self.learner
        if cfg.noisy:
            self._noise = self.streams["noise"].next()
            learner.online.set_noise(torch.from_numpy(self._noise[:, 0]))
        q = learner.q_values(self.obs)
        actions = q.argmax(axis=1)
        epsilon = self.epsilon(step)
        if not cfg.noisy:
            explore = self.streams["epsilon"].next() < epsilon
            random_actions = (self.streams["action"].next() * self.n_actions).astype(np.int64)
            actions = np.where(explore, random_actions, actions)
        raw_next, reward, terminated, truncated, raw_obs = self.env.step(actions)
        self.replay.add(self.obs, actions, reward, self.encode(raw_next), terminated, q)
        self.obs = self.encode(raw_obs)
        self.ep_return += reward
        self.ep_length += 1
        done = terminated | truncated
        for k in np.flatnonzero(done):
            self.log_episode(k, step, float(self.ep_return[k]), int(self.ep_length[k]),
                             int(bool(terminated[k]) and reward[k] >= 1.0), float(epsilon[k]))
        self.ep_return[done] = 0.0
        self.ep_length[done] = 0

    def sample(self) -> dict[str, torch.Tensor]:
        batch = self.replay.sample(self.streams["replay"].next())
        if self._noise is not None:
            self.learner.online.set_noise(torch.from_numpy(self._noise[:, 1]))
            self.learner.target.set_noise(torch.from_numpy(self._noise[:, 2]))
        return batch

    def shared_state(self) -> dict[str, Any]:
        replay = self.replay.state()
        return {**super().shared_state(), "replay_ptr": replay["ptr"],
                "replay_size": replay["size"], **rng.shared_state(self.streams)}

    def seed_state(self) -> dict[str, Any]:
        replay = self.replay.state()
        return {**super().seed_state(),
                "replay": {k: v for k, v in replay.items() if isinstance(v, np.ndarray)},
                "env": self.env.state(), "obs": self.obs.copy(),
                "ep_return": self.ep_return.copy(), "ep_length": self.ep_length.copy(),
                "streams": rng.seed_state(self.streams)}

    def load_seed_state(self, per_seed: dict[str, Any], shared: dict[str, Any]) -> None:
        super().load_seed_state(per_seed, shared)
        self.replay.load_state({**per_seed["replay"], "ptr": shared["replay_ptr"],
                                "size": shared["replay_size"]})
        self.env.load_state(per_seed["env"])
        self.obs = np.array(per_seed["obs"])
        self.ep_return = np.array(per_seed["ep_return"])
        self.ep_length = np.array(per_seed["ep_length"])
        rng.load_state(self.streams, per_seed, shared)


class FrameDQNTrainer(DQNTrainer):
    """One seed on ``make_env()`` (ALE frames or CartPole); resumable, though a resumed run
    starts a fresh episode (the env's own state is not saved)."""

    columns = ("step", "frames", *DQN_COLUMNS[1:])

    def __init__(self, cfg: DQNConfig, make_env: Callable[[], gym.vector.VectorEnv],
                 seed: int, device: torch.device | str = "cpu") -> None:
        env = make_env()
        shape, n_actions = obs_shape(env), int(env.single_action_space.n)
        with rng.torch_init(seed):  # the CNN's default initialisers draw from the INIT stream
            learner = DQNLearner(
                cfg, 1,
                lambda: SingleNet(QNetwork(shape, n_actions, noisy=cfg.noisy,
                                           hidden=cfg.hidden[-1])),
                ensemble=False, device=device,
                make_icm=(lambda: ICM(shape, n_actions)) if cfg.method == "curiosity-dqn" else None)
        super().__init__(cfg, [seed], learner)
        self.seed, self.env, self.n_actions = seed, env, n_actions
        dtype = np.uint8 if len(shape) == 3 else np.float32
        self.replay = FrameReplay(min(cfg.buffer_size, cfg.total_steps), shape[1:], shape[0],
                                  n_actions, dtype)
        # one named stream per purpose, as in the vector collector (core/rng.py)
        self.eps_rng = rng.numpy_stream(seed, rng.EPSILON)
        self.action_rng = rng.numpy_stream(seed, rng.RANDOM_ACTION)
        self.replay_rng = rng.numpy_stream(seed, rng.REPLAY)
        self.gen = rng.torch_stream(seed, rng.NOISE)
        self.no_prior = np.zeros(n_actions, dtype=np.float32)
        self._start_episodes()

    def _start_episodes(self) -> None:
        self.obs = as_batch(self.env.reset(seed=self.seed + 1000 * int(self.episodes[0]))[0])
        self.first = True
        self.tracker = EpisodeTracker(1)
        if self.cfg.noisy:
            reset_noise(self.learner.online, self.gen)

    def collect(self, step: int) -> None:
        cfg = self.cfg
        self.replay.add_state(self.obs[0], self.first)
        eps = float(self.epsilon(step)[0])
        explore = self.eps_rng.random() < eps
        if explore and not self.learner.term.active:
            q = self.no_prior  # only Div-DQN reads Q' back: no forward pass on random steps
        else:
            q = self.learner.q_values(self.obs)[0]
        action = int(self.action_rng.integers(self.n_actions)) if explore else int(q.argmax())
        next_obs, reward, term, trunc, info = self.env.step(np.array([action]))
        done = np.logical_or(term, trunc)
        lost, ended = self.tracker.step(reward, done, info)
        r = float(np.sign(reward[0])) if cfg.clip_rewards else float(reward[0])
        self.replay.record(action, r, bool(done[0] or (cfg.life_loss_terminal and lost[0])), q)
        self.obs, self.first = as_batch(next_obs), bool(done[0])
        for _k, ret, length in ended:
            self.log_episode(0, step, ret, length, None, eps, frames=(step + 1) * FRAME_SKIP)

    def sample(self) -> dict[str, torch.Tensor] | None:
        if self.replay.valid_indices() < self.cfg.batch_size:
            return None
        batch = self.replay.sample(self.replay_rng, self.cfg.batch_size)
        if self.cfg.noisy:  # new noise for every update, online then target
            reset_noise(self.learner.online, self.gen)
            reset_noise(self.learner.target, self.gen)
        return batch

    def _numpy_streams(self) -> tuple[np.random.Generator, ...]:
        return self.eps_rng, self.action_rng, self.replay_rng

    def seed_state(self) -> dict[str, Any]:
        return {**super().seed_state(), "replay": [self.replay.state()],
                "rngs": [[g.bit_generator.state for g in self._numpy_streams()]],
                "gen": [self.gen.get_state().numpy()]}

    def load_seed_state(self, per_seed: dict[str, Any], shared: dict[str, Any]) -> None:
        super().load_seed_state(per_seed, shared)
        self.replay.load_state(per_seed["replay"][0])
        for g, st in zip(self._numpy_streams(), per_seed["rngs"][0]):
            g.bit_generator.state = st
        self.gen.set_state(torch.from_numpy(per_seed["gen"][0]))
        self._start_episodes()

    def close(self) -> None:
        self.env.close()
