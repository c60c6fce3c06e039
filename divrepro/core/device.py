"""``--device auto|cpu|cuda``: where the networks live (the replay and envs stay on the CPU)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from divrepro.core.errors import UserError

if TYPE_CHECKING:
    import torch

DEVICES = ("auto", "cpu", "cuda")


def resolve_device(name: str) -> torch.device:
    """``auto`` is CUDA when torch sees a GPU, else the CPU; ``cuda`` without one is an error."""
    import torch  # here, so that the CLI's --help does not wait for torch

    if name not in DEVICES:
        raise UserError(f"unknown --device {name!r}; choose from {', '.join(DEVICES)}")
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name == "cuda" and not torch.cuda.is_available():
        raise UserError("--device cuda: torch sees no CUDA GPU here (use --device cpu or auto)")
    return torch.device(name)
