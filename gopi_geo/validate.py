"""Plausibility of the inputs, not only their types (issue 19): every check in one place.

Each fault is either an error (``GopiInputError`` naming the field: the input cannot be placed) or a
warning (a string "FIELD: problem"): the placement is made, the warning goes to
``Placement.warnings`` and the placement is not feasible, because it cannot be trusted. The
thresholds are ``config.ValidationConfig``; the table of faults is docs/reliability.md.

Frames and units: world z up, OpenCV camera (x right, y down, z forward), metres, degrees in the
messages. Nothing here modifies its arguments. This module imports no other gopi_geo module than
config, errors and categories (the types import it).
"""
from __future__ import annotations

import math
import weakref

import numpy as np

from .categories import CATEGORIES, OTHER, TYPICAL_SIZE, canonical_category, rule
from .config import MAX_DEPTH_M, ValidationConfig
from .errors import GopiInputError

DEFAULT = ValidationConfig()


# ----------------------------------------------------------------------------- depth
def check_depth_unit(depth: np.ndarray, field: str, config: ValidationConfig = DEFAULT) -> None:
    """Error when the median positive, finite reading of ``depth`` (H, W) metres lies beyond the
    indoor range: the depth is in the wrong unit (millimetres saved as metres), a constant far
    value, or noise over the PNG range (a median of 32 m)."""
    d = np.asarray(depth)
    v = d[np.isfinite(d) & (d > 0)]
    if len(v) == 0:
        return
    med = float(np.median(v))
    if med > config.max_depth_median:
        raise GopiInputError(field, f"median depth {med:.4g} m is beyond the {MAX_DEPTH_M:g} m indoor range: depth in the "
                                    "wrong unit (millimetres saved as float metres?) or not a depth map")


# ----------------------------------------------------------------------------- cameras
def check_intrinsics(K: np.ndarray, width: int, height: int, field: str, config: ValidationConfig = DEFAULT) -> None:
    """Errors for intrinsics implausible for a ``width`` x ``height`` image: a field of view outside
    [min_fov_deg, max_fov_deg], fx / fy far from 1, a principal point outside the image."""
    K = np.asarray(K, float)
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    for name, f, n in (("fx", fx, width), ("fy", fy, height)):
        fov = math.degrees(2.0 * math.atan2(n / 2.0, f))
        if not config.min_fov_deg <= fov <= config.max_fov_deg:
            raise GopiInputError(field, f"{name} = {f:.4g} px gives a {fov:.3g} degree field of view over {n} px "
                                        f"(plausible: {config.min_fov_deg:g}-{config.max_fov_deg:g})")
    r = max(fx / fy, fy / fx)
    if r > config.max_focal_ratio:
        raise GopiInputError(field, f"fx / fy = {fx / fy:.3g}: pixels are about square (at most {config.max_focal_ratio:g})")
    m = config.principal_margin
    if not (-m * width <= cx <= (1 + m) * width and -m * height <= cy <= (1 + m) * height):
        raise GopiInputError(field, f"principal point ({cx:.6g}, {cy:.6g}) px lies outside the {width}x{height} image")


def camera_roll_deg(T_world_from_camera: np.ndarray, config: ValidationConfig = DEFAULT) -> float | None:
    """Roll (degrees, (-180, 180]) of the image's up (-y) from world +z about the optical axis; None
    when the camera looks (nearly) straight up or down."""
    R = np.asarray(T_world_from_camera, float)[:3, :3]
    g = R.T @ np.array([0.0, 0.0, 1.0])  # world up in camera coordinates
    if math.hypot(g[0], g[1]) < config.roll_min_horizontal:
        return None
    return math.degrees(math.atan2(g[0], -g[1]))


# ----------------------------------------------------------------------------- the case
def check_category(category: str, field: str = "category") -> str:
    """The catalogue spelling of ``category`` (case-insensitive; an alias or "other" too);
    GopiInputError naming ``field`` for anything else."""
    c = canonical_category(category) if isinstance(category, str) else None
    if c is None:
        raise GopiInputError(field, f"unknown category {category!r}; known: {', '.join(CATEGORIES)} "
                                    f"(or '{OTHER}' for anything else)")
    return c


def check_scene(scene, config: ValidationConfig = DEFAULT) -> list[str]:
    """Errors and warnings of a SceneObservation: its camera, and how much valid depth is outside M."""
    cam = scene.camera
    check_intrinsics(cam.K, cam.width, cam.height, "camera.K", config)
    warnings = []
    roll = camera_roll_deg(cam.T_world_from_camera, config)
    if roll is not None and abs(roll) > config.max_roll_deg:
        warnings.append(f"camera.T_world_from_camera: the image's up is {abs(roll):.0f} degrees from world +z about the "
                        f"optical axis (a rolled or upside-down camera; at most {config.max_roll_deg:g}): "
                        "is the pose right?")
    outside = int((~scene.mask).sum())
    n = int(scene.valid.sum())
    need = max(config.min_valid_pixels, int(math.ceil(config.min_valid_share * outside)))
    if n < need:
        raise GopiInputError("depth", f"only {n} valid depth pixel{'s' * (n != 1)} outside the mask (at least {need} needed)")
    d = scene.depth
    a, b = d[:, :-1], d[:, 1:]
    ok = (a > 0) & (b > 0)
    if ok.any():
        step = float(np.median(np.abs(a[ok] - b[ok]) / np.minimum(a[ok], b[ok])))
        if step > config.max_neighbour_step:
            raise GopiInputError("depth", f"not a depth map: the median relative step between neighbouring pixels is "
                                          f"{step:.2f} (at most {config.max_neighbour_step:g}): noise?")
    if n < config.warn_valid_share * outside:
        warnings.append(f"depth: only {100.0 * n / outside:.0f} % of the pixels outside the mask have valid depth "
                        f"(under {100 * config.warn_valid_share:.0f} %)")
    return warnings


