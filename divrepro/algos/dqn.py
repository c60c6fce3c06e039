"""DQN with plug-in exploration, one learner for the gridworld (Sec. 4.2) and Atari (Sec. 4.3).

Read top to bottom: the config, the paper's losses (one function per equation), and the
learner's update. The learner trains E seeds at once as an ensemble (E = 1 is the single-seed
path, and Atari's CNN is one member); each seed keeps its own network, replay, random streams,
epsilon and alpha. How transitions are collected (the numpy vector gridworld, or ALE with the
frame-once replay) is the part that differs: algos/dqn_trainer.py. The diversity term's
state (alpha, its rule, c, the diagnostics) is core/diversity_term.DiversityTerm.

Methods (``DQNConfig.method``):
- ``dqn``: Eq. (1) with epsilon-greedy exploration.
- ``noisy-dqn``: Eq. (1) with factorised NoisyLinear layers and no epsilon.
- ``curiosity-dqn``: the TD target uses r + r^i, r^i from the ICM (icm.py) on the same batch.
- ``div-dqn`` / ``div-dqn-dis``: Eq. (5), D clipped to [-c, c]; alpha by the distance-based
  rule (Eq. 8) unless ``div.rule`` says otherwise (the gridworld's and Atari's names for the
  same method; Table 1's tuned preset holds alpha fixed: sections/gridworld.py PRESETS).
- ``div-dqn-linear``: Eq. (5), alpha linearly annealed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from divrepro.algos.icm import ICM
from divrepro.core.config import DiversityConfig, MethodConfig, check_ranges
from divrepro.core.diversity_term import DiversityTerm
from divrepro.core.members import member_configs
from divrepro.core.optim import SIMD_BLOCK, member_adam
from divrepro.core.precision import autocast, check_precision
from divrepro.diversity import softmax_policy_kl

METHODS = ("dqn", "noisy-dqn", "curiosity-dqn", "div-dqn", "div-dqn-dis", "div-dqn-linear")
LOSSES = ("mse", "huber")


@dataclass(frozen=True)
class DQNConfig(MethodConfig):
    """Hyper-parameters; defaults are OpenAI Baselines' deepq defaults (the gridworld's).

    The Atari preset (sections/atari.py) changes them to the Nature DQN's: Huber loss,
    gradient norm 10, Adam eps 1.5e-4, clipped rewards, a life loss as terminal.
    """

    methods = METHODS
    diversity_rules = {"div-dqn": "distance", "div-dqn-dis": "distance",
                       "div-dqn-linear": "linear"}
    # one network and loop: DQN members are Div-DQN members at alpha 0 (core/members.py)
    ensemble_methods = (("dqn", "div-dqn", "div-dqn-dis", "div-dqn-linear"),)

    method: str = "dqn"
    total_steps: int = 100_000
    hidden: tuple[int, ...] = (64, 64)
    lr: float = 5e-4
    adam_eps: float = 1e-8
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
    loss: str = "mse"
    max_grad_norm: float | None = None
    double_q: bool = False
    clip_rewards: bool = False
    life_loss_terminal: bool = False
    precision: str = "fp32"  # "bf16": the update's forward passes under autocast (precision.py)
    div: DiversityConfig = field(default_factory=DiversityConfig)

    def __post_init__(self) -> None:
        super().__post_init__()
        check_precision(self.precision)
        check_ranges(self, positive=("adam_eps", "buffer_size", "batch_size", "train_freq",
                                     "target_update", "noisy_sigma0", "max_grad_norm"),
                     non_negative=("lr", "learning_starts", "exploration_fraction"),
                     unit=("gamma", "eps_start", "eps_final"))
        if self.loss not in LOSSES:
            raise ValueError(f"unknown loss {self.loss!r}; choose from {', '.join(LOSSES)}")

    @property
    def noisy(self) -> bool:
        return self.method == "noisy-dqn"


def td_target(reward: torch.Tensor, terminated: torch.Tensor, q_next: torch.Tensor,
              gamma: float, q_next_online: torch.Tensor | None = None) -> torch.Tensor:
    """y = r + gamma max_a' Q(s', a'; theta^-), no bootstrap past a terminal state (Eq. 1).

    With ``q_next_online`` (double Q-learning, van Hasselt et al. 2016) the target network
    evaluates the online network's argmax instead. Shapes: (E, B), (E, B), (E, B, A) -> (E, B).
    Time-limit truncation still bootstraps.
    """
    if q_next_online is None:
        best = q_next.max(dim=-1).values
    else:
        best = q_next.gather(-1, q_next_online.argmax(dim=-1, keepdim=True)).squeeze(-1)
    return reward + gamma * (1.0 - terminated) * best


def td_loss(q_sa: torch.Tensor, target: torch.Tensor, kind: str = "mse") -> torch.Tensor:
    """L_DQN = E[(y - Q(s, a; theta))^2] (Eq. 1), or its Huber form. (E, B), (E, B) -> (E,)."""
    if kind == "huber":
        return F.smooth_l1_loss(q_sa, target, reduction="none").mean(dim=-1)
    return ((target - q_sa) ** 2).mean(dim=-1)


def eq5_distance(q_all: torch.Tensor, q_prior: torch.Tensor) -> torch.Tensor:
    """Eq. (5)'s D: D_KL(softmax Q(s, .) || softmax Q'(s, .)), Q' stored with the transition.
    L_D = L_DQN - alpha E[clip(D, c)] is then the diversity term's (core/diversity_term.py).

    Shapes: (E, B, A) x2 -> (E, B).
    """
    return softmax_policy_kl(q_all, q_prior)


class SingleNet(nn.Module):
    """One network (Atari's CNN) seen as a one-member ensemble: (1, B, ...) -> (1, B, A)."""

    def __init__(self, net: nn.Module) -> None:
        super().__init__()
        self.net = net

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x[0]).unsqueeze(0)


