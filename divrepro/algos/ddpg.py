"""DDPG with plug-in exploration: OU action noise, parameter noise, and diversity (Div-DDPG).

One learner for E seeds at once (E = 1 is the single-seed path), as dqn.py; the training loop
is ddpg_trainer.py. Methods:
- ``ddpg-ou``: Eq. (2) actor, OU noise on actions (Lillicrap et al. 2016).
- ``ddpg-param``: adaptive parameter-space noise (Plappert et al.).

Every method runs on the network and schedule of OpenAI Baselines' DDPG (2018), on which the
paper built its baselines: layer norm in actor and critic, observation normalisation, critic
L2 1e-2, 50 gradient steps per 100 env steps (``layer_norm``, ``obs_norm``, ``critic_l2``,
``train_steps`` per ``rollout_steps``); the section's ``round1`` network turns them off, as
the first two reproductions ran (layer norm for parameter noise only, one update per step).
- ``ddpg-div-dis`` / ``ddpg-div-linear``: Eq. (6), L = -Q(s, pi(s)) - alpha clip(MSE(pi(s), a')),
  with a' the action stored in the replay, alpha by Eq. (8) or linearly; no action noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import torch

from divrepro.core import rng
from divrepro.core.backward import backward
from divrepro.core.config import DiversityConfig, MethodConfig, check_ranges
from divrepro.core.diversity_term import DiversityTerm
from divrepro.core.flat import FlatParams, soft_update
from divrepro.core.members import member_configs
from divrepro.core.nets import EnsembleMLP, seed_generators
from divrepro.core.obs_norm import RunningObsNorm
from divrepro.core.optim import LeanAdam
from divrepro.diversity import action_mse

METHODS = ("ddpg-ou", "ddpg-param", "ddpg-div-linear", "ddpg-div-dis")
ACTION_SPACES = ("unit", "env")  # DDPGConfig.actions


@dataclass(frozen=True)
class DDPGConfig(MethodConfig):
    """Defaults are OpenAI Baselines' DDPG (its ddpg/ code) unless REPRODUCE.md says otherwise."""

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
    param_adapt_every: int = 50  # updates between two adaptations of parameter noise
    # OpenAI Baselines' DDPG network and schedule (baselines/ddpg/main.py, training.py, 2018)
    layer_norm: bool = True
    obs_norm: bool = True
    critic_l2: float = 1e-2  # on the critic's hidden weights, as Baselines' critic_l2_reg
    rollout_steps: int = 100  # env steps of a cycle (nb_rollout_steps) ...
    train_steps: int = 50  # ... then this many updates (nb_train_steps)
    # ``unit``: Baselines' action space (ddpg/training.py: "as far as DDPG is concerned, every
    # action is in [-1, 1]"): actor, noise, replay, critic and Eq. 6's D see a in [-1, 1],
    # the env gets a * high; so OU's sigma, parameter noise's delta and Div-DDPG's c and
    # delta mean the same on every task. ``env``: the learner in the env's units (round 1, and
    # round 2's first Pusher and Thrower cells), where D on a [-2, 2] task is 4x its
    # [-1, 1] value. The two are the same arithmetic on a task whose bounds are +-1.
    actions: str = "unit"
    div: DiversityConfig = field(
        default_factory=lambda: DiversityConfig(alpha_max=100.0, delta=0.04, clip_c=0.5))

    def __post_init__(self) -> None:
        super().__post_init__()
        check_ranges(self, positive=("batch_size", "buffer_size",
                                     "param_delta", "param_sigma_init", "param_adapt_every",
                                     "ou_dt", "rollout_steps", "train_steps"),
                     non_negative=("actor_lr", "critic_lr", "learning_starts", "ou_sigma",
                                   "ou_theta", "critic_l2"),
                     unit=("gamma", "tau"))
        if self.actions not in ACTION_SPACES:
            raise ValueError(f"unknown actions {self.actions!r}; choose from "
                             f"{', '.join(ACTION_SPACES)}")


def ou_step(x: np.ndarray, theta: float, sigma: float | np.ndarray, dt: float,
            normal: np.ndarray) -> np.ndarray:
    """One Ornstein-Uhlenbeck step towards 0: x + theta (0 - x) dt + sigma sqrt(dt) N(0, 1)."""
    return x - theta * x * dt + sigma * math.sqrt(dt) * normal


def adapt_param_sigma(sigma: np.ndarray, distance: np.ndarray, delta: float | np.ndarray
                      ) -> np.ndarray:
    """Adaptive parameter noise (Plappert et al. 2018): x1.01 if d <= delta, else /1.01."""
    return np.where(np.asarray(distance) <= delta, sigma * 1.01, sigma / 1.01)


