"""What every learner's frozen dataclass config shares: the method check and a JSON-ready dict."""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar


class MethodConfig:
    """Mixin for ``@dataclass(frozen=True)`` configs with a ``method`` field.

    Subclasses set (unannotated, so they are not dataclass fields) ``methods``, the names
    they accept, and ``diversity_rules``, which method uses which diversity rule.
    """

    methods: ClassVar[tuple[str, ...]] = ()
    diversity_rules: ClassVar[dict[str, str]] = {}

    def __post_init__(self) -> None:
        method = self.method  # type: ignore[attr-defined]
        if method not in self.methods:
            raise ValueError(f"unknown method {method!r}; choose from {', '.join(self.methods)}")

    @property
    def diversity(self) -> str | None:
        """The diversity rule of this method (e.g. ``distance``), or None for a baseline."""
        return self.diversity_rules.get(self.method)  # type: ignore[attr-defined]

    def to_dict(self) -> dict[str, Any]:
        """The fields, tuples as lists (as they read back from config.json)."""
        return {k: list(v) if isinstance(v, tuple) else v
                for k, v in dataclasses.asdict(self).items()}  # type: ignore[call-overload]
