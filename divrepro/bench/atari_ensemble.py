"""Does batching Atari seeds pay? One Nature-CNN DQN update for E seeds: E separate networks
one after another, against one E-member ensemble (grouped convolutions, ``groups=E``, and a
batched matmul for the heads), at batch 32 per seed, one torch thread.

Run: python -m divrepro.bench.atari_ensemble [E ...]   (default 2 4)
"""

from __future__ import annotations

import sys
import time

import torch
from torch import nn
from torch.nn import functional as F

from divrepro.algos.cnn import QNetwork


class GroupedQ(nn.Module):
    """E Nature-CNN Q-networks as one: (E, B, 4, 84, 84) -> (E, B, A)."""

    def __init__(self, e: int, n_actions: int) -> None:
        super().__init__()
        self.e = e
        self.convs = nn.Sequential(
            nn.Conv2d(4 * e, 32 * e, 8, 4, groups=e), nn.ReLU(),
            nn.Conv2d(32 * e, 64 * e, 4, 2, groups=e), nn.ReLU(),
            nn.Conv2d(64 * e, 64 * e, 3, 1, groups=e), nn.ReLU())
        self.convs.to(memory_format=torch.channels_last)
        self.w1 = nn.Parameter(torch.randn(e, 3136, 512) * 0.01)
        self.w2 = nn.Parameter(torch.randn(e, 512, n_actions) * 0.01)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        e, b = x.shape[:2]
        x = (x.float() / 255.0).transpose(0, 1).reshape(b, e * 4, 84, 84)
        h = self.convs(x.contiguous(memory_format=torch.channels_last))  # (B, E*64, 7, 7)
        h = h.reshape(b, e, 3136).transpose(0, 1)  # (E, B, 3136)
        return torch.bmm(F.relu(torch.bmm(h, self.w1)), self.w2)


def _time(step: object, reps: int = 20) -> float:
    for _ in range(3):
        step()  # type: ignore[operator]
    start = time.perf_counter()
    for _ in range(reps):
        step()  # type: ignore[operator]
    return (time.perf_counter() - start) / reps * 1000


def main(sizes: list[int]) -> None:
    torch.set_num_threads(1)
    n_actions, batch = 3, 32
    single = QNetwork((4, 84, 84), n_actions)
    opt = torch.optim.Adam(single.parameters(), lr=1e-4)
    x1 = torch.randint(0, 255, (batch, 4, 84, 84), dtype=torch.uint8)

    def one() -> None:
        opt.zero_grad()
        single(x1).pow(2).mean().backward()
        opt.step()

    t1 = _time(one)
    print(f"one seed: {t1:.1f} ms per update")
    for e in sizes:
        net = GroupedQ(e, n_actions)
        opt_e = torch.optim.Adam(net.parameters(), lr=1e-4)
        xe = torch.randint(0, 255, (e, batch, 4, 84, 84), dtype=torch.uint8)

        def ens(net: GroupedQ = net, opt_e: torch.optim.Adam = opt_e,
                xe: torch.Tensor = xe) -> None:
            opt_e.zero_grad()
            net(xe).pow(2).mean().backward()
            opt_e.step()

        te = _time(ens)
        print(f"{e} seeds: {e} separate updates {e * t1:.1f} ms, one {e}-member ensemble "
              f"{te:.1f} ms ({e * t1 / te:.2f}x)")


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [2, 4])
