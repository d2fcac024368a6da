"""The furniture categories and their rules, in one table every layer reads: where each stands
(support), how symmetric it is (for the yaw error), and its role in a room (a seat faces a table,
wall-backed furniture stands with its back to a wall). Plus ``yaw_error``, the yaw distance that
respects the symmetry.

The table's order is fixed: it is the order of the learned scorer's category one-hot, so shipped
weights depend on it. Add new categories at the end.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .transforms import wrap_angle


@dataclass(frozen=True)
class CategoryRule:
    """name; support "floor" | "ceiling"; symmetry: 1 none, 2 (180 degrees), 0 (rotationally symmetric:
    no yaw error at all); seat: faces a table or desk; wall_backed: stands with its back to a wall."""

    name: str
    support: str = "floor"
    symmetry: int = 1
    seat: bool = False
    wall_backed: bool = False


_R = CategoryRule
RULES = (
    _R("bed", wall_backed=True), _R("nightstand", wall_backed=True), _R("wardrobe", wall_backed=True),
    _R("dresser", wall_backed=True), _R("desk", wall_backed=True), _R("chair", seat=True),
    _R("office_chair", seat=True),
    # an armchair is both: back to a wall, or facing the coffee table of a seating group
    _R("armchair", seat=True, wall_backed=True),
    _R("sofa", wall_backed=True), _R("coffee_table", symmetry=2), _R("tv_stand", wall_backed=True),
    _R("dining_table", symmetry=2), _R("round_table", symmetry=0), _R("bookshelf", wall_backed=True),
    _R("cabinet", wall_backed=True), _R("ceiling_lamp", support="ceiling", symmetry=0), _R("floor_lamp", symmetry=0),
)
CATEGORIES = tuple(r.name for r in RULES)
# common names of other datasets, read with the rules of one of ours
ALIASES = {"pendant_lamp": "ceiling_lamp", "table": "dining_table", "rectangular_table": "dining_table"}
_BY_NAME = {r.name: r for r in RULES}
OTHER = "other"  # the explicit category for furniture outside the catalogue (no room role, no symmetry)
# typical range of the largest side (m) per category: a furniture far outside it (config
# ValidationConfig.category_size_factor) is likely in the wrong unit or the wrong category
TYPICAL_SIZE = {
    "bed": (1.4, 2.4), "nightstand": (0.35, 0.7), "wardrobe": (0.8, 2.5), "dresser": (0.6, 2.0), "desk": (0.8, 2.0),
    "chair": (0.4, 1.1), "office_chair": (0.5, 1.3), "armchair": (0.6, 1.2), "sofa": (1.2, 3.2),
    "coffee_table": (0.5, 1.6), "tv_stand": (0.8, 2.4), "dining_table": (0.8, 2.8), "round_table": (0.5, 1.6),
    "bookshelf": (0.6, 2.4), "cabinet": (0.4, 2.2), "ceiling_lamp": (0.2, 1.5), "floor_lamp": (0.3, 1.9),
}
# an unknown category: no symmetry assumed, no room role (its support comes from the case's meta.json)
UNKNOWN = CategoryRule("")


def rule(category: str) -> CategoryRule:
    """The rules of ``category`` (an alias reads its target's); ``UNKNOWN`` for other names."""
    return _BY_NAME.get(ALIASES.get(category, category), UNKNOWN)


def canonical_category(name: str) -> str | None:
    """The catalogue spelling of ``name`` (case-insensitive, spaces and hyphens read as "_"): a
    category, an alias or "other"; None for anything else."""
    key = str(name).strip().lower().replace(" ", "_").replace("-", "_")
    return key if key in _BY_NAME or key in ALIASES or key == OTHER else None


def symmetry_order(category: str) -> int:
    """0 (full rotational symmetry), 2 (180 degrees) or 1 (none) for a category name."""
    return rule(category).symmetry


def is_seat(category: str) -> bool:
    """True for seats (they face a table, desk or coffee table)."""
    return rule(category).seat


def is_wall_backed(category: str) -> bool:
    """True for furniture that normally stands with its back to a wall."""
    return rule(category).wall_backed


def yaw_error(yaw, yaw_ref, order: int = 1):
    """Absolute yaw error in radians, [0, pi], modulo the symmetry ``order`` (0 = rotationally symmetric
    -> 0; 2 -> error modulo pi, in [0, pi/2]). Accepts floats or arrays."""
    d = np.asarray(wrap_angle(np.asarray(yaw, float) - np.asarray(yaw_ref, float)), float)
    if order == 0:
        out = np.zeros_like(d)
    else:
        p = 2.0 * np.pi / order
        out = np.abs((d + p / 2.0) % p - p / 2.0)
    return float(out) if np.ndim(out) == 0 else out
