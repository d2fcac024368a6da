"""Network states from cached case inputs: the environment (scene + frustum points) and the frustum
planes expressed in a furniture frame, the furniture fixed at the origin of that frame.

Frames: world (z up, metres); the *current* frame is the furniture's frame at the current pose
estimate p: ``x_cur = p^-1 x_world``. Training (the paper's noise-perturbed states): with the
reference pose p*, the environment in the reference furniture frame y = p*^-1 x is moved by a random
update D = (dt, dyaw): ``x_cur = R(dyaw) y + dt``, i.e. the current pose is p = p* D^-1 and the
network learns the forward update D (``p* = p D``). Poses compose as 4x4 matrices
``[[Rz(yaw), t], [0, 1]]``.
"""
from __future__ import annotations

import math

import numpy as np
import torch

from gopi_geo.geometry.frustum_points import planes_in_frame

from .config import GopiConfig, InputConfig, yaw_sigma
from .inputs import FRUSTUM, SCENE, InputCache, lowres_K
from .losses import Targets
from .model import State


def pose_matrix(t, yaw: float) -> np.ndarray:
    """(4, 4) [[Rz(yaw), t], [0, 1]] of t (3,) metres and yaw radians."""
    c, s = math.cos(yaw), math.sin(yaw)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:3, 3] = t
    return T


def matrix_pose(T: np.ndarray) -> tuple[np.ndarray, float]:
    """(t (3,), yaw) of an upright (4, 4) pose matrix."""
    return np.array(T[:3, 3]), math.atan2(T[1, 0], T[0, 0])


def inverse(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid (4, 4) transform."""
    out = np.eye(4)
    out[:3, :3] = T[:3, :3].T
    out[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return out


def sample_points(arr: dict, cfg: InputConfig, rng) -> dict:
    """The points of one pass from one case's cached arrays: ``cfg.n_scene`` scene points and
    ``cfg.n_frustum`` frustum points (world), ``cfg.n_furniture`` furniture points (object frame), a
    random subset of the cache each (without replacement when the cache holds enough). Returns
    env_xyz (Ne, 3) float64 world, env_rgb (Ne, 3) float32 in [0, 1], env_kind (Ne,) int64, env_img
    (Ne, D), furn_xyz (No, 3), furn_rgb (No, 3), furn_img (No, D)."""
    def pick(n_have, n):
        return rng.choice(n_have, n, replace=n > n_have)

    si = pick(len(arr["scene_xyz"]), cfg.n_scene)
    fi = pick(len(arr["frustum_xyz"]), cfg.n_frustum) if cfg.n_frustum else np.zeros(0, np.int64)
    oi = pick(len(arr["furn_xyz"]), cfg.n_furniture)
    D = cfg.image_dim
    env_xyz = np.concatenate([arr["scene_xyz"][si], arr["frustum_xyz"][fi]]).astype(np.float64)
    env_rgb = np.concatenate([arr["scene_rgb"][si] / 255.0, np.zeros((len(fi), 3))]).astype(np.float32)
    env_kind = np.concatenate([np.full(len(si), SCENE), np.full(len(fi), FRUSTUM)]).astype(np.int64)
    scene_img = np.asarray(arr["scene_img"])[si] if D else np.zeros((len(si), 0), np.float32)
    env_img = np.concatenate([scene_img, np.zeros((len(fi), D), np.float32)]).astype(np.float32)
    return {"env_xyz": env_xyz, "env_rgb": env_rgb, "env_kind": env_kind, "env_img": env_img,
            "furn_xyz": np.asarray(arr["furn_xyz"][oi], np.float64),
            "furn_rgb": (arr["furn_rgb"][oi] / 255.0).astype(np.float32),
            "furn_img": np.zeros((len(oi), D), np.float32)}


def make_state(points: list[dict], arrays: list[dict], T_cur_from_world: np.ndarray) -> State:
    """A State of B cases: ``points`` (``sample_points`` of each, world environment), their cached
    ``arrays`` and the current frames T_cur_from_world (B, 4, 4)."""
    env, nrm, ctr = [], [], []
    for p, a, T in zip(points, arrays, T_cur_from_world):
        env.append(p["env_xyz"] @ T[:3, :3].T + T[:3, 3])
        n, c = planes_in_frame(a["normals"], a["centre"], T)
        nrm.append(n)
        ctr.append(c)

    def f32(x):
        return torch.as_tensor(np.asarray(x), dtype=torch.float32)

    return State(env_xyz=f32(np.stack(env)), env_rgb=f32(np.stack([p["env_rgb"] for p in points])),
                 env_kind=torch.as_tensor(np.stack([p["env_kind"] for p in points])),
                 env_img=f32(np.stack([p["env_img"] for p in points])),
                 furn_xyz=f32(np.stack([p["furn_xyz"] for p in points])),
                 furn_rgb=f32(np.stack([p["furn_rgb"] for p in points])),
                 furn_img=f32(np.stack([p["furn_img"] for p in points])),
                 normals=f32(np.stack(nrm)), centre=f32(np.stack(ctr)))


def sample_update(arr: dict, ref: np.ndarray, cfg: GopiConfig, rng) -> np.ndarray:
    """(4, 4) a training update D for one case with reference pose matrix ``ref``: Gaussian about the
    reference ("gauss"), or the one from the inference start (frustum centre, uniform yaw) to the
    reference ("init")."""
    if cfg.perturb.mode == "init":
        start = pose_matrix(np.asarray(arr["frustum_xyz"], np.float64).mean(0), rng.uniform(-math.pi, math.pi))
        return inverse(start) @ ref
    return pose_matrix(rng.normal(0.0, cfg.perturb.sigma_t, 3), rng.normal(0.0, yaw_sigma(cfg.perturb)))


def training_batch(cache: InputCache, idx, rng, cfg: GopiConfig) -> tuple[State, Targets]:
    """The perturbed training states of cases ``idx`` of ``cache`` with their targets."""
    pts, arrs, Tc, dt, dyaw, room, Tcam, Kl = [], [], [], [], [], [], [], []
    for i in idx:
        a = cache.case(int(i))
        ref = pose_matrix(a["ref_t"], float(a["ref_yaw"]))
        D = sample_update(a, ref, cfg, rng)
        T = D @ inverse(ref)  # current frame from world
        t, y = matrix_pose(D)
        pts.append(sample_points(a, cfg.inputs, rng))
        arrs.append(a)
        Tc.append(T)
        dt.append(t)
        dyaw.append(y)
        room.append(float(a["room_yaw"]) - float(a["ref_yaw"]) + y)
        Tcam.append(inverse(a["T_world_from_camera"]) @ inverse(T))
        Kl.append(lowres_K(a["K"], cache.config.depth_stride))
    state = make_state(pts, arrs, np.stack(Tc))

    def f32(x):
        return torch.as_tensor(np.asarray(x), dtype=torch.float32)

    tg = Targets(dt=f32(dt), dyaw=f32(dyaw), room_yaw=f32(room), T_cam_from_cur=f32(np.stack(Tcam)),
                 K_lr=f32(np.stack(Kl)), depth_lr=f32(np.stack([a["depth_lr"] for a in arrs])),
                 mask_lr=torch.as_tensor(np.stack([a["mask_lr"] for a in arrs]).astype(bool)))
    return state, tg
