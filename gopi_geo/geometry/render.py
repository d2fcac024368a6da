"""Geometry-aligned projection of the posed furniture with the scene camera (the image stage's input).

The furniture is drawn with the scene camera, its mesh when it has one (rasterized), else its coloured
points as square splats whose side follows the depth (a point of the prior's 1 cm grid covers
``splat_scale * f * spacing / z`` pixels), z-buffered among themselves and then against the observed
scene depth: a furniture pixel is hidden where the observed scene is nearer by more than
``zbuffer_eps`` (the test of ``projection.visibility_at``; inside M and where depth is missing the
scene is unknown and hides nothing).

Conventions (``geometry.projection``): pixel (u, v) = (column, row), integer coordinates are pixel
centres; depth in metres along camera z, 0 = nothing; world z up, OpenCV camera, object frame with
its origin at the bottom centre. Rectangles are (u0, v0, u1, v1) inclusive pixels.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from ..camera import Camera
from ..config import FUSION_VOXEL, CheckConfig
from ..errors import GopiInputError
from ..types import FurniturePrior, Pose
from .projection import visibility_at

_Z_STEP = 1e-4  # m, depth quantum of the splat z-buffer key
_IDX_BITS = 24  # point index bits of the key (up to 16.7 M points)
_BIG = 2 ** 62  # the empty key (exact in float64: scipy's filters take cval as a float)


@dataclass(frozen=True)
class RenderConfig:
    """``render_furniture``: how the posed furniture is drawn."""

    splat_spacing: float = FUSION_VOXEL  # m, the points' grid (the prior's fused 1 cm grid): a splat's world size
    splat_scale: float = 1.5  # splat side = splat_scale * f * spacing / z px: covers the grid's diagonal gaps
    max_splat_px: int = 25  # px, the largest splat side (a point very near the camera)
    zbuffer_eps: float = CheckConfig().zbuffer_eps  # m, hidden where the observed scene is nearer by more than this
    close_px: int = 1  # px, holes of the drawn mask up to about twice this are closed (colour of the nearest pixel)
    use_mesh: bool = True  # draw the mesh when the furniture has one (else always the points)
    shade_mesh: str = "auto"  # shade mesh pixels by their face normal: "auto" when the colours are not captured
    # (no views: a catalogue mesh's flat albedo), "always", "never"


@dataclass(frozen=True, eq=False)
class Projection:
    """The posed furniture as the scene camera sees it. rgb (H, W, 3) uint8 (0 where not visible);
    mask (H, W) bool, the visible pixels (after occlusion by the observed scene); depth (H, W) float32
    metres along camera z of the visible pixels (0 elsewhere); drawn (H, W) bool, every pixel the
    furniture covers before the scene's occlusion."""

    rgb: np.ndarray
    mask: np.ndarray
    depth: np.ndarray
    drawn: np.ndarray


def _check_scene_arrays(camera: Camera, scene_depth, scene_mask):
    shape = (camera.height, camera.width)
    D = None if scene_depth is None else np.asarray(scene_depth, np.float32)
    if D is not None and D.shape != shape:
        raise GopiInputError("scene_depth", f"shape {D.shape} does not match camera {shape[0]}x{shape[1]}")
    M = None if scene_mask is None else np.asarray(scene_mask, bool)
    if M is not None and M.shape != shape:
        raise GopiInputError("scene_mask", f"shape {M.shape} does not match camera {shape[0]}x{shape[1]}")
    return D, M


def splat_zbuffer(camera: Camera, points: np.ndarray, spacing: float, config: RenderConfig = RenderConfig()):
    """Z-buffer of world points (N, 3) drawn as depth-sized square splats. Returns (index (H, W)
    int64, the nearest point drawn at each pixel, -1 where none; depth (H, W) float32 metres along
    camera z of that point, 0 where none)."""
    H, W = camera.height, camera.width
    rect, index_c, depth_c = _splat_crop(camera, points, spacing, config)
    index = np.full((H, W), -1, np.int64)
    depth = np.zeros((H, W), np.float32)
    if rect is not None:
        u0, v0, u1, v1 = rect
        index[v0:v1 + 1, u0:u1 + 1] = index_c
        depth[v0:v1 + 1, u0:u1 + 1] = depth_c
    return index, depth


