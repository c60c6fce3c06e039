"""What every learner's frozen dataclass config shares: the method check, the diversity settings
(:class:`DiversityConfig`, one for all four learners) and a JSON-ready dict."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, ClassVar

from divrepro.diversity import ALPHA_RULES


@dataclass(frozen=True)
class DiversityConfig:
    """The diversity term's settings (Sec. 3.3-3.4): alpha's start and bounds, Eq. (8)'s delta,
    the clip constant c, and the linear schedule's length as a fraction of the budget.

    ``rule`` is alpha's schedule: ``distance`` (Eq. 8), ``linear`` or ``fixed`` (alpha_init
    throughout); empty means the method's own (``div-dqn``: Eq. 8, ``div-dqn-linear``: linear),
    so a tuning grid can try every rule on one method.
    """

    rule: str = ""
    alpha_init: float = 1.0
    alpha_min: float = 1e-3
    alpha_max: float = 100.0
    delta: float = 1e-5
    clip_c: float = 1e-3
    decay_fraction: float = 1.0

    def __post_init__(self) -> None:
        if self.rule not in ("", *ALPHA_RULES):
            raise ValueError(f"unknown alpha rule {self.rule!r}; choose from "
                             f"{', '.join(ALPHA_RULES)}")
        check_ranges(self, positive=("clip_c", "alpha_min"),
                     non_negative=("alpha_init", "decay_fraction"))
        if self.alpha_min > self.alpha_max:
            raise ValueError(f"need alpha_min <= alpha_max, got {self.alpha_min} > "
                             f"{self.alpha_max}")


def check_ranges(cfg: Any, positive: tuple[str, ...] = (), non_negative: tuple[str, ...] = (),
                 unit: tuple[str, ...] = ()) -> None:
    """ValueError naming the first field out of its range: ``positive`` (> 0),
    ``non_negative`` (>= 0) or ``unit`` (in [0, 1]). NaN is in no range."""
    for kind, names, ok in (("positive", positive, lambda v: v > 0),
                            ("at least 0", non_negative, lambda v: v >= 0),
                            ("in [0, 1]", unit, lambda v: 0 <= v <= 1)):
        for name in names:
            value = getattr(cfg, name)
            if value is not None and not ok(value):
                raise ValueError(f"{name} must be {kind}, got {value}")


class MethodConfig:
    """Mixin for ``@dataclass(frozen=True)`` configs with ``method`` and ``div`` fields.

    Subclasses set (unannotated, so they are not dataclass fields) ``methods``, the names
    they accept, and ``diversity_rules``, which method uses which alpha rule.
    """

    methods: ClassVar[tuple[str, ...]] = ()
    diversity_rules: ClassVar[dict[str, str]] = {}
    # methods that may train as members of one ensemble (core/members.py): the same network
    # and loop, differing only in member settings; every other method trains with its own
    ensemble_methods: ClassVar[tuple[tuple[str, ...], ...]] = ()

    def __post_init__(self) -> None:
        method = self.method  # type: ignore[attr-defined]
        if method not in self.methods:
            raise ValueError(f"unknown method {method!r}; choose from {', '.join(self.methods)}")

    @property
    def member_kind(self) -> str:
        """The methods this one may share an ensemble with, as one name."""
        method = self.method  # type: ignore[attr-defined]
        return next(("+".join(g) for g in self.ensemble_methods if method in g), method)

    @property
    def diversity(self) -> str | None:
        """The alpha rule of this method (``distance``, ``linear`` or ``fixed``: ``div.rule`` if
        set, else the method's own), or None for a baseline."""
        own = self.diversity_rules.get(self.method)  # type: ignore[attr-defined]
        return None if own is None else (self.div.rule or own)  # type: ignore[attr-defined]

    def to_dict(self) -> dict[str, Any]:
        """The fields, tuples as lists (as they read back from config.json)."""
        def plain(v: Any) -> Any:
            if isinstance(v, dict):
                return {k: plain(x) for k, x in v.items()}
            return list(v) if isinstance(v, tuple) else v

        return plain(dataclasses.asdict(self))  # type: ignore[call-overload]
