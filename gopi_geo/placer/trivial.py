"""The trivial baseline "trivial": the frustum centre of M on the floor (or hanging from the
ceiling), facing the camera. World z up, metres, radians."""
from __future__ import annotations

import math

import numpy as np

from ..config import PlacerConfig
from ..errors import GopiInputError
from ..types import FurniturePrior, Placement, Pose, SceneObservation

# the baseline's own constants (it is a reference point, not tuned): the band around M whose depth
# says how far the frustum reaches, the points the floor fit sees, the depth when nothing is seen
BAND_MIN_PX = 4  # px
BAND_FRAC = 0.15  # of M's larger side
MAX_FIT_POINTS = 20_000
DEFAULT_DEPTH = 3.0  # m


def _support_heights(scene: SceneObservation, xy: np.ndarray, config: PlacerConfig) -> tuple[float, float]:
    """Floor and ceiling heights (world z, metres) at world ``xy`` (2,), from the scene points outside M
    (``gopi_geo.geometry.planes.fit_support_planes`` on a fixed-stride subsample of <= MAX_FIT_POINTS)."""
    from ..geometry.planes import fit_support_planes

    pts, _, _ = scene.camera.backproject_depth(scene.depth, ~scene.mask)
    if len(pts) == 0:
        raise GopiInputError("scene.depth", "no valid depth outside the mask")
    planes = fit_support_planes(pts[:: max(1, len(pts) // MAX_FIT_POINTS)], scene.camera.center, config.scene.support)
    return float(planes.floor_z(xy)), float(planes.ceiling_z(xy))


def trivial(scene: SceneObservation, furniture: FurniturePrior, *, seed: int = 0, k: int | None = None,
            config: PlacerConfig | None = None, weights=None) -> Placement:
    """The trivial baseline: the frustum centre of M on the floor (or hanging from the ceiling), facing
    the camera.

    The frustum centre is the point on the ray through the centre of M's bounding rectangle at the median
    valid scene depth of a band of pixels around M (how far the frustum reaches); its z is replaced by the
    floor height there (floor objects) or the ceiling height minus the furniture height (ceiling objects),
    from the geometry module's floor/ceiling fit (``_support_heights``). The yaw turns the front (+x)
    toward the camera centre in xy. Deterministic (the floor fit is exhaustive; ``seed`` is accepted
    as by every method). It has one pose: ``k`` is validated and no alternatives are returned; it
    has no weights.
    """
    if weights is not None:
        raise GopiInputError("weights", "method 'trivial' has no learned weights")
    if k is not None and (isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1):
        raise GopiInputError("k", f"must be an integer >= 1, got {k!r}")
    config = config or PlacerConfig()
    u0, v0, u1, v1 = scene.mask_rect
    H, W = scene.depth.shape
    b = max(BAND_MIN_PX, int(BAND_FRAC * max(u1 - u0, v1 - v0)))
    band = np.zeros((H, W), bool)
    band[max(v0 - b, 0):v1 + b + 1, max(u0 - b, 0):u1 + b + 1] = True
    band &= ~scene.mask & (scene.depth > 0)
    depths = scene.depth[band]
    if len(depths) == 0:
        depths = scene.depth[scene.depth > 0]
    d = float(np.median(depths)) if len(depths) else DEFAULT_DEPTH
    c = scene.camera.backproject(np.array([(u0 + u1) / 2.0, (v0 + v1) / 2.0]), np.array(d))
    floor_z, ceil_z = _support_heights(scene, c[:2], config)
    z = ceil_z - furniture.height if furniture.support == "ceiling" else floor_z
    to_cam = scene.camera.center[:2] - c[:2]
    yaw = math.atan2(to_cam[1], to_cam[0])
    pose = Pose([c[0], c[1], z], yaw)
    return Placement(pose, 0.0, "trivial", extra={"floor_z": floor_z, "ceiling_z": ceil_z, "frustum_depth": d})
