"""The method registry: placement methods plug into the benchmark (and the CLI) by name.

A method is a callable ``(scene: SceneObservation, furniture: FurniturePrior, seed: int) -> Placement``.
It must be deterministic for a given seed and must never read the case's reference.json.

- ``register("name")(fn)`` (decorator) or ``register_method("name", fn)`` registers one explicitly;
- built-in methods are listed in ``BUILTIN`` as ``"module:function"`` strings and imported only when
  first asked for, so ``import gopi_geo.methods`` stays light;
- ``get_method(name)`` returns the callable; a name of the form ``"package.module:function"`` is also
  accepted and imported directly;
- ``available_methods()`` lists the names.

``gt`` (the reference pose) is not a method: ``gopi_geo.bench.compare`` scores it from reference.json,
which no method may read.

This module also holds the ``trivial`` baseline (frustum centre on the floor, facing the camera).
"""
from __future__ import annotations

import importlib
import math
from typing import Callable

import numpy as np

from .errors import GopiInputError
from .types import FurniturePrior, Placement, Pose, SceneObservation

Method = Callable[[SceneObservation, FurniturePrior, int], Placement]

# name -> "module:function", imported lazily. Placer / scorer / learned variants add theirs here
# (or call register_method from their own module).
BUILTIN = {
    "trivial": "gopi_geo.methods:trivial",
    "geo": "gopi_geo.placer.methods:geo",
    "geo+scorer": "gopi_geo.placer.methods:geo_scorer",
    "geo+gb": "gopi_geo.placer.methods:geo_gb",
}

# the one piece of module-level mutable state the registry needs: explicit registrations
_REGISTERED: dict[str, Method] = {}


def register_method(name: str, fn: Method) -> Method:
    """Register ``fn`` under ``name`` (overrides a built-in of the same name). Returns ``fn``."""
    if not isinstance(name, str) or not name or "," in name:
        raise GopiInputError("method name", f"must be a non-empty string without commas, got {name!r}")
    if name == "gt":
        raise GopiInputError("method name", "'gt' is reserved for the reference poses")
    if not callable(fn):
        raise GopiInputError(f"method {name}", "is not callable")
    _REGISTERED[name] = fn
    return fn


def register(name: str):
    """Decorator form of ``register_method``: ``@register("mine") def mine(scene, furniture, seed): ...``."""
    def deco(fn: Method) -> Method:
        return register_method(name, fn)
    return deco


def _import(spec: str, name: str) -> Method:
    mod, _, attr = spec.partition(":")
    try:
        fn = getattr(importlib.import_module(mod), attr)
    except (ImportError, AttributeError) as exc:
        raise GopiInputError(f"method {name}", f"cannot import {spec} ({exc})") from None
    if not callable(fn):
        raise GopiInputError(f"method {name}", f"{spec} is not callable")
    return fn


def get_method(name: str) -> Method:
    """The method registered (or built in) under ``name``, or importable as ``"module:function"``."""
    if name in _REGISTERED:
        return _REGISTERED[name]
    if name in BUILTIN:
        return _import(BUILTIN[name], name)
    if ":" in name:
        return _import(name, name)
    raise GopiInputError("method", f"unknown method {name!r}; known: {', '.join(available_methods())} "
                                   "(or give 'package.module:function')")


def available_methods() -> list[str]:
    """Sorted names of the built-in and registered methods (without importing any of them)."""
    return sorted(set(BUILTIN) | set(_REGISTERED))


# ----------------------------------------------------------------------------- the trivial baseline
def _support_heights(scene: SceneObservation, xy: np.ndarray, seed: int) -> tuple[float, float]:
    """Floor and ceiling heights (world z, metres) at world ``xy`` (2,), from the scene points outside M
    (``gopi_geo.geometry.planes.fit_support_planes`` on a fixed-stride subsample of <= 20,000 points)."""
    from .geometry.planes import fit_support_planes

    pts, _, _ = scene.camera.backproject_depth(scene.depth, ~scene.mask)
    if len(pts) == 0:
        raise GopiInputError("scene.depth", "no valid depth outside the mask")
    planes = fit_support_planes(pts[:: max(1, len(pts) // 20_000)], scene.camera.center, np.random.default_rng(seed))
    return float(planes.floor_z(xy)), float(planes.ceiling_z(xy))


def trivial(scene: SceneObservation, furniture: FurniturePrior, seed: int = 0) -> Placement:
    """The trivial baseline: the frustum centre of M on the floor (or hanging from the ceiling), facing
    the camera.

    The frustum centre is the point on the ray through the centre of M's bounding rectangle at the median
    valid scene depth of a band of pixels around M (how far the frustum reaches); its z is replaced by the
    floor height there (floor objects) or the ceiling height minus the furniture height (ceiling objects),
    from the geometry module's floor/ceiling fit (``_support_heights``). The yaw turns the front (+x)
    toward the camera centre in xy. Deterministic for a given seed (the fit's RANSAC).
    """
    u0, v0, u1, v1 = scene.mask_rect
    H, W = scene.depth.shape
    b = max(4, int(0.15 * max(u1 - u0, v1 - v0)))
    band = np.zeros((H, W), bool)
    band[max(v0 - b, 0):v1 + b + 1, max(u0 - b, 0):u1 + b + 1] = True
    band &= ~scene.mask & (scene.depth > 0)
    depths = scene.depth[band]
    if len(depths) == 0:
        depths = scene.depth[scene.depth > 0]
    d = float(np.median(depths)) if len(depths) else 3.0
    c = scene.camera.backproject(np.array([(u0 + u1) / 2.0, (v0 + v1) / 2.0]), np.array(d))
    floor_z, ceil_z = _support_heights(scene, c[:2], seed)
    z = ceil_z - furniture.height if furniture.support == "ceiling" else floor_z
    to_cam = scene.camera.center[:2] - c[:2]
    yaw = math.atan2(to_cam[1], to_cam[0])
    pose = Pose([c[0], c[1], z], yaw)
    return Placement(pose, 0.0, "trivial", extra={"floor_z": floor_z, "ceiling_z": ceil_z, "frustum_depth": d})
