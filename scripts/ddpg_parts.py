"""Which part of e939048's lone-seed machinery costs DDPG's lone seed: time 3000 steps of
ddpg-ou on HalfCheetah with each part switched back (for measurement only: bits change)."""
import dataclasses
import sys
import time

import torch

import divrepro.envs  # noqa
from divrepro.algos import ddpg
from divrepro.core import nets, optim
from divrepro.sections.mujoco import SECTION

torch.set_num_threads(1)
variant = sys.argv[1]
if variant in ("no-two-member", "all"):
    nets.EnsembleLinear.forward = lambda self, x: torch.baddbmm(self.bias, x, self.weight)
if variant in ("adam-min1", "all"):
    orig = optim.LeanAdam.__init__
    def init(self, params, lr, eps=1e-8, min_block=1, **kw):
        orig(self, params, lr=lr, eps=eps, min_block=1, **kw)
    optim.LeanAdam.__init__ = init
if variant in ("lerp", "all"):
    @torch.no_grad()
    def soft(self):
        for online, targets in self._soft_pairs:
            torch._foreach_lerp_(targets, online, self.cfg.tau)
    ddpg.DDPGLearner._soft_update = soft
cfg = dataclasses.replace(SECTION.config("HalfCheetah", "ddpg-ou", 5000, SECTION.options()),
                          learning_starts=1000)
t = SECTION.make_trainer("HalfCheetah", cfg, [0], torch.device("cpu"), SECTION.options())
t.run(until=1500)
start = time.perf_counter()
t.run(until=4500)
dt = time.perf_counter() - start
print(variant, round(3000 / dt, 1))
