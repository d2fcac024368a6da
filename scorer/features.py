"""Candidate features for the learned scorer, extracted in batch from a placer ``CandidateSet``.

Descriptors (N, D): the placer's geometric descriptors (projection fit and overflow, frustum
coverage, wall distances behind / in front / to the sides, room-axis alignment, free space ahead,
collision and free-space measures, distance to the camera), the object's size and height above the
floor, and a category one-hot. Local context (N, K, 4): the K scene points nearest to the
candidate in xy within ``radius`` metres, in the candidate's frame (x forward, y left, z up from the
floor), scaled by 1 / radius, with a 4th channel 1 for real points and 0 for padding.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gopi_geo.errors import GopiInputError

# the placer's descriptor names, grouped for the ablation study
DESCRIPTOR_GROUPS = {
    "fit": ("fit_iou", "overflow", "coverage", "inside_frustum", "edge_left", "edge_top", "edge_right", "edge_bottom"),
    "walls": ("wall_back", "wall_front", "wall_left", "wall_right", "wall_pen"),
    "axes": ("axis_align", "faces_camera"),
    "free_space": ("ahead_free", "ahead_blocked", "ahead_unknown", "under_occupied", "hidden", "behind_structure",
                   "collision", "collides", "n_failed"),
    "layout": ("cam_dist", "support_gap", "furniture_ahead", "furniture_behind", "faces_nearest_furniture"),
}
DESCRIPTORS = tuple(n for g in DESCRIPTOR_GROUPS.values() for n in g)
# the descriptor columns of rankers saved before the seat descriptors (furniture_ahead / _behind,
# faces_nearest_furniture) existed (their .json has no "descriptors" list): kept so those weights
# still load and score the same
DESCRIPTORS_V1 = tuple(n for n in DESCRIPTORS if n not in ("furniture_ahead", "furniture_behind", "faces_nearest_furniture"))
CATEGORIES = ("bed", "nightstand", "wardrobe", "dresser", "desk", "chair", "office_chair", "armchair", "sofa",
              "coffee_table", "tv_stand", "dining_table", "round_table", "bookshelf", "cabinet", "ceiling_lamp",
              "floor_lamp")


@dataclass(frozen=True)
class FeatureConfig:
    """radius (metres) and k (points) of the local context; context_voxel: scene point grid (metres)
    used for the context; drop: descriptor groups to zero out (for ablations), "category", "size",
    "context" are accepted too; descriptors: the placer descriptors used as columns, in order (a
    ranker keeps the list it was trained with)."""

    radius: float = 1.5
    k: int = 64
    context_voxel: float = 0.08
    drop: tuple = ()
    descriptors: tuple = DESCRIPTORS


def feature_names(config: FeatureConfig = FeatureConfig()) -> tuple:
    """Names of the descriptor columns, in order."""
    return tuple(config.descriptors) + ("size_x", "size_y", "size_z", "height_above_floor") + tuple(
        f"cat_{c}" for c in CATEGORIES)


def descriptor_matrix(cs, config: FeatureConfig = FeatureConfig()) -> np.ndarray:
    """(N, D) float32 descriptors of the N candidates of a CandidateSet."""
    n = len(cs.t)
    missing = [name for name in config.descriptors if name not in cs.desc]
    if missing:
        raise GopiInputError("features.descriptors", f"the placer does not compute {missing}")
    cols = [np.asarray(cs.desc[name], np.float64).reshape(n) for name in config.descriptors]
    size = cs.furn.bounds[1] - cs.furn.bounds[0]
    floor = cs.geom.support.floor_z(cs.t[:, :2])
    cols += [np.full(n, size[0]), np.full(n, size[1]), np.full(n, size[2]), cs.t[:, 2] + cs.furn.bounds[0, 2] - floor]
    onehot = np.zeros((n, len(CATEGORIES)))
    if cs.prior.category in CATEGORIES:
        onehot[:, CATEGORIES.index(cs.prior.category)] = 1.0
    X = np.concatenate([np.stack(cols, 1), onehot], 1)
    names = feature_names(config)
    for g in config.drop:
        idx = []
        if g in DESCRIPTOR_GROUPS:
            idx = [names.index(c) for c in DESCRIPTOR_GROUPS[g] if c in names]
        elif g == "category":
            idx = [i for i, c in enumerate(names) if c.startswith("cat_")]
        elif g == "size":
            idx = [names.index(c) for c in ("size_x", "size_y", "size_z", "height_above_floor")]
        X[:, idx] = 0.0
    return np.nan_to_num(X, nan=0.0, posinf=10.0, neginf=-10.0).astype(np.float32)


def local_context(cs, config: FeatureConfig = FeatureConfig()) -> np.ndarray:
    """(N, K, 4) float32 local scene points around each candidate, in the candidate's frame."""
    from scipy.spatial import cKDTree

    from gopi_geo.geometry.voxel import voxel_downsample

    n, K, R = len(cs.t), config.k, config.radius
    out = np.zeros((n, K, 4), np.float32)
    if "context" in config.drop:
        return out
    P, _ = voxel_downsample(cs.geom.points, config.context_voxel)
    if len(P) == 0:
        return out
    tree = cKDTree(P[:, :2])
    d, idx = tree.query(cs.t[:, :2], k=min(K, len(P)), distance_upper_bound=R)
    d = d.reshape(n, -1)
    idx = idx.reshape(n, -1)
    ok = np.isfinite(d)
    Q = P[np.where(ok, idx, 0)]  # (N, k, 3)
    rel = Q - cs.t[:, None, :]
    c, s = np.cos(cs.yaw)[:, None], np.sin(cs.yaw)[:, None]
    floor = cs.geom.support.floor_z(cs.t[:, :2])[:, None]
    k = rel.shape[1]
    out[:, :k, 0] = (c * rel[..., 0] + s * rel[..., 1]) / R
    out[:, :k, 1] = (-s * rel[..., 0] + c * rel[..., 1]) / R
    out[:, :k, 2] = (Q[..., 2] - floor) / R
    out[:, :k, 3] = 1.0
    out[:, :k][~ok] = 0.0
    return out


