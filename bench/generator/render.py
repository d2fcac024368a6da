"""RGB-D + instance rendering by ray casting (open3d RaycastingScene) with simple shading.

Rays are built with ``gopi_geo.types.Camera.rays`` (OpenCV convention, pixel centres at integer
coordinates, camera-z = 1 per ray), so open3d's ray parameter t_hit *is* the depth along camera z
and the saved K is exact (no half-pixel shift). One RaycastingScene per scene is built once and
reused for all of the scene's views.
"""
from __future__ import annotations

import numpy as np
import open3d as o3d

from gopi_geo.types import Camera

from .mesh import MAT_FABRIC, MAT_GLASS, MAT_PLANKS, Mesh

_LIGHT = np.array([0.35, 0.25, 0.9]) / np.linalg.norm([0.35, 0.25, 0.9])


def _hash(a, b):
    x = np.sin((a * 12.9898 + b * 78.233).astype(np.float32)) * np.float32(43758.5453)
    return x - np.floor(x)


class Renderer:
    """Ray caster for one static mesh.

    mesh: world-frame Mesh; instance: (M,) int32 instance id per face (-1 = structure);
    tex_R, tex_t: the room's local frame (world = tex_R @ local + tex_t), used for floor planks.
    """

    def __init__(self, mesh: Mesh, instance: np.ndarray, tex_R: np.ndarray | None = None, tex_t: np.ndarray | None = None,
                 nthreads: int = 0):
        self.mesh = mesh
        self.nthreads = int(nthreads)
        self.instance = np.asarray(instance, np.int32)
        self.scene = o3d.t.geometry.RaycastingScene()
        self.scene.add_triangles(o3d.core.Tensor(mesh.vertices.astype(np.float32)), o3d.core.Tensor(mesh.faces.astype(np.uint32)))
        self.tex_R = np.eye(3) if tex_R is None else np.asarray(tex_R, float)
        self.tex_t = np.zeros(3) if tex_t is None else np.asarray(tex_t, float)
        cols = mesh.colors.astype(np.float32) / 255.0
        self.face_colors = np.concatenate([cols, np.zeros((1, 3), np.float32)])  # last row: miss
        self.face_mat = np.concatenate([mesh.materials, [0]]).astype(np.uint8)
        self.face_inst = np.concatenate([self.instance, [-2]]).astype(np.int32)  # -2: no hit

    def cast(self, origin: np.ndarray, dirs: np.ndarray):
        """Cast rays origin (3,) + t * dirs (N, 3). Returns t (N,) float32 (inf = miss), face (N,) int32 (-1 = miss), normals (N, 3)."""
        rays = np.empty((len(dirs), 6), np.float32)
        rays[:, :3] = np.asarray(origin, np.float32)
        rays[:, 3:] = dirs
        ans = self.scene.cast_rays(o3d.core.Tensor(rays), nthreads=self.nthreads)
        t = ans["t_hit"].numpy()
        prim = ans["primitive_ids"].numpy().view(np.int32)  # open3d's invalid id 2**32 - 1 reads as -1
        return t, prim, ans["primitive_normals"].numpy()

    def render(self, camera: Camera, shade: bool = True, stride: int = 1, window=None):
        """Render a frame. Returns (rgb (H, W, 3) uint8 or None, depth (H, W) float32 metres along camera z
        (0 = miss), instance (H, W) int32 (-1 structure, -2 miss, k >= 0 furniture instance k), incidence (H, W)
        float32 = |cos| of the angle between ray and surface normal (0 = miss)).

        stride > 1 renders only every stride-th pixel in each direction (a quick preview, images of size
        ceil(H/stride) x ceil(W/stride)). window = (u0, v0, u1, v1) (inclusive pixels) casts rays only there;
        pixels outside it are returned as misses. Ray directions are those of ``Camera.rays`` (camera z = 1),
        computed here in float32 for speed.
        """
        Hf, Wf = len(range(0, camera.height, stride)), len(range(0, camera.width, stride))
        if window is None:
            c0, r0, c1, r1 = 0, 0, Wf - 1, Hf - 1
        else:
            c0, r0 = max(0, int(window[0])), max(0, int(window[1]))
            c1, r1 = min(Wf - 1, int(window[2])), min(Hf - 1, int(window[3]))
        u = (np.arange(c0, c1 + 1, dtype=np.float32) * stride - np.float32(camera.cx)) / np.float32(camera.fx)
        v = (np.arange(r0, r1 + 1, dtype=np.float32) * stride - np.float32(camera.cy)) / np.float32(camera.fy)
        H, W = len(v), len(u)
        R = camera.R_world_from_camera.astype(np.float32)
        dirs = (u[None, :, None] * R[:, 0] + v[:, None, None] * R[:, 1] + R[:, 2]).reshape(-1, 3)
        t, face, nrm = self.cast(camera.center, dirs)
        hit = face >= 0
        depth = np.where(hit, t, 0.0).astype(np.float32).reshape(H, W)
        inst = self.face_inst[face].reshape(H, W)
        inv_len = (1.0 / np.sqrt(u[None, :] ** 2 + v[:, None] ** 2 + 1.0)).ravel()
        cosv = np.einsum("ij,ij->i", nrm, dirs) * inv_len
        inc = np.where(hit, np.abs(cosv), 0.0).astype(np.float32)
        rgb = self._shade(camera.center, dirs, t, face, nrm, cosv, inc).reshape(H, W, 3) if shade else None
        inc = inc.reshape(H, W)
        if (H, W) == (Hf, Wf):
            return rgb, depth, inst, inc
        full = [np.zeros((Hf, Wf, 3), np.uint8) if shade else None, np.zeros((Hf, Wf), np.float32),
                np.full((Hf, Wf), -2, np.int32), np.zeros((Hf, Wf), np.float32)]
        for f, a in zip(full, (rgb, depth, inst, inc)):
            if f is not None:
                f[r0:r1 + 1, c0:c1 + 1] = a
        return tuple(full)

    def _shade(self, origin, dirs, t, face, nrm, cosv, inc):
        hit = face >= 0
        base = self.face_colors[face]
        n_dot_l = nrm @ (self.tex_R @ _LIGHT).astype(np.float32)
        n_dot_l = np.where(cosv > 0, -n_dot_l, n_dot_l)  # normals made to face the camera
        k = 0.38 + 0.4 * inc + 0.27 * np.clip(n_dot_l, 0, None)
        mat = self.face_mat[face]
        pl = np.flatnonzero(mat == MAT_PLANKS)
        if len(pl):
            P = (origin - self.tex_t).astype(np.float32) + t[pl, None] * dirs[pl]
            loc = P @ self.tex_R[:, :2].astype(np.float32)
            row = np.floor(loc[:, 1] / 0.14)
            seg = np.floor(loc[:, 0] / 1.2 + _hash(row, 1.0))
            var = 0.82 + 0.22 * _hash(row, seg)
            gap = (loc[:, 1] / 0.14 - row) < 0.05
            k[pl] *= np.where(gap, 0.6, var).astype(np.float32)
        k[mat == MAT_GLASS] = 1.05
        k[mat == MAT_FABRIC] *= 0.92
        k *= np.clip(1.08 - 0.03 * np.where(hit, t, 0.0), 0.75, 1.05).astype(np.float32)  # gentle distance falloff
        rgb = np.clip(base * (k[:, None] * 255.0), 0, 255)
        rgb[~hit] = 0
        return rgb.astype(np.uint8)
