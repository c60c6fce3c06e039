"""Where an Atari learner's time goes, on this CPU: the share of wall time spent in torch's
convolution and matrix-product kernels (forward and backward), in torch's other ops, and
outside torch (env stepping, replay, Python). Evidence for REPRODUCE.md's "Atari throughput":
a learner whose time is mostly arithmetic cannot be made much faster without changing it.

    python scripts/profile_atari.py [METHOD ...]   (default: dqn a2c div-a2c-pro)

The set-up is `divrepro bench atari`'s (Freeway, 1 torch thread, fp32, the timed steps after
its warm-up), so the shares describe the benched path.
"""

from __future__ import annotations

import dataclasses
import sys
import time

import torch
from torch.profiler import ProfilerActivity, profile

from divrepro.core.numerics import bench_keys
from divrepro.sections.atari import DQN_FAMILY, SECTION, AtariOptions

GAME, WARMUP, DQN_STEPS, A2C_STEPS = "Freeway", 1000, 1000, 8000
KERNELS = {"convolution": ("conv",), "matrix products": ("addmm", "::mm", "bmm", "linear")}


def profile_method(method: str) -> dict[str, float]:
    torch.set_num_threads(1)
    opts = AtariOptions(precision="fp32")
    steps = DQN_STEPS if method in DQN_FAMILY else A2C_STEPS
    cfg = SECTION.config(GAME, method, WARMUP + steps, opts)
    if method in DQN_FAMILY:
        cfg = dataclasses.replace(cfg, learning_starts=WARMUP, buffer_size=WARMUP + steps)
    trainer = SECTION.make_trainer(GAME, cfg, [0], torch.device("cpu"), opts)
    trainer.run(until=WARMUP)
    done = trainer.step
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        start = time.perf_counter()
        trainer.run()
        wall = time.perf_counter() - start
    trainer.close()
    shares = {"steps/s": (trainer.step - done) / wall}
    events = prof.key_averages()
    for label, keys in KERNELS.items():
        # self time only, so nested calls (convolution -> mkldnn_convolution) count once
        us = sum(e.self_cpu_time_total for e in events
                 if any(k in e.key.lower() for k in keys))
        shares[label] = us / 1e6 / wall
    torch_s = sum(e.self_cpu_time_total for e in events) / 1e6 / wall
    shares["other torch ops"] = torch_s - shares["convolution"] - shares["matrix products"]
    shares["outside torch"] = 1.0 - torch_s  # env stepping, replay, Python
    return shares


def main(methods: list[str]) -> None:
    print("machine:", bench_keys())
    print("(the profiler's own overhead lowers steps/s: the shares are the figure)")
    for m in methods:
        s = profile_method(m)
        print(f"{m:14s} {s['steps/s']:7.1f} steps/s  " + "  ".join(
            f"{k} {v:.0%}" for k, v in s.items() if k != "steps/s"))


if __name__ == "__main__":
    main(sys.argv[1:] or ["dqn", "a2c", "div-a2c-pro"])
