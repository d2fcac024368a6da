"""The generators' interface and registry.

A generator is a callable ``fn(scene, placement, furniture, *, scale=1.0, seed=0, config=None) ->
GeneratedImage``: ``scene`` a SceneObservation, ``placement`` a Placement (its pose is used) or a
Pose, ``furniture`` the FurniturePrior, ``scale`` the furniture's size factor (the scale experiment),
``config`` the generator's own configuration dataclass (None = its defaults). Generators are named
``"module:function"`` entries imported only when asked for; ``register_generator`` adds one.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..errors import GopiInputError
from ..types import Pose, as_pose
from .bundle import ConditioningBundle

Generator = Callable[..., "GeneratedImage"]
BUILTIN = {
    "composite": "gopi_geo.generate.composite:composite",
    "diffusion": "gopi_geo.generate.diffusion:diffusion",
}
DEFAULT_GENERATOR = "composite"


@dataclass(eq=False)
class GeneratedImage:
    """A generated picture. image (H, W, 3) uint8, the scene with the furniture in it; mask (H, W) bool,
    the furniture's pixels in it (a segmentation for learned generators); generator: its name; bundle:
    the conditioning it was made from; background (H, W, 3) uint8 or None, the scene with M filled and
    no furniture (what the mask is segmented against); timing_s: seconds per step."""

    image: np.ndarray
    mask: np.ndarray
    generator: str
    bundle: ConditioningBundle
    background: np.ndarray | None = None
    timing_s: dict = field(default_factory=dict)


def pose_of(placement) -> Pose:
    """The Pose of a Placement, or the Pose itself."""
    return as_pose(placement, "placement")


_EXTRA: dict[str, Generator] = {}  # generators registered at run time (register_generator)


def register_generator(name: str, fn: Generator) -> Generator:
    """Register ``fn`` under ``name`` (a choice of ``--generate`` and of ``get_generator``)."""
    if not isinstance(name, str) or not name or name in BUILTIN:
        raise GopiInputError("generator", f"cannot register {name!r} (empty or a built-in name)")
    _EXTRA[name] = fn
    return fn


def available_generators() -> list[str]:
    """Sorted names of the generators (without importing any)."""
    return sorted(set(BUILTIN) | set(_EXTRA))


def get_generator(name: str) -> Generator:
    """The generator registered under ``name``."""
    if name in _EXTRA:
        return _EXTRA[name]
    if name not in BUILTIN:
        raise GopiInputError("generator", f"unknown generator {name!r}; known: {', '.join(available_generators())}")
    mod, fn = BUILTIN[name].split(":")
    return getattr(importlib.import_module(mod), fn)


def generate(scene, placement, furniture, generator: str = DEFAULT_GENERATOR, *, scale: float = 1.0, seed: int = 0,
             config=None) -> GeneratedImage:
    """Run the generator ``generator`` on ``scene`` with ``furniture`` at ``placement`` (Placement or Pose)."""
    return get_generator(generator)(scene, placement, furniture, scale=scale, seed=seed, config=config)


__all__ = ["GeneratedImage", "Generator", "BUILTIN", "DEFAULT_GENERATOR", "pose_of", "register_generator",
           "available_generators", "get_generator", "generate"]