def action_rms_distance(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """sqrt(mean((a - b)^2)) over batch and action dims: (E, B, A) x2 -> (E,)."""
    return ((a - b) ** 2).mean(dim=(1, 2)).sqrt()


def critic_loss(q: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """E[(y - Q(s, a))^2] with y = r + gamma Q'(s', pi'(s')) (Sec. 2.2). (E, B) -> (E,)."""
    return ((target - q) ** 2).mean(dim=-1)


def critic_l2_penalty(weights: list[torch.Tensor], scale: float) -> torch.Tensor:
    """scale * sum(w^2) / 2 over the critic's hidden weight matrices, per member (Baselines'
    critic_l2_reg through tf's l2_regularizer): E x (in, out) each -> (E,)."""
    return 0.5 * scale * sum((w * w).sum(dim=(1, 2)) for w in weights)


def actor_loss(q_pi: torch.Tensor) -> torch.Tensor:
    """L_actor = -E_s[Q(s, pi(s))] (Eq. 2). (E, B) -> (E,)."""
    return -q_pi.mean(dim=-1)


class DDPGLearner:
    """Actor, critic, their targets, optimisers, the diversity term and parameter noise's
    per-seed sigma.

    ``members`` (one config per member, default ``cfg`` for all) may differ in the fields of
    core/members.py: the diversity settings, OU sigma and parameter noise's target distance.
    """

    def __init__(self, cfg: DDPGConfig, seeds: list[int], obs_dim: int, act_dim: int,
                 act_scale: float, device: torch.device | str = "cpu",
                 members: list[DDPGConfig] | None = None) -> None:
        self.cfg, self.n, self.act_scale = cfg, len(seeds), act_scale
        self.members = member_configs(cfg, self.n, members)
        self.param_delta = np.array([m.param_delta for m in self.members])
        self.device = torch.device(device)
        ln = cfg.layer_norm
        a_sizes, c_sizes = [obs_dim, *cfg.hidden, act_dim], [obs_dim + act_dim, *cfg.hidden, 1]
        ga, gc = seed_generators(seeds, rng.INIT), seed_generators(seeds, rng.CRITIC_INIT)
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
        # actor and critic (and their targets) live in one flat buffer each, every element in
        # the fused kernels' vector body (core/flat.py): a member updates as it would alone,
        # whatever its batch mates; Adam is one call per network, the soft update three
        self.online = FlatParams([self.actor, self.critic])
        self.target = FlatParams([self.actor_target, self.critic_target], grads=False)
        self.actor_params = list(self.actor.parameters())
        self.actor_opt = LeanAdam(self.actor_params, lr=cfg.actor_lr,
                                  flat=self.online.segment(0))
        self.critic_opt = LeanAdam(list(self.critic.parameters()), lr=cfg.critic_lr,
                                   flat=self.online.segment(1))
        self.term = DiversityTerm(self.members, self.device)
        self.obs_norm = RunningObsNorm(self.n, obs_dim, self.device) if cfg.obs_norm else None
        # the critic's hidden weights, for its L2 penalty (not the output layer, no biases)
        self.critic_hidden = [layer.weight for layer in self.critic.layers[:-1]]
        self.param_sigma = np.full(self.n, cfg.param_sigma_init)
        self.param_distance = np.full(self.n, np.nan)  # perturbed vs plain actor (adaptation)
        self.updates = 0
        self._ones = torch.ones(self.n, device=self.device)  # d(sum of members' losses)/d loss

    # pi and q call the nets' forward directly: a module call's hook checks cost a few
    # percent of a lone seed's update, and these nets have no hooks
    def pi(self, net: EnsembleMLP, obs: torch.Tensor) -> torch.Tensor:
        a = torch.tanh(net.forward(obs))
        return a if self.act_scale == 1.0 else a * self.act_scale  # x 1 is exact: one op less

    def q(self, net: EnsembleMLP, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        return net.forward(torch.cat([obs, act], dim=-1)).squeeze(-1)

    def norm(self, obs: torch.Tensor) -> torch.Tensor:
        """The networks' input: ``obs`` normalised when ``obs_norm`` (core/obs_norm.py)."""
        return obs if self.obs_norm is None else self.obs_norm(obs)

    @torch.no_grad()
    def act(self, obs: np.ndarray, perturbed: bool) -> np.ndarray:
        x = self.norm(torch.from_numpy(obs).unsqueeze(1).to(self.device))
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
        obs, next_obs = self.norm(batch["obs"]), self.norm(batch["next_obs"])
        with torch.no_grad():
            q_next = self.q(self.critic_target, next_obs, self.pi(self.actor_target, next_obs))
            y = batch["rewards"] + cfg.gamma * (1.0 - batch["terminated"]) * q_next
        loss_c = critic_loss(self.q(self.critic, obs, batch["actions"]), y)
        if cfg.critic_l2:
            loss_c = loss_c + critic_l2_penalty(self.critic_hidden, cfg.critic_l2)
        self.critic_opt.zero_grad()
        backward(loss_c, self._ones)  # = loss_c.sum().backward(): members' losses summed
        self.critic_opt.step()

        pi = self.pi(self.actor, obs)
        loss_a = actor_loss(self.q(self.critic, obs, pi))
        if self.term.active:  # Eq. (6): -Q(s, pi(s)) - alpha E[clip(MSE(pi(s), a'), c)]
            distance = action_mse(pi, batch["actions"])  # prior actions a' from the replay
            loss_a = self.term.loss(loss_a, distance, pi, step, self.updates)
        self.updates += 1
        self.actor_opt.zero_grad()
        # the actor's parameters only: the critic's gradients would be thrown away
        backward(loss_a, self._ones, inputs=self.actor_params)
        self.actor_opt.step()
        soft_update(self.target, self.online, cfg.tau)

    @torch.no_grad()
    def adapt_param_noise(self, obs: torch.Tensor) -> None:
        obs = self.norm(obs)
        d = action_rms_distance(self.pi(self.perturbed, obs), self.pi(self.actor, obs))
        self.param_distance = d.cpu().numpy().astype(np.float64)
        self.param_sigma = adapt_param_sigma(self.param_sigma, self.param_distance,
                                             self.param_delta)