def candidate_features(cs, config: FeatureConfig = FeatureConfig()) -> tuple[np.ndarray, np.ndarray]:
    """(descriptors (N, D), local context (N, K, 4)) of a CandidateSet."""
    return descriptor_matrix(cs, config), local_context(cs, config)


def pose_distance(t: np.ndarray, yaw: np.ndarray, ref_t: np.ndarray, ref_yaw: float, symmetry: int = 1,
                  yaw_weight: float = 0.3, plain_yaw_weight: float = 0.0) -> np.ndarray:
    """Training label (N,): translation error (metres) + yaw_weight * symmetry-aware yaw error
    (radians) + plain_yaw_weight * yaw error ignoring the symmetry (radians). symmetry: 1 none, 2
    (180 degrees), 4 (90 degrees), 0 (rotationally symmetric). A small ``plain_yaw_weight`` breaks
    the tie between a symmetric object's equivalent yaws in favour of the reference's own."""
    from gopi_geo.bench.metrics import yaw_error

    e_t = np.linalg.norm(np.asarray(t) - ref_t, axis=1)
    return label_distance(e_t, np.degrees(yaw_error(yaw, ref_yaw, 1)), np.degrees(yaw_error(yaw, ref_yaw, symmetry)),
                          yaw_weight, plain_yaw_weight)


def label_distance(e_t: np.ndarray, e_yaw_deg: np.ndarray, e_yaw_sym_deg: np.ndarray, yaw_weight: float = 0.3,
                   plain_yaw_weight: float = 0.0) -> np.ndarray:
    """``pose_distance`` (N,) from known errors: translation e_t (N,) metres, plain and
    symmetry-aware yaw errors (N,) in degrees."""
    return (np.asarray(e_t, np.float64) + yaw_weight * np.radians(e_yaw_sym_deg)
            + plain_yaw_weight * np.radians(e_yaw_deg))