def clip_grad_norm(params: list[nn.Parameter], max_norm: float, ensemble: bool) -> None:
    """Scale gradients to norm at most ``max_norm``: per member for an ensemble's stacked
    weights (so a seed's clipping never depends on its batch mates), else torch's own."""
    if not ensemble:
        torch.nn.utils.clip_grad_norm_(params, max_norm)
        return
    grads = [p.grad for p in params if p.grad is not None]
    sq = torch.stack([g.flatten(1).pow(2).sum(1) for g in grads]).sum(0)  # (E,)
    scale = (max_norm / (sq.sqrt() + 1e-6)).clamp(max=1.0)
    for g in grads:
        g.mul_(scale.view(-1, *([1] * (g.dim() - 1))))


class DQNLearner:
    """Online and target networks, Adam, the optional ICM, and the diversity term, for E seeds.

    ``make_net()`` builds one network mapping (E, B, *obs) to (E, B, A); it is called twice
    (online, then target) so each seed's initial weights come from its own stream.
    ``members`` (one config per member, default ``cfg`` for all) may differ in the fields of
    core/members.py: alpha rule, alpha_0, bounds, delta and c (the term's, per member) and the
    epsilon schedule (read by the trainer, dqn_trainer.py).
    """

    def __init__(self, cfg: DQNConfig, n: int, make_net: Callable[[], nn.Module], ensemble: bool,
                 device: torch.device | str = "cpu",
                 make_icm: Callable[[], ICM] | None = None,
                 members: list[DQNConfig] | None = None) -> None:
        self.cfg, self.n, self.ensemble = cfg, n, ensemble
        self.members = member_configs(cfg, n, members)
        self.device = torch.device(device)
        self.online = make_net().to(self.device)
        self.target = make_net().to(self.device)
        self.target.load_state_dict(self.online.state_dict())
        self.target.requires_grad_(False)
        # an ensemble's small tensors go through the fused kernel's vector body (optim.py);
        # members may have learning rates of their own (core/members.py)
        self.optimizer = member_adam(list(self.online.parameters()),
                                     [m.lr for m in self.members], eps=cfg.adam_eps,
                                     min_block=SIMD_BLOCK if ensemble else 1)
        # built after the Q-networks: they draw their initial weights first
        self.icm = make_icm().to(self.device) if make_icm is not None else None
        self.icm_opt = (torch.optim.Adam(self.icm.parameters(), lr=cfg.lr)
                        if self.icm is not None else None)
        self.term = DiversityTerm(self.members, self.device)
        self.updates = 0

    @torch.no_grad()
    def q_values(self, obs: np.ndarray) -> np.ndarray:
        """Q(s, .) for one observation per seed: (E, *obs) -> (E, A)."""
        x = torch.from_numpy(obs).unsqueeze(1).to(self.device)
        return self.online(x).squeeze(1).cpu().numpy()

    def intrinsic_reward(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        """Train the ICM on the batch; r^i for the TD target (Pathak et al. 2017). -> (E, B)."""
        assert self.icm is not None and self.icm_opt is not None and self.n == 1
        loss, r_int, _ = self.icm(batch["obs"][0], batch["next_obs"][0], batch["actions"][0])
        self.icm_opt.zero_grad()
        loss.backward()
        self.icm_opt.step()
        return r_int.unsqueeze(0)

    def update(self, batch: dict[str, torch.Tensor], step: int) -> None:
        """One gradient step of Eq. (1), or of Eq. (5) for the diversity methods.

        ``batch`` holds (E, B, ...) tensors: obs, actions, rewards, next_obs, terminated and,
        for Div-DQN, q_prior (Q'(s, .) stored with the transition).
        """
        cfg = self.cfg
        batch = {k: v.to(self.device) for k, v in batch.items()}
        rewards = batch["rewards"]
        if self.icm is not None:
            rewards = rewards + self.intrinsic_reward(batch)
        amp = autocast(self.device, cfg.precision)
        with torch.no_grad(), amp:  # td_target's ops are elementwise: autocast leaves them fp32
            next_online = self.online(batch["next_obs"]).float() if cfg.double_q else None
            y = td_target(rewards, batch["terminated"], self.target(batch["next_obs"]).float(),
                          cfg.gamma, next_online)
        with amp:
            q_all = self.online(batch["obs"]).float()  # the losses in float32
        q_sa = q_all.gather(2, batch["actions"].unsqueeze(2)).squeeze(2)
        loss = td_loss(q_sa, y, cfg.loss)
        if self.term.active:  # Eq. (5): L_DQN - alpha E[clip(D, c)]
            distance = eq5_distance(q_all, batch["q_prior"])
            loss = self.term.loss(loss, distance, q_all, step, self.updates)
        self.updates += 1
        self.optimizer.zero_grad()
        loss.sum().backward()
        if cfg.max_grad_norm is not None:
            clip_grad_norm(self.optimizer.params, cfg.max_grad_norm, self.ensemble)
        self.optimizer.step()

    def sync_target(self) -> None:
        self.target.load_state_dict(self.online.state_dict())

    def state(self) -> dict[str, object]:
        """Per-seed state (seeds on the first axis); Atari's one network is one seed."""
        wrap = (lambda x: x) if self.ensemble else (lambda x: [x])
        st: dict[str, object] = {
            "online": wrap(dict(self.online.state_dict())),
            "target": wrap(dict(self.target.state_dict())),
            "exp_avgs": wrap(list(self.optimizer.exp_avgs)),
            "exp_avg_sqs": wrap(list(self.optimizer.exp_avg_sqs)),
            **self.term.state(), "updates": np.full(self.n, self.updates)}
        if self.icm is not None:
            st["icm"] = [{"net": self.icm.state_dict(), "opt": self.icm_opt.state_dict()}]
        return st

    def load(self, st: dict[str, object], adam_steps: list[torch.Tensor]) -> None:
        unwrap = (lambda x: x) if self.ensemble else (lambda x: x[0])
        self.online.load_state_dict(unwrap(st["online"]))
        self.target.load_state_dict(unwrap(st["target"]))
        self.optimizer.load_state_dict({"exp_avgs": unwrap(st["exp_avgs"]),
                                        "exp_avg_sqs": unwrap(st["exp_avg_sqs"]),
                                        "steps": adam_steps})
        self.term.load(st)
        if "window" in st:
            self.updates = int(np.asarray(st["updates"])[0])
        if self.icm is not None:
            self.icm.load_state_dict(st["icm"][0]["net"])
            self.icm_opt.load_state_dict(st["icm"][0]["opt"])