def check_furniture(furniture, config: ValidationConfig = DEFAULT) -> list[str]:
    """Errors and warnings of a FurniturePrior: its point count, its size for a room and for its
    category, its category, views inconsistent with the others."""
    check_category(furniture.category, "furniture.category")
    n = len(furniture.points)
    size = np.asarray(furniture.size, float)
    txt = " x ".join(f"{s:.3g}" for s in size) + " m"
    if size.max() > 0 and size.max() < config.min_furniture_size:
        raise GopiInputError("furniture.size", f"{txt}: smaller than {config.min_furniture_size:g} m (wrong unit?)")
    if size.max() > config.max_furniture_size or size[2] > config.max_furniture_height:
        raise GopiInputError("furniture.size", f"{txt}: does not fit in a room (at most {config.max_furniture_size:g} m "
                                               f"a side, {config.max_furniture_height:g} m high; wrong unit?)")
    if n < config.min_furniture_points:
        raise GopiInputError("furniture.points", f"only {n} fused point{'s' * (n != 1)} (at least "
                                                 f"{config.min_furniture_points}): too little to place")
    warnings = []
    cat = canonical_category(furniture.category)
    name = rule(cat).name if cat != OTHER else OTHER
    if name in TYPICAL_SIZE:
        lo, hi = TYPICAL_SIZE[name]
        f = config.category_size_factor
        if not lo / f <= size.max() <= hi * f:
            warnings.append(f"furniture.size: {txt} is implausible for a {name} (largest side typically "
                            f"{lo:g}-{hi:g} m)")
    extents = []
    for i, v in enumerate(furniture.views):
        p, _ = v.points()
        if len(p) == 0:
            warnings.append(f"furniture.views[{i}]: no valid depth inside its mask: the view adds nothing")
            extents.append(None)
        else:
            extents.append(float(np.ptp(p, 0).max()))
    ok = [e for e in extents if e]
    if len(ok) >= 2:
        med = float(np.median(ok))
        for i, e in enumerate(extents):
            if e and max(e / med, med / e) > config.max_view_extent_ratio:
                warnings.append(f"furniture.views[{i}]: its points span {e:.3g} m, the views' median {med:.3g} m: "
                                "inconsistent with the others (depth unit or camera?)")
    return warnings


# warnings of the (frozen, read-only) inputs already checked with the default configuration, while
# they live, so that the registry and the placer it calls check an input once; the caller's objects
# are not touched (an error is raised every time: it is never stored)
_CHECKED: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _memo(obj, fn) -> list[str]:
    """``fn()``'s warnings for the input ``obj``, computed once while ``obj`` lives."""
    try:
        got = _CHECKED.get(obj)
    except TypeError:  # not weak-referenceable: no memo
        return list(fn())
    if got is None:
        got = _CHECKED[obj] = tuple(fn())
    return list(got)


def check_inputs(scene, furniture, config: ValidationConfig = DEFAULT) -> list[str]:
    """Every check of a scene and a furniture (errors raised, warnings returned). With the default
    configuration the warnings are computed once per input object (about 10 ms at 640x480)."""
    if config is not DEFAULT:
        return check_scene(scene, config) + check_furniture(furniture, config)
    return _memo(scene, lambda: check_scene(scene, config)) + _memo(furniture, lambda: check_furniture(furniture, config))


# fallbacks of the scene analysis after which a placement cannot be trusted, per support: the plane
# the furniture stands on (hangs from) was not seen, so its height is a guess (measured on our val
# splits: a floor at the lowest points seen is off by a median 4.5 cm and up to 0.39 m)
UNTRUSTED_FALLBACKS = {
    "floor": {
        "floor:camera_height": "scene: the floor is not in view; it was assumed {h:g} m below the camera",
        "floor:lowest_points": "scene: no floor plane in view; the floor was assumed at the lowest points seen",
    },
    "ceiling": {
        "ceiling:floor_plus_default": "scene: the ceiling is not in view; it was assumed {room:g} m above the floor",
    },
}


def warnings_from_fallbacks(fallbacks, default_camera_height: float, support: str = "floor",
                            default_room_height: float = 2.6) -> list[str]:
    """Warnings for the fallbacks (``Placement.fallbacks``) whose result cannot be trusted for a
    furniture on ``support`` ("floor" | "ceiling"): its support plane assumed, not seen; scene points
    dropped outside the working volume."""
    table = UNTRUSTED_FALLBACKS.get(support, {})
    out = [table[f].format(h=default_camera_height, room=default_room_height) for f in fallbacks if f in table]
    out += [f"depth: {f.split(':', 1)[1]} of the camera (check K)" for f in fallbacks if f.startswith("working_volume:")]
    return out


def finish_placement(placement, input_warnings, support_config, support: str):
    """``placement`` with the input warnings and the untrusted-fallback warnings appended (once
    each) and ``feasible`` False when there is any warning: an untrustworthy result is never
    feasible. Returns the same object, updated."""
    extra = list(input_warnings) + warnings_from_fallbacks(
        placement.fallbacks, support_config.default_camera_height, support, support_config.default_room_height)
    placement.warnings = list(dict.fromkeys(list(placement.warnings) + extra))
    if placement.warnings:
        placement.feasible = False
    return placement