def _splat_crop(camera: Camera, points: np.ndarray, spacing: float, config: RenderConfig):
    """``splat_zbuffer`` inside the bounding rectangle of the splats: (rect (u0, v0, u1, v1) or None when
    nothing is drawn, index (h, w) int64 (-1 = none), depth (h, w) float32)."""
    P = np.asarray(points, np.float64)
    if P.ndim != 2 or P.shape[1] != 3:
        raise GopiInputError("points", f"expected shape Nx3, got {P.shape}")
    if len(P) >= 2 ** _IDX_BITS:
        raise GopiInputError("points", f"at most {2 ** _IDX_BITS - 1} points, got {len(P)}")
    H, W = camera.height, camera.width
    Pc = camera.world_to_camera(P)
    z_all = Pc[:, 2]
    front = np.flatnonzero(z_all > 1e-3)
    z = z_all[front]
    f = max(camera.fx, camera.fy)
    iz = 1.0 / z
    u = np.rint(camera.fx * Pc[front, 0] * iz + camera.cx)
    v = np.rint(camera.fy * Pc[front, 1] * iz + camera.cy)
    side = np.clip(np.ceil(config.splat_scale * f * spacing * iz), 1, config.max_splat_px).astype(np.int64)
    half = side // 2 + 1
    keep = (u >= -half) & (u < W + half) & (v >= -half) & (v < H + half)
    if not keep.any():
        return None, None, None
    front, z, u, v, side = front[keep], z[keep], u[keep].astype(np.int64), v[keep].astype(np.int64), side[keep]
    reach = side // 2 + 1
    U0, V0 = max(int((u - reach).min()), 0), max(int((v - reach).min()), 0)
    U1, V1 = min(int((u + reach).max()), W - 1), min(int((v + reach).max()), H - 1)
    if U1 < U0 or V1 < V0:
        return None, None, None
    key = (np.minimum(np.rint(z / _Z_STEP), 2 ** (62 - _IDX_BITS) - 1).astype(np.int64) << _IDX_BITS) | front
    pad = int(side.max())
    best = np.full((V1 - V0 + 1 + 2 * pad, U1 - U0 + 1 + 2 * pad), _BIG, np.int64)  # margin: splats off the crop
    for s in np.flatnonzero(np.bincount(side)):
        sel = side == s
        us, vs = u[sel] - U0 + pad, v[sel] - V0 + pad
        r = int(s)  # this class's window: every pixel its splats reach
        a0, b0, a1, b1 = int(us.min()) - r, int(vs.min()) - r, int(us.max()) + r, int(vs.max()) + r
        a0, b0 = max(a0, 0), max(b0, 0)
        a1, b1 = min(a1, best.shape[1] - 1), min(b1, best.shape[0] - 1)
        buf = np.full((b1 - b0 + 1, a1 - a0 + 1), _BIG, np.int64)
        np.minimum.at(buf, (vs - b0, us - a0), key[sel])
        if s > 1:
            buf = ndimage.minimum_filter(buf, size=int(s), mode="constant", cval=_BIG)
        np.minimum(best[b0:b1 + 1, a0:a1 + 1], buf, out=best[b0:b1 + 1, a0:a1 + 1])
    best = best[pad:pad + V1 - V0 + 1, pad:pad + U1 - U0 + 1]
    hit = best != _BIG
    index = np.where(hit, best & (2 ** _IDX_BITS - 1), -1)
    depth = np.where(hit, z_all[np.maximum(index, 0)], 0.0).astype(np.float32)
    return (U0, V0, U1, V1), index, depth


