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

from .mesh import MAT_FABRIC, MAT_GLASS, MAT_PLAID, MAT_PLANKS, MAT_RUG, MAT_STRIPES, MAT_TILES, MAT_WOOD, Mesh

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
        if mat.max(initial=0) >= MAT_TILES:  # the hard preset's textures (absent from f3d-v1 scenes)
            k = self._textures(origin, dirs, t, nrm, mat, k)
        k[mat == MAT_GLASS] = 1.05
        k[mat == MAT_FABRIC] *= 0.92
        k *= np.clip(1.08 - 0.03 * np.where(hit, t, 0.0), 0.75, 1.05).astype(np.float32)  # gentle distance falloff
        rgb = np.clip(base * (k[:, None] * 255.0), 0, 255)
        rgb[~hit] = 0
        return rgb.astype(np.uint8)

    def _textures(self, origin, dirs, t, nrm, mat, k):
        """Procedural patterns, a brightness factor per hit, from the hit point in the room frame:
        floor tiles (0.5 m, grout, per-tile tone), striped wallpaper (along the wall), wood grain,
        a rug's diamond pattern and checked fabric. Vectorised over the hits of each material."""
        sel = np.flatnonzero(mat >= MAT_TILES)
        P = (origin - self.tex_t).astype(np.float32) + t[sel, None] * dirs[sel]
        loc = P @ self.tex_R.astype(np.float32)  # room-local x, y, z
        m = mat[sel]
        f = np.ones(len(sel), np.float32)
        x, y, z = loc[:, 0], loc[:, 1], loc[:, 2]
        w = m == MAT_TILES
        if w.any():
            gx, gy = x[w] / 0.5, y[w] / 0.5
            ix, iy = np.floor(gx), np.floor(gy)
            grout = (np.minimum(gx - ix, gy - iy) < 0.025) | (np.maximum(gx - ix, gy - iy) > 0.975)
            speck = _hash(np.floor(x[w] / 0.03), np.floor(y[w] / 0.03))
            f[w] = np.where(grout, 0.62, 0.8 + 0.25 * _hash(ix + 3.0, iy) + 0.06 * speck)
        w = m == MAT_STRIPES
        if w.any():
            nl = nrm[sel[w]] @ self.tex_R.astype(np.float32)
            s = x[w] * -nl[:, 1] + y[w] * nl[:, 0]  # along the wall
            ph = (s / 0.18) % 1.0
            f[w] = np.where(np.abs(ph - 0.5) < 0.03, 0.74, np.where(ph < 0.5, 1.0, 0.87))
        w = m == MAT_WOOD
        if w.any():
            g = 31.0 * y[w] + 2.6 * np.sin(3.1 * x[w] + 5.3 * z[w]) + 1.4 * np.sin(11.0 * z[w] + 2.0 * x[w])
            f[w] = 0.84 + 0.16 * (0.5 + 0.5 * np.sin(g)) ** 2 + 0.04 * np.sin(0.7 * g)
        w = m == MAT_RUG
        if w.any():
            u, v = (x[w] / 0.22) % 1.0 - 0.5, (y[w] / 0.22) % 1.0 - 0.5
            d = np.abs(u) + np.abs(v)
            f[w] = np.where(d < 0.22, 0.62, np.where(d < 0.3, 1.08, np.where(np.abs(u) > 0.44, 0.8, 0.95)))
        w = m == MAT_PLAID
        if w.any():
            a = ((x[w] / 0.11) % 1.0 < 0.3).astype(np.float32) + ((y[w] / 0.11) % 1.0 < 0.3) + ((z[w] / 0.11) % 1.0 < 0.3)
            f[w] = 1.0 - 0.11 * a
        k = k.copy()
        k[sel] *= f
        return k
