"""The paper's sections: what each runs (cells, budgets, defaults) and how one cell is trained.

``SECTIONS`` maps a section's name to its :class:`~divrepro.sections.base.Section`; the CLI,
the sweeps (local and Ray) and the benchmarks look a section up here.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from divrepro.sections.base import Section


class _Sections(dict):
    """Imported on first use, so ``divrepro --help`` does not load torch's networks."""

    def __missing__(self, name: str) -> Section:
        import importlib

        if name not in ("gridworld", "mujoco", "atari"):
            raise KeyError(name)
        self[name] = importlib.import_module(f"divrepro.sections.{name}").SECTION
        return self[name]


SECTIONS: dict[str, Section] = _Sections()