def rasterize_mesh(camera: Camera, vertices: np.ndarray, faces: np.ndarray, max_candidates: int = 4_000_000):
    """Z-buffered rasterization of a world-frame triangle mesh (vertices (V, 3) metres, faces (F, 3) int)
    with the camera, at pixel centres (a centre on an edge is inside), depth interpolated perspective-
    correctly. Returns (face (H, W) int64, -1 = none; depth (H, W) float32 metres along camera z, 0 =
    none), or None when a triangle reaches behind the camera (z < 1 mm; the caller draws the points
    instead)."""
    V = np.asarray(vertices, np.float64)
    F = np.asarray(faces, np.int64)
    H, W = camera.height, camera.width
    if len(F) >= 2 ** _IDX_BITS:
        raise GopiInputError("faces", f"at most {2 ** _IDX_BITS - 1} faces, got {len(F)}")
    Vc = camera.world_to_camera(V)
    if len(F) and np.any(Vc[F.ravel(), 2] < 1e-3):
        return None
    best = np.full(H * W, _BIG, np.int64)
    if len(F):
        z = Vc[:, 2]
        u = camera.fx * Vc[:, 0] / z + camera.cx
        v = camera.fy * Vc[:, 1] / z + camera.cy
        tu, tv, tz = u[F], v[F], z[F]  # (F, 3)
        u0 = np.clip(np.ceil(tu.min(1)), 0, W).astype(np.int64)
        u1 = np.clip(np.floor(tu.max(1)), -1, W - 1).astype(np.int64)
        v0 = np.clip(np.ceil(tv.min(1)), 0, H).astype(np.int64)
        v1 = np.clip(np.floor(tv.max(1)), -1, H - 1).astype(np.int64)
        bw, bh = np.maximum(u1 - u0 + 1, 0), np.maximum(v1 - v0 + 1, 0)
        area = (tu[:, 1] - tu[:, 0]) * (tv[:, 2] - tv[:, 0]) - (tu[:, 2] - tu[:, 0]) * (tv[:, 1] - tv[:, 0])
        live = np.flatnonzero((bw * bh > 0) & (np.abs(area) > 1e-12))
        n = bw[live] * bh[live]
        for chunk in np.array_split(live, max(1, int(np.ceil(n.sum() / max_candidates)))):
            _raster_chunk(chunk, tu, tv, tz, u0, v0, bw, bh, area, W, best)
    hit = best != _BIG
    face = np.where(hit, best & (2 ** _IDX_BITS - 1), -1).reshape(H, W)
    depth = np.where(hit, (best >> _IDX_BITS) * _Z_STEP, 0.0).astype(np.float32).reshape(H, W)
    return face, depth


def _raster_chunk(tri, tu, tv, tz, u0, v0, bw, bh, area, W, best) -> None:
    """Rasterize triangles ``tri`` into the flat z-buffer ``best`` (keys: quantized z and face index)."""
    n = bw[tri] * bh[tri]
    if n.sum() == 0:
        return
    t = np.repeat(tri, n)
    start = np.cumsum(n) - n
    off = np.arange(int(n.sum())) - np.repeat(start, n)
    px = u0[t] + off % bw[t]
    py = v0[t] + off // bw[t]
    x, y = px.astype(np.float64), py.astype(np.float64)
    a = area[t]
    # barycentric weights from the edge functions, normalised by the signed area
    l0 = ((tu[t, 1] - x) * (tv[t, 2] - y) - (tu[t, 2] - x) * (tv[t, 1] - y)) / a
    l1 = ((tu[t, 2] - x) * (tv[t, 0] - y) - (tu[t, 0] - x) * (tv[t, 2] - y)) / a
    l2 = 1.0 - l0 - l1
    eps = -1e-9
    inside = (l0 >= eps) & (l1 >= eps) & (l2 >= eps)
    if not inside.any():
        return
    t, px, py = t[inside], px[inside], py[inside]
    iz = l0[inside] / tz[t, 0] + l1[inside] / tz[t, 1] + l2[inside] / tz[t, 2]
    zq = np.minimum(np.rint(1.0 / iz / _Z_STEP), 2 ** (62 - _IDX_BITS) - 1).astype(np.int64)
    np.minimum.at(best, py * W + px, (zq << _IDX_BITS) | t)


