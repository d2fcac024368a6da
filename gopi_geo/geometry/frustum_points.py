"""Points on the insertion frustum's boundary (the paper's open scaffold P_f) and the frustum in
another rigid frame.

World z up, metres. A ``Frustum`` (``geometry.frustum``) has four lateral planes through the camera
centre; its lateral face j is spanned by the corner rays a, b of M's rectangle between the near and
far depths: ``x = c + z ((1 - s) r_a + s r_b)``, z in [z_near, z_far] (camera z, the rays have camera
z = 1), s in [0, 1]. The scaffold is open: nothing is sampled on the near or far caps' interiors.
"""
from __future__ import annotations

import numpy as np

from ..errors import GopiInputError
from .frustum import Frustum

# lateral faces as pairs of corner indices (corners: top-left, top-right, bottom-right, bottom-left)
FACES = ((3, 0), (0, 1), (1, 2), (2, 3))


def frustum_boundary_points(frustum: Frustum, n: int, seed: int = 0, edge_share: float = 0.3) -> np.ndarray:
    """(n, 3) world points on the frustum's boundary: ``1 - edge_share`` of them uniform in area on
    the four lateral faces, the rest on its edges (the four corner rays between z_near and z_far, and
    the rims of the near and far cross-sections), each point on an edge chosen uniformly along the
    edges' total length. Deterministic for ``seed``."""
    if not isinstance(n, (int, np.integer)) or n < 1:
        raise GopiInputError("n", f"must be an integer >= 1, got {n!r}")
    if not 0.0 <= edge_share <= 1.0:
        raise GopiInputError("edge_share", f"must be in [0, 1], got {edge_share!r}")
    rng = np.random.default_rng(seed)
    zn, zf = frustum.z_near, frustum.z_far
    rays = np.asarray(frustum.rays, dtype=np.float64)
    n_edge = int(round(n * edge_share))
    n_face = n - n_edge
    # faces: area of face j is proportional to |r_a - r_b| (a triangle fan from the centre), density in z ~ z
    widths = np.array([np.linalg.norm(rays[a] - rays[b]) for a, b in FACES])
    face = rng.choice(4, n_face, p=widths / widths.sum())
    z = np.sqrt(rng.uniform(zn * zn, zf * zf, n_face))
    s = rng.uniform(0.0, 1.0, n_face)
    ia = np.array([FACES[j][0] for j in face], dtype=np.int64)
    ib = np.array([FACES[j][1] for j in face], dtype=np.int64)
    pf = frustum.center + z[:, None] * ((1 - s)[:, None] * rays[ia] + s[:, None] * rays[ib])
    # edges: 4 corner rays of length (zf - zn) |r| and 8 rim segments of length z |r_a - r_b|
    lens = np.concatenate([(zf - zn) * np.linalg.norm(rays, axis=1), zn * widths, zf * widths])
    e = rng.choice(12, n_edge, p=lens / lens.sum())
    u = rng.uniform(0.0, 1.0, n_edge)
    pe = np.empty((n_edge, 3))
    ray_e = e < 4
    pe[ray_e] = frustum.center + (zn + u[ray_e] * (zf - zn))[:, None] * rays[e[ray_e]]
    rim = ~ray_e
    j = (e[rim] - 4) % 4
    zr = np.where(e[rim] < 8, zn, zf)
    a = np.array([FACES[k][0] for k in j], dtype=np.int64)
    b = np.array([FACES[k][1] for k in j], dtype=np.int64)
    pe[rim] = frustum.center + zr[:, None] * ((1 - u[rim])[:, None] * rays[a] + u[rim][:, None] * rays[b])
    return np.concatenate([pf, pe], 0)


def planes_in_frame(normals: np.ndarray, centre: np.ndarray, T_frame_from_world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A frustum's lateral planes (normals (4, 3) outward unit, centre (3,) the camera centre, on every
    plane; world) expressed in another rigid frame given ``T_frame_from_world`` (4, 4): (normals (4, 3),
    centre (3,)). Signed distances are frame-independent: ``(x_frame - centre') @ normals'.T`` equals
    ``(x_world - centre) @ normals.T`` for the same point."""
    T = np.asarray(T_frame_from_world, dtype=np.float64)
    if T.shape != (4, 4):
        raise GopiInputError("T_frame_from_world", f"expected shape (4, 4), got {T.shape}")
    R, t = T[:3, :3], T[:3, 3]
    return np.asarray(normals, np.float64) @ R.T, R @ np.asarray(centre, np.float64) + t
