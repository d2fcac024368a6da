"""How well a posed furniture's z-buffered projection fits M: the candidates' first score.

Users leave a margin when they draw M, of a size nobody knows: a careful user a few %, a quick one
anything up to a third of the object, sometimes cutting into it. So a pose is scored by how likely
M's four gaps to its visible rectangle are under those two ways of drawing (``mask_log_likelihood``),
not by an inverted padding rule. The IoU with the rectangle a careful user would draw (``fit_iou``)
is kept as a descriptor. World z up, metres, radians; rectangles are (u0, v0, u1, v1) inclusive
pixel indices.
"""
from __future__ import annotations

import numpy as np

from ..camera import Camera
from ..config import MaskPrior
from ..geometry.collision import FurnitureGeometry
from ..geometry.projection import project_posed, rect_area, visibility_at, visible_rect
from ..geometry.scene import SceneGeometry


def rect_iou(rect: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """IoU (N,) of inclusive pixel rectangles (N, 4) with one rectangle ref (4,)."""
    r = np.asarray(rect, np.int64)
    iu0, iv0 = np.maximum(r[:, 0], ref[0]), np.maximum(r[:, 1], ref[1])
    iu1, iv1 = np.minimum(r[:, 2], ref[2]), np.minimum(r[:, 3], ref[3])
    inter = np.maximum(iu1 - iu0 + 1, 0) * np.maximum(iv1 - iv0 + 1, 0)
    union = rect_area(r) + rect_area(np.asarray(ref)[None])[0] - inter
    return np.where(union > 0, inter / np.maximum(union, 1), 0.0)


def fit_points(furn: FurnitureGeometry, n: int, rng: np.random.Generator) -> np.ndarray:
    """(<= n, 3) furniture points for projection fitting: the convex-hull vertices (they decide the
    unoccluded rectangle) plus random others (for partly occluded views)."""
    P = np.asarray(furn.points)
    if len(P) <= n:
        return P
    try:
        from scipy.spatial import ConvexHull

        hv = ConvexHull(P).vertices
    except Exception:  # flat furniture: no hull
        hv = np.zeros(0, np.int64)
    hv = hv[:n]
    rest = np.setdiff1d(np.arange(len(P)), hv)
    extra = rng.choice(rest, min(n - len(hv), len(rest)), replace=False)
    return P[np.concatenate([hv, np.sort(extra)])]


def inner_sides(mask_rect, image_size) -> np.ndarray:
    """(4,) bool: M's sides (left, top, right, bottom) not on the image border. A side on the border
    was cut there, so it says nothing about how the user drew it."""
    u0, v0, u1, v1 = mask_rect
    W, H = image_size
    return np.array([u0 > 0, v0 > 0, u1 < W - 1, v1 < H - 1])


def expected_object_rect(mask_rect, padding: float, padding_px: float, camera: Camera) -> np.ndarray:
    """Where the object's visible rectangle is expected inside M's rectangle (u0, v0, u1, v1) (4,)
    int64: users draw M with a slight margin, so each side is moved in by ``padding`` times the
    object's extent plus ``padding_px`` pixels; sides on the image border stay (an open mask is cut
    by the border)."""
    u0, v0, u1, v1 = (float(x) for x in mask_rect)
    du = ((u1 - u0) - 2 * padding_px) * padding / (1 + 2 * padding) + padding_px
    dv = ((v1 - v0) - 2 * padding_px) * padding / (1 + 2 * padding) + padding_px
    left, top, right, bottom = inner_sides((u0, v0, u1, v1), (camera.width, camera.height))
    r = np.array([u0 + (du if left else 0), v0 + (dv if top else 0), u1 - (du if right else 0),
                  v1 - (dv if bottom else 0)])
    return np.round(r).astype(np.int64)


def support_heights(geom: SceneGeometry, furn: FurnitureGeometry, xy: np.ndarray) -> np.ndarray:
    """Object-origin z (N,) at world xy (N, 2) so that the bottom rests on the floor (or the top
    touches the ceiling for ceiling objects)."""
    if furn.support == "ceiling":
        return geom.support.ceiling_z(xy) - furn.bounds[1, 2]
    return geom.support.floor_z(xy) - furn.bounds[0, 2]


def visible_rects(geom: SceneGeometry, pts: np.ndarray, t: np.ndarray, yaw: np.ndarray, eps: float,
                  chunk: int, behind_margin: float | None = None):
    """(N, 4) visible rectangles of furniture points ``pts`` (P, 3) at t (N, 3), yaw (N,), z-buffered
    against the scene depth within ``eps`` metres; ``chunk`` poses at a time. With ``behind_margin``
    (metres) also (N,) the share of the points more than that behind a wall, floor or ceiling pixel
    (impossible space: the pose is behind the room's structure)."""
    rects, behind = [], []
    for a in range(0, len(t), chunk):
        # batched float32 projection without an (N, P, 3) world array: the fit is the hot loop
        pix, z, ok = project_posed(geom.camera, pts, t[a:a + chunk], yaw[a:a + chunk])
        vis = visibility_at(pix, z, ok, geom.depth, geom.mask, eps)
        rects.append(visible_rect(pix, vis, geom.camera.width))
        if behind_margin is not None:
            d = geom.depth.reshape(-1)[pix]
            struct = geom.structure.reshape(-1)[pix]
            behind.append((ok & struct & (d > 0) & (z > d + behind_margin)).mean(-1))
    R = np.concatenate(rects) if rects else np.zeros((0, 4), np.int64)
    if behind_margin is None:
        return R
    return R, (np.concatenate(behind) if behind else np.zeros(0))


def projection_fit(geom: SceneGeometry, pts: np.ndarray, t: np.ndarray, yaw: np.ndarray, expected: np.ndarray,
                   eps: float, chunk: int) -> np.ndarray:
    """IoU (N,) of each pose's visible rectangle (``visible_rects``) with the ``expected`` one (4,)."""
    return rect_iou(visible_rects(geom, pts, t, yaw, eps, chunk), expected)


def _flat_log_density(x: np.ndarray, lo: np.ndarray, hi: np.ndarray, edge: np.ndarray) -> np.ndarray:
    """log of a density flat on [lo, hi] (in the units of x) with Gaussian shoulders of sd ``edge``."""
    out = np.maximum(lo - x, 0) + np.maximum(x - hi, 0)
    return -0.5 * (out / edge) ** 2 - np.log((hi - lo) + np.sqrt(2 * np.pi) * edge)


def mask_log_likelihood(rect: np.ndarray, mask_rect, image_size, prior: MaskPrior, mask: str) -> np.ndarray:
    """log p(M | visible rectangle) (N,) of rectangles (N, 4) for M's rectangle (4,), a density over
    M's gaps in pixels (``MaskPrior``): "tight" (each gap ~ N(mean, sd) x extent + px), "rough" (per
    axis, opposite gaps' difference ~ N(0, centre_sd) x extent, their sum flat over a wide range) or
    "auto" (their mixture). Sides on the image border are left out (M is cut there). An empty
    rectangle scores -inf."""
    R = np.asarray(rect, np.float64)
    u0, v0, u1, v1 = (float(x) for x in mask_rect)
    w = np.maximum(R[:, 2] - R[:, 0] + 1, 1.0)
    h = np.maximum(R[:, 3] - R[:, 1] + 1, 1.0)
    gaps = np.stack([R[:, 0] - u0, R[:, 1] - v0, u1 - R[:, 2], v1 - R[:, 3]], 1)  # left, top, right, bottom
    ext = np.stack([w, h, w, h], 1)
    seen = inner_sides(mask_rect, image_size)
    terms = {}
    if mask in ("tight", "auto"):
        s_px = np.sqrt((prior.tight_sd * ext) ** 2 + prior.sd_px ** 2)
        z = (gaps - prior.tight_px - prior.tight_mean * ext) / s_px
        terms["tight"] = ((-0.5 * z ** 2 - np.log(s_px)) * seen).sum(1)
    if mask in ("rough", "auto"):
        ll = np.zeros(len(R))
        for a, b, e in ((0, 2, w), (1, 3, h)):  # the horizontal then the vertical axis
            if not (seen[a] or seen[b]):
                continue
            both = seen[a] and seen[b]
            k = 1.0 if both else 0.5  # one side alone: half the sum's spread
            g = gaps[:, a] + gaps[:, b] if both else (gaps[:, a] if seen[a] else gaps[:, b])
            edge = np.sqrt((prior.rough_edge * e) ** 2 + prior.sd_px ** 2)
            s_t = np.sqrt((k * prior.rough_sum_sd * e) ** 2 + prior.sd_px ** 2)
            typical = -0.5 * ((g - k * prior.rough_sum_mean * e) / s_t) ** 2 - np.log(np.sqrt(2 * np.pi) * s_t)
            lo, hi = prior.rough_sum_range
            anything = _flat_log_density(g, k * lo * e, k * hi * e, edge)
            ll += np.logaddexp(np.log1p(-prior.rough_any) + typical, np.log(prior.rough_any) + anything)
            if both:
                s_c = np.sqrt((prior.rough_centre_sd * e) ** 2 + 2 * prior.sd_px ** 2)
                d = gaps[:, a] - gaps[:, b]
                ll += -0.5 * (d / s_c) ** 2 - np.log(np.sqrt(2 * np.pi) * s_c)
        terms["rough"] = ll
    if mask == "auto":
        ll = np.logaddexp(np.log1p(-prior.weight) + terms["tight"], np.log(prior.weight) + terms["rough"])
    else:
        ll = terms[mask]
    empty = R[:, 2] < R[:, 0]
    return np.where(empty, -np.inf, ll)