def _face_shading(camera: Camera, mesh, faces: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(K,) brightness factors of K surface points (K, 3) on mesh faces (K,): 0.55 ambient + 0.3 |cos| of
    the view angle + 0.2 of the upward share of the normal (light from above)."""
    V, F = mesh
    tri = V[F[faces]]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    view = points - camera.center
    view /= np.maximum(np.linalg.norm(view, axis=1, keepdims=True), 1e-12)
    n = np.where((np.einsum("ij,ij->i", n, view) > 0)[:, None], -n, n)  # normals toward the camera
    return 0.55 + 0.3 * np.abs(np.einsum("ij,ij->i", n, view)) + 0.2 * np.clip(n[:, 2], 0, None)


def _close_holes(index: np.ndarray, close_px: int) -> np.ndarray:
    """Fill small holes of a drawn index image (H, W) int64 (-1 = empty) from the nearest drawn pixel."""
    drawn = index >= 0
    if close_px <= 0 or not drawn.any():
        return index
    closed = ndimage.binary_closing(drawn, structure=np.ones((3, 3), bool), iterations=close_px, border_value=0)
    holes = closed & ~drawn
    if not holes.any():
        return index
    _, (iv, iu) = ndimage.distance_transform_edt(~drawn, return_indices=True)
    out = index.copy()
    out[holes] = index[iv[holes], iu[holes]]
    return out


def posed_geometry(furniture: FurniturePrior, pose: Pose, scale: float = 1.0):
    """World-frame points (N, 3) of the furniture at ``pose``, scaled by ``scale`` about its origin (the
    bottom centre), and its posed mesh as (vertices (V, 3), faces (F, 3)) or None."""
    if not (np.isfinite(scale) and scale > 0):
        raise GopiInputError("scale", f"must be a positive number, got {scale!r}")
    T = pose.matrix
    R, t = T[:3, :3] * float(scale), T[:3, 3]
    pts = furniture.points @ R.T + t
    mesh = None
    if furniture.mesh is not None:
        mesh = (np.asarray(furniture.mesh.vertices, np.float64) @ R.T + t, np.asarray(furniture.mesh.faces, np.int64))
    return pts, mesh


def render_furniture(camera: Camera, furniture: FurniturePrior, pose: Pose, scene_depth=None, scene_mask=None,
                     scale: float = 1.0, config: RenderConfig = RenderConfig()) -> Projection:
    """Draw ``furniture`` at ``pose`` (scaled by ``scale``) with the scene ``camera``, hidden by the
    observed ``scene_depth`` (H, W) metres (0 = unknown) outside ``scene_mask`` (H, W) bool (M: unknown).
    Without scene depth nothing is hidden. The mesh is drawn when there is one (coloured by the nearest
    furniture point), else (or when the mesh reaches behind the camera) the points as splats. Returns a
    ``Projection``."""
    if not isinstance(camera, Camera):
        raise GopiInputError("camera", f"expected a Camera, got {type(camera).__name__}")
    if not isinstance(pose, Pose):
        raise GopiInputError("pose", f"expected a Pose, got {type(pose).__name__}")
    D, M = _check_scene_arrays(camera, scene_depth, scene_mask)
    pts, mesh = posed_geometry(furniture, pose, scale)
    H, W = camera.height, camera.width
    raster = rasterize_mesh(camera, *mesh) if mesh is not None and config.use_mesh else None
    if raster is not None:
        from scipy.spatial import cKDTree

        face, zimg = raster
        drawn = face >= 0
        rgb = np.zeros((H, W, 3), np.uint8)
        rows, cols = np.nonzero(drawn)
        if len(rows):  # each drawn pixel takes the colour of the furniture point nearest to its surface point
            hits = camera.center + zimg[rows, cols, None].astype(np.float64) * camera.rays(
                np.stack([cols, rows], -1).astype(np.float64))
            _, nearest = cKDTree(pts).query(hits, k=1)
            col = furniture.colors[nearest].astype(np.float64)
            if config.shade_mesh == "always" or (config.shade_mesh == "auto" and not furniture.views):
                col *= _face_shading(camera, mesh, face[rows, cols], hits)[:, None]
            rgb[rows, cols] = np.clip(np.rint(col), 0, 255).astype(np.uint8)
    else:
        rect, index, zc = _splat_crop(camera, pts, config.splat_spacing * float(scale), config)
        face = np.full((H, W), -1, np.int64)
        zimg = np.zeros((H, W), np.float32)
        rgb = np.zeros((H, W, 3), np.uint8)
        if rect is not None:
            u0, v0, u1, v1 = rect
            win = (slice(v0, v1 + 1), slice(u0, u1 + 1))
            index = _close_holes(index, config.close_px)
            ok = index >= 0
            z_all = camera.world_to_camera(pts)[:, 2] if (ok & (zc == 0)).any() else None
            if z_all is not None:  # closed holes take the depth of the point whose colour they took
                zc = np.where(ok, z_all[np.maximum(index, 0)], 0.0).astype(np.float32)
            face[win], zimg[win] = index, zc
            rgb[win] = np.where(ok[..., None], furniture.colors[np.maximum(index, 0)], 0)
        drawn = face >= 0
    visible = drawn.copy()
    u0, v0, u1, v1 = bounding_rect(drawn)
    if D is not None and u1 >= u0:
        win = (slice(v0, v1 + 1), slice(u0, u1 + 1))
        dc = drawn[win]
        flat = np.flatnonzero(dc)
        vis = np.zeros(dc.size, bool)
        vis[flat] = visibility_at(flat, zimg[win].reshape(-1)[flat], np.ones(len(flat), bool), D[win],
                                  None if M is None else M[win], config.zbuffer_eps)
        visible[win] = vis.reshape(dc.shape)
        hidden = dc & ~visible[win]
        rgb[win][hidden] = 0
        zimg[win][hidden] = 0.0
    depth = zimg
    for a in (rgb, visible, depth, drawn):
        a.setflags(write=False)
    return Projection(rgb, visible, depth, drawn)


def bounding_rect(mask: np.ndarray) -> tuple[int, int, int, int]:
    """Inclusive bounding rectangle (u0, v0, u1, v1) of a (H, W) bool mask; (-1, -1, -2, -2) when empty."""
    m = np.asarray(mask, bool)
    rows, cols = np.flatnonzero(m.any(1)), np.flatnonzero(m.any(0))
    if len(rows) == 0:
        return (-1, -1, -2, -2)
    return (int(cols[0]), int(rows[0]), int(cols[-1]), int(rows[-1]))


def rect_mask(rect, shape) -> np.ndarray:
    """(H, W) bool of an inclusive rectangle (u0, v0, u1, v1) (clipped to the image; empty for an empty one)."""
    H, W = shape
    out = np.zeros((H, W), bool)
    u0, v0, u1, v1 = (int(x) for x in rect)
    out[max(v0, 0):max(min(v1, H - 1) + 1, 0), max(u0, 0):max(min(u1, W - 1) + 1, 0)] = True
    return out


def generation_mask(mask: np.ndarray, projection_mask: np.ndarray) -> np.ndarray:
    """The generation mask (H, W) bool: the axis-aligned bounding rectangle of M ∪ the visible projection
    (both (H, W) bool)."""
    M = np.asarray(mask, bool)
    P = np.asarray(projection_mask, bool)
    if M.shape != P.shape:
        raise GopiInputError("projection_mask", f"shape {P.shape} does not match the mask's {M.shape}")
    return rect_mask(bounding_rect(M | P), M.shape)


__all__ = ["RenderConfig", "Projection", "splat_zbuffer", "rasterize_mesh", "posed_geometry", "render_furniture",
           "bounding_rect", "rect_mask", "generation_mask"]
