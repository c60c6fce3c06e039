"""The settings a preset or a ``--grid`` may change, by their configs' own field names.

A *point* maps knob names to values, ``{"lr": 1e-4, "clip_c": 0.01}``; :func:`apply_point`
returns a config with them set. A knob is a field of the learner config (``lr``,
``exploration_fraction``) or of its :class:`~divrepro.core.config.DiversityConfig`
(``rule``, ``alpha_init``, ``clip_c``): one name per setting, the one ``config.json`` records.
The short names of earlier versions (``eps_fraction``, ``sigma0``, ``alpha0``, ``c``) are
accepted as aliases and read back under the field name (:func:`canonical_point`).
"""

from __future__ import annotations

import dataclasses
import itertools
from typing import Any

from divrepro.core.errors import UserError

# knob -> (its path in a config: "div." for a DiversityConfig field; the value's type)
KNOBS: dict[str, tuple[str, type]] = {
    "lr": ("lr", float),
    "actor_lr": ("actor_lr", float),
    "critic_lr": ("critic_lr", float),
    "ou_sigma": ("ou_sigma", float),
    "param_delta": ("param_delta", float),
    "eps_start": ("eps_start", float),
    "eps_final": ("eps_final", float),
    "exploration_fraction": ("exploration_fraction", float),
    "noisy_sigma0": ("noisy_sigma0", float),
    "rule": ("div.rule", str),
    "alpha_init": ("div.alpha_init", float),
    "alpha_min": ("div.alpha_min", float),
    "alpha_max": ("div.alpha_max", float),
    "delta": ("div.delta", float),
    "clip_c": ("div.clip_c", float),
    "decay_fraction": ("div.decay_fraction", float),
}
ALIASES = {"eps_fraction": "exploration_fraction", "sigma0": "noisy_sigma0",
           "alpha0": "alpha_init", "c": "clip_c"}

Point = dict[str, Any]


def knob_name(name: str) -> str:
    """A knob's field name (an alias resolved); UserError for an unknown one."""
    name = ALIASES.get(name, name)
    if name not in KNOBS:
        raise UserError(f"unknown knob {name!r}; choose from {', '.join(KNOBS)}")
    return name


def canonical_point(point: Point) -> Point:
    """``point`` with every alias replaced by its field name, in the same order."""
    return {knob_name(k): v for k, v in point.items()}


def parse_grid(specs: list[str]) -> dict[str, list[Any]]:
    """``["delta=1e-5,1e-3", "c=0.01"]`` -> {"delta": [1e-05, 0.001], "clip_c": [0.01]}."""
    grid: dict[str, list[Any]] = {}
    for spec in specs:
        name, sep, values = spec.partition("=")
        if not sep or not values.strip():
            raise UserError(f"--grid wants name=v1,v2,... ; got {spec!r}")
        name = _flag_knob("--grid", name)
        if name in grid:
            raise UserError(f"--grid {name} given twice")
        grid[name] = [_flag_value("--grid", name, v) for v in values.split(",")]
    return grid


def _flag_knob(flag: str, name: str) -> str:
    """A knob's field name as ``flag`` gives it; UserError naming the flag."""
    try:
        return knob_name(name.strip())
    except UserError as err:
        raise UserError(f"{flag}: {err}") from None


def _flag_value(flag: str, name: str, value: str) -> Any:
    """``value`` as knob ``name``'s type; UserError naming the flag."""
    try:
        return KNOBS[name][1](value.strip())
    except ValueError as err:
        raise UserError(f"{flag} {name}: {err}") from None


def grid_points(grid: dict[str, list[Any]], settings: list[Point] | None = None
                ) -> list[Point]:
    """Every combination, the first knob varying slowest; one empty point for an empty grid.

    ``settings`` (:func:`parse_settings`): alternatives that are not a product (a fixed alpha
    beside Eq. 8's delta); each is crossed with the grid, the settings varying slowest."""
    names = list(grid)
    product = [dict(zip(names, values)) for values in itertools.product(*grid.values())]
    if not settings:
        return product
    for setting in settings:
        both = sorted(set(setting) & set(grid))
        if both:
            raise UserError(f"--setting and --grid both set {', '.join(both)}")
    return [{**point, **setting} for setting in settings for point in product]


def parse_settings(specs: list[str]) -> list[Point]:
    """``["rule=fixed,alpha_init=0.01", "rule=distance,delta=1e-3"]`` -> one point each
    (one value per knob: the syntax of a setting's directory name)."""
    out: list[Point] = []
    for spec in specs:
        point: Point = {}
        for part in spec.split(","):
            name, sep, value = part.partition("=")
            if not sep or not value.strip():
                raise UserError(f"--setting wants name=v,name=v,... ; got {spec!r}")
            name = _flag_knob("--setting", name)
            if name in point:
                raise UserError(f"--setting {spec!r} sets {name} twice")
            point[name] = _flag_value("--setting", name, value)
        out.append(point)
    if len({setting_name(p) for p in out}) < len(out):
        raise UserError("--setting: the same setting given twice")
    return out


def setting_name(point: Point) -> str:
    """A grid point as a name: ``delta=1e-05,clip_c=0.001`` (``default`` if empty)."""
    return ",".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                    for k, v in point.items()) or "default"


def apply_point(cfg: Any, point: Point) -> Any:
    """``cfg`` with the point's knobs set (a new frozen config; validated by its own checks)."""
    point = canonical_point(point)
    top = {KNOBS[k][0]: v for k, v in point.items() if not KNOBS[k][0].startswith("div.")}
    fields = {f.name for f in dataclasses.fields(cfg)}
    foreign = [k for k in top if k not in fields]
    if foreign:
        raise UserError(f"{cfg.method} has no {', '.join(foreign)} to tune")
    div = {KNOBS[k][0][4:]: v for k, v in point.items() if KNOBS[k][0].startswith("div.")}
    if div and cfg.diversity is None:
        raise UserError(f"{cfg.method} has no diversity term to tune ({', '.join(div)})")
    try:  # the configs' own checks, one line each
        if div:
            top["div"] = dataclasses.replace(cfg.div, **div)
        return dataclasses.replace(cfg, **top)
    except ValueError as err:
        raise UserError(f"setting {setting_name(point)}: {err}") from None
