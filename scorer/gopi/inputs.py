"""The GOPI inputs of one case, as in the paper: scene points P_s (valid depth outside M), the
frustum boundary points P_f, the furniture points P_o (object frame), and what the frustum loss's
visibility test needs (camera, a low-resolution masked depth and M). ``case_arrays`` makes them for
a case, ``build_cache`` for a whole split (an .npz under runs/, so epochs are cheap), ``InputCache``
reads one back.

World z up, metres, OpenCV camera. Fixed-size arrays per case (points sampled with replacement when
a case has fewer), so a split stacks into one array per field.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from gopi_geo.config import FrustumConfig
from gopi_geo.errors import GopiInputError
from gopi_geo.geometry.frustum import insertion_frustum
from gopi_geo.geometry.frustum_points import frustum_boundary_points
from gopi_geo.geometry.pointcloud import backproject_valid
from gopi_geo.types import FurniturePrior, SceneObservation
from gopi_geo.voxel import voxel_downsample

from .config import InputConfig

# point kinds (the one-hot type feature)
SCENE, FRUSTUM, FURNITURE = 0, 1, 2
CACHE_VERSION = 1


class ImageFeatures(Protocol):
    """The per-point image-feature slot (the paper's DINOv2 embedding): called with the scene RGB
    (H, W, 3) uint8 and pixel rows / cols (N,) of the scene points, returns (N, image_dim) float32.
    Frustum and furniture points get zeros. The default, ``zero_image_features``, returns zeros."""

    def __call__(self, rgb: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray: ...


def zero_image_features(dim: int):
    """An ``ImageFeatures`` returning (N, dim) zeros (no image model is shipped or downloaded)."""
    def fn(rgb, rows, cols):
        return np.zeros((len(rows), dim), np.float32)
    return fn


def _take(n_have: int, n: int, rng) -> np.ndarray:
    """n indices into n_have items: a random subset, or all of them plus random repeats."""
    if n_have >= n:
        return np.sort(rng.choice(n_have, n, replace=False))
    return np.concatenate([np.arange(n_have), rng.choice(n_have, n - n_have, replace=True)])


def case_arrays(scene: SceneObservation, furniture: FurniturePrior, cfg: InputConfig = InputConfig(),
                seed: int = 0, image_features: ImageFeatures | None = None) -> dict:
    """The inputs of one case as a dict of arrays (no reference pose):

    scene_xyz (S, 3) float32 world, scene_rgb (S, 3) uint8, scene_img (S, D) float32 (D =
    cfg.image_dim); frustum_xyz (F, 3) float32 world; furn_xyz (O, 3) float32 object frame, furn_rgb
    (O, 3) uint8; normals (4, 3), centre (3,) the frustum's lateral planes (world, outward);
    K (3, 3) and T_world_from_camera (4, 4) float64; depth_lr (h, w) float32 masked depth every
    ``depth_stride`` px (0 = unknown), mask_lr (h, w) bool M on that grid; support () int (0 floor,
    1 ceiling). S, F, O = cfg.cache_scene, cache_frustum, cache_furniture. Deterministic for ``seed``."""
    if not isinstance(scene, SceneObservation):
        raise GopiInputError("scene", f"expected a SceneObservation, got {type(scene).__name__}")
    if not isinstance(furniture, FurniturePrior):
        raise GopiInputError("furniture", f"expected a FurniturePrior, got {type(furniture).__name__}")
    rng = np.random.default_rng(seed)
    cam = scene.camera
    P, rows, cols = backproject_valid(scene.depth, cam)
    keys = np.stack([rows, cols], 1).astype(np.float64)
    Q, rc = voxel_downsample(P, cfg.scene_voxel, np.concatenate([scene.rgb[rows, cols].astype(np.float64), keys], 1))
    sel = _take(len(Q), cfg.cache_scene, rng)
    scene_xyz, rgb = Q[sel], rc[sel, :3]
    r, c = np.rint(rc[sel, 3]).astype(np.int64), np.rint(rc[sel, 4]).astype(np.int64)
    img = (image_features or zero_image_features(cfg.image_dim))(scene.rgb, r, c)
    img = np.asarray(img, np.float32)
    if img.shape != (len(sel), cfg.image_dim):
        raise GopiInputError("image_features", f"returned shape {img.shape}, expected ({len(sel)}, {cfg.image_dim})")
    fr = insertion_frustum(scene.depth, scene.mask, cam, FrustumConfig())
    fpts = frustum_boundary_points(fr, cfg.cache_frustum, seed)
    fo = _take(len(furniture.points), cfg.cache_furniture, rng)
    s = cfg.depth_stride
    o = s // 2
    depth_lr = np.array(np.asarray(scene.depth, np.float32)[o::s, o::s])  # a copy, not a view of the full map
    H, W = scene.mask.shape
    h, w = -(-H // s), -(-W // s)
    Mp = np.zeros((h * s, w * s), bool)
    Mp[:H, :W] = scene.mask
    mask_lr = Mp.reshape(h, s, w, s).any((1, 3))[: depth_lr.shape[0], : depth_lr.shape[1]]
    return {
        "scene_xyz": scene_xyz.astype(np.float32), "scene_rgb": np.clip(np.rint(rgb), 0, 255).astype(np.uint8),
        "scene_img": img, "frustum_xyz": fpts.astype(np.float32),
        "furn_xyz": furniture.points[fo].astype(np.float32), "furn_rgb": furniture.colors[fo].astype(np.uint8),
        "normals": fr.normals.astype(np.float64), "centre": fr.center.astype(np.float64),
        "K": cam.K.astype(np.float64), "T_world_from_camera": cam.T_world_from_camera.astype(np.float64),
        "depth_lr": depth_lr, "mask_lr": mask_lr, "support": np.int64(furniture.support == "ceiling"),
    }


def cache_fields(cfg: InputConfig) -> tuple:
    """The InputConfig fields a cache depends on (the per-pass point counts are not among them)."""
    return (cfg.scene_voxel, cfg.cache_scene, cfg.cache_frustum, cfg.cache_furniture, cfg.depth_stride, cfg.image_dim)


def lowres_K(K: np.ndarray, stride: int) -> np.ndarray:
    """(3, 3) intrinsics of the grid sampling pixel centres ``stride // 2 + stride * i`` of an image of
    intrinsics K (3, 3)."""
    Kl = np.array(K, dtype=np.float64)
    o = stride // 2
    Kl[0, 0] /= stride
    Kl[1, 1] /= stride
    Kl[0, 2] = (Kl[0, 2] - o) / stride
    Kl[1, 2] = (Kl[1, 2] - o) / stride
    return Kl


@dataclass
class InputCache:
    """A split's stacked ``case_arrays`` (each field (G, ...)), the reference poses ref_t (G, 3),
    ref_yaw (G,), room_yaw (G,) (radians, one room axis; the other is +pi/2), the case names and the
    InputConfig the cache was made with."""

    arrays: dict
    cases: list
    config: InputConfig

    def __len__(self) -> int:
        return len(self.cases)

    def case(self, i: int) -> dict:
        """The arrays of case ``i`` (views, not copies: read only)."""
        return {k: v[i] for k, v in self.arrays.items()}

    def save(self, path) -> None:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp.npz")
        meta = json.dumps({"version": CACHE_VERSION, "config": self.config.__dict__})
        np.savez(tmp, cases=np.array(self.cases), meta=np.array(meta), **self.arrays)
        tmp.replace(path)

    @classmethod
    def load(cls, path) -> "InputCache":
        path = Path(path)
        if not path.is_file():
            raise GopiInputError(str(path), "input cache is missing")
        with np.load(path) as z:
            meta = json.loads(str(z["meta"]))
            if meta.get("version") != CACHE_VERSION:
                raise GopiInputError(str(path), f"cache version {meta.get('version')} != {CACHE_VERSION}: rebuild it")
            arrays = {k: z[k] for k in z.files if k not in ("cases", "meta")}
            cases = [str(c) for c in z["cases"]]
        return cls(arrays, cases, InputConfig(**meta["config"]))


def _stack(items: list[dict]) -> dict:
    """Stack per-case dicts; low-resolution maps of different sizes are zero-padded to the largest."""
    out = {}
    for k in items[0]:
        vals = [np.asarray(d[k]) for d in items]
        if k in ("depth_lr", "mask_lr"):
            h = max(v.shape[0] for v in vals)
            w = max(v.shape[1] for v in vals)
            pad = np.zeros((len(vals), h, w), vals[0].dtype)
            for i, v in enumerate(vals):
                pad[i, : v.shape[0], : v.shape[1]] = v
            out[k] = pad
        else:
            out[k] = np.stack(vals)
    return out


def _cache_job(payload, shared=None):
    """The executor's task: one case folder's ``case_arrays`` and its reference pose / room yaw."""
    from gopi_geo.executor import local_dir
    from gopi_geo.io import load_case, load_reference

    d, cfg, seed = payload
    with local_dir(d) as local:
        case, ref = load_case(local), load_reference(local)
        return case_arrays(case.scene, case.furniture, cfg, seed), ref.pose.t, ref.pose.yaw, ref.room_axis_yaw


def build_cache(case_dirs, path, cfg: InputConfig = InputConfig(), seed: int = 0, progress: bool = True,
                executor=None) -> InputCache:
    """Load every case folder of ``case_dirs`` (with its reference.json: training / evaluation only),
    make its ``case_arrays`` (seed ``seed + index``) and save the stacked cache at ``path`` (.npz).
    Each case is a task of the batch executor (``executor``: an ExecutorConfig; default: in this
    process), the cache in the order of ``case_dirs`` whatever the schedule; a case whose task fails
    is left out with a warning naming it. Returns the cache. An existing cache at ``path`` made with
    the same cases and ``cfg`` is reused."""
    import warnings
    from dataclasses import replace

    from gopi_geo.config import ExecutorConfig
    from gopi_geo.executor import Task, execute, pack_dir

    case_dirs = [Path(c) for c in case_dirs]
    if not case_dirs:
        raise GopiInputError("cases", "no cases to cache")
    names = [f"{c.parent.name}/{c.name}" for c in case_dirs]
    path = Path(path)
    if path.is_file():
        try:
            old = InputCache.load(path)
            if old.cases == names and cache_fields(old.config) == cache_fields(cfg):
                return old
        except GopiInputError:
            pass
    ecfg = executor if executor is not None else replace(ExecutorConfig(), workers=1, memory_mb=None)
    tasks = [Task(f"{i}:{c}", (str(c), cfg, seed + i)) for i, c in enumerate(case_dirs)]
    got = {o.key: o for o in execute(_cache_job, tasks, ecfg, progress=progress, desc=f"gopi inputs {path.name}",
                                     unit="case", ship=lambda p: (pack_dir(p[0]),) + p[1:])}
    failed = {t.key: got[t.key].error if t.key in got else "not run" for t in tasks if not (t.key in got and got[t.key].ok)}
    if failed:
        warnings.warn(f"{len(failed)} cases left out of the GOPI inputs, their tasks failed: "
                      + "; ".join(f"{k}: {e}" for k, e in list(failed.items())[:5]), stacklevel=2)
    kept = [(n, got[t.key].value) for n, t in zip(names, tasks) if t.key not in failed]
    if not kept:
        raise GopiInputError("cases", "no usable case to cache")
    arrays = _stack([v[0] for _, v in kept])
    arrays["ref_t"] = np.asarray([v[1] for _, v in kept], np.float64)
    arrays["ref_yaw"] = np.asarray([v[2] for _, v in kept], np.float64)
    arrays["room_yaw"] = np.asarray([v[3] for _, v in kept], np.float64)
    cache = InputCache(arrays, [n for n, _ in kept], cfg)
    cache.save(path)
    return cache
