"""Tiny triangle-mesh toolkit for procedural geometry (NumPy only).

A ``Mesh`` holds vertices (N, 3) float64 metres, faces (M, 3) int32 (counter-clockwise seen from
outside, so normals point outwards) and per-face colours (M, 3) uint8, plus a per-face material id
(M,) uint8 used by the renderer for simple textures (0 plain, 1 wood planks, 2 fabric grain, 3 glass;
the hard preset's textured materials: 4 floor tiles, 5 striped wallpaper, 6 wood grain, 7 patterned
rug, 8 checked fabric).
Everything here is pure and vectorised; nothing modifies its inputs.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MAT_PLAIN, MAT_PLANKS, MAT_FABRIC, MAT_GLASS = 0, 1, 2, 3
MAT_TILES, MAT_STRIPES, MAT_WOOD, MAT_RUG, MAT_PLAID = 4, 5, 6, 7, 8

# unit cube corners (x, y, z in {-0.5, 0.5}) and its 12 outward-facing triangles
_CUBE_V = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)], dtype=np.float64)
_CUBE_F = np.array([
    [0, 1, 3], [0, 3, 2],  # -x
    [4, 6, 7], [4, 7, 5],  # +x
    [0, 4, 5], [0, 5, 1],  # -y
    [2, 3, 7], [2, 7, 6],  # +y
    [0, 2, 6], [0, 6, 4],  # -z
    [1, 5, 7], [1, 7, 3],  # +z
], dtype=np.int32)


@dataclass(frozen=True, eq=False)
class Mesh:
    vertices: np.ndarray
    faces: np.ndarray
    colors: np.ndarray
    materials: np.ndarray

    @property
    def n_faces(self) -> int:
        return int(len(self.faces))

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) min and max corner."""
        return np.stack([self.vertices.min(0), self.vertices.max(0)])

    def transformed(self, R: np.ndarray, t: np.ndarray) -> "Mesh":
        """Apply x -> R x + t (R (3, 3) rotation, t (3,))."""
        return Mesh(self.vertices @ np.asarray(R).T + np.asarray(t), self.faces, self.colors, self.materials)

    def to_trimesh(self):
        import trimesh

        return trimesh.Trimesh(self.vertices.copy(), self.faces.copy(), face_colors=np.c_[self.colors, np.full(len(self.faces), 255, np.uint8)],
                               process=False)


def with_materials(m: Mesh, materials) -> Mesh:
    """The same mesh with per-face materials ``materials`` (M,) (or one id for all faces)."""
    mat = np.broadcast_to(np.asarray(materials, np.uint8), (m.n_faces,)).copy()
    return Mesh(m.vertices, m.faces, m.colors, mat)


def concat(meshes) -> Mesh:
    """Concatenate meshes into one (face indices re-based)."""
    meshes = [m for m in meshes if m.n_faces]
    if not meshes:
        return Mesh(np.zeros((0, 3)), np.zeros((0, 3), np.int32), np.zeros((0, 3), np.uint8), np.zeros(0, np.uint8))
    offs = np.cumsum([0] + [len(m.vertices) for m in meshes[:-1]])
    return Mesh(np.concatenate([m.vertices for m in meshes]),
                np.concatenate([m.faces + o for m, o in zip(meshes, offs)]).astype(np.int32),
                np.concatenate([m.colors for m in meshes]),
                np.concatenate([m.materials for m in meshes]))


def _colored(v, f, color, material) -> Mesh:
    c = np.broadcast_to(np.asarray(color, dtype=np.uint8), (len(f), 3)).copy()
    return Mesh(v, f, c, np.full(len(f), material, np.uint8))


def box(center, size, color, yaw: float = 0.0, material: int = MAT_PLAIN) -> Mesh:
    """Axis-aligned (then yawed about z) box. center (3,), size (3,) metres, color (3,) uint8."""
    v = _CUBE_V * np.asarray(size, dtype=np.float64)
    if yaw:
        c, s = np.cos(yaw), np.sin(yaw)
        v = v @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]]).T
    return _colored(v + np.asarray(center, dtype=np.float64), _CUBE_F, color, material)


def box_minmax(lo, hi, color, material: int = MAT_PLAIN) -> Mesh:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return box((lo + hi) / 2, hi - lo, color, material=material)


def cylinder(base, radius: float, height: float, color, segments: int = 16, material: int = MAT_PLAIN,
             radius_top: float | None = None) -> Mesh:
    """Closed z-aligned cylinder (or frustum when radius_top is given) standing on ``base`` (3,)."""
    rt = radius if radius_top is None else radius_top
    a = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    ring = np.stack([np.cos(a), np.sin(a)], -1)
    bot = np.c_[ring * radius, np.zeros(segments)]
    top = np.c_[ring * rt, np.full(segments, height)]
    v = np.concatenate([bot, top, [[0, 0, 0], [0, 0, height]]]) + np.asarray(base, float)
    i = np.arange(segments)
    j = (i + 1) % segments
    cb, ct = 2 * segments, 2 * segments + 1
    side = np.concatenate([np.stack([i, j, j + segments], -1), np.stack([i, j + segments, i + segments], -1)])
    caps = np.concatenate([np.stack([np.full(segments, cb), j, i], -1), np.stack([np.full(segments, ct), i + segments, j + segments], -1)])
    return _colored(v, np.concatenate([side, caps]).astype(np.int32), color, material)


def quad(p0, p1, p2, p3, color, material: int = MAT_PLAIN) -> Mesh:
    """Planar quad p0-p1-p2-p3 (counter-clockwise seen from the front side), as two triangles."""
    v = np.array([p0, p1, p2, p3], dtype=np.float64)
    return _colored(v, np.array([[0, 1, 2], [0, 2, 3]], np.int32), color, material)
