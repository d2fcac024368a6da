"""Candidate features for the learned scorer, extracted in batch from a placer ``CandidateSet``.

Descriptors (N, D): the placer's geometric descriptors (projection fit and overflow, frustum
coverage, wall distances behind / in front / to the sides, room-axis alignment, free space ahead,
collision and free-space measures, distance to the camera), the object's size and height above the
floor, and a category one-hot. Local context (N, K, 4): the K scene points nearest to the
candidate in xy within ``radius`` metres, in the candidate's frame (x forward, y left, z up from the
floor), scaled by 1 / radius, with a 4th channel 1 for real points and 0 for padding. With
``wide_k`` > 0 a coarser, wider view of the room is appended: (N, K + wide_k, 5), whose extra rows
are ``wide_k`` points spread evenly by distance rank over the ``wide_pool`` nearest of a
``wide_voxel`` grid within ``wide_radius`` (so they reach walls and furniture metres away),
scaled by 1 / wide_radius, and whose 5th channel is 1 on those rows.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from gopi_geo.categories import CATEGORIES
from gopi_geo.errors import GopiInputError
from gopi_geo.transforms import rotate_xy

# the placer's descriptor names, grouped for the ablation study
DESCRIPTOR_GROUPS = {
    "fit": ("fit_iou", "mask_fit", "overflow", "coverage", "inside_frustum", "edge_left", "edge_top", "edge_right", "edge_bottom"),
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
DESCRIPTORS_V1 = ("fit_iou", "overflow", "coverage", "inside_frustum", "edge_left", "edge_top", "edge_right",
                  "edge_bottom", "wall_back", "wall_front", "wall_left", "wall_right", "wall_pen", "axis_align",
                  "faces_camera", "ahead_free", "ahead_blocked", "ahead_unknown", "under_occupied", "hidden",
                  "behind_structure", "collision", "collides", "n_failed", "cam_dist", "support_gap")  # frozen: 26


WIDE_FIELDS = ("wide_k", "wide_radius", "wide_voxel", "wide_pool")


@dataclass(frozen=True)
class FeatureConfig:
    """radius (metres) and k (points) of the local context; context_voxel: scene point grid (metres)
    used for the context; drop: descriptor groups to zero out (for ablations), "category", "size",
    "context" (all context points), "wide_context" (its wide rows) are accepted too; descriptors:
    the placer descriptors used as columns, in order (a ranker keeps the list it was trained with);
    wide_k (points, 0 = none), wide_radius (metres), wide_voxel (metres), wide_pool (points): the
    wide room context (module docstring)."""

    radius: float = 1.5
    k: int = 64
    context_voxel: float = 0.08
    drop: tuple = ()
    descriptors: tuple = DESCRIPTORS
    wide_k: int = 0
    wide_radius: float = 4.0
    wide_voxel: float = 0.25
    wide_pool: int = 512

    @property
    def local(self) -> tuple:
        """(k, radius, context_voxel): the local context's settings."""
        return self.k, self.radius, self.context_voxel

    @property
    def wide(self) -> tuple:
        """(wide_k, wide_radius, wide_voxel, wide_pool): the wide context's settings."""
        return tuple(getattr(self, name) for name in WIDE_FIELDS)

    def to_json(self) -> dict:
        """The configuration as a JSON-ready dict (``from_json`` reads it back)."""
        from dataclasses import asdict

        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @classmethod
    def from_json(cls, d: dict) -> "FeatureConfig":
        """A configuration from ``to_json``'s dict; missing fields take their defaults, except the
        descriptor list, which rankers saved before it was stored lack: those read DESCRIPTORS_V1."""
        from dataclasses import fields

        kw = {f.name: d[f.name] for f in fields(cls) if f.name in d}
        kw["drop"] = tuple(kw.get("drop", ()))
        kw["descriptors"] = tuple(kw.get("descriptors", DESCRIPTORS_V1))
        return cls(**kw)

    @property
    def channels(self) -> int:
        """Channels C of the context points: 4, or 5 with the wide context."""
        return 5 if self.wide_k else 4

    @property
    def n_points(self) -> int:
        """Rows K (+ wide_k) of the context points."""
        return self.k + self.wide_k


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


def _points_in_frame(cs, P: np.ndarray, k: int, radius: float, pool: int = 0) -> np.ndarray:
    """(N, k, 4): the k scene points P (M, 3) nearest in xy to each candidate within ``radius`` (pool >
    k: k points spread evenly, by distance rank, over the ``pool`` nearest), in the candidate's frame
    scaled by 1 / radius, 4th channel 1 for real points; zeros where there are none."""
    from scipy.spatial import cKDTree

    n = len(cs.t)
    out = np.zeros((n, k, 4), np.float32)
    if len(P) == 0 or k == 0:
        return out
    tree = cKDTree(P[:, :2])
    d, idx = tree.query(cs.t[:, :2], k=min(max(k, pool), len(P)), distance_upper_bound=radius)
    d, idx = d.reshape(n, -1), idx.reshape(n, -1)
    if pool > k:  # the query sorts by distance: rank j * count / k for j < k reaches the farthest in range
        count = np.isfinite(d).sum(1, keepdims=True)
        rank = (np.arange(k)[None, :] * count) // k
        d, idx = np.take_along_axis(d, rank, 1), np.take_along_axis(idx, rank, 1)
        d[count[:, 0] == 0] = np.inf
    ok = np.isfinite(d)
    Q = P[np.where(ok, idx, 0)]  # (N, k', 3)
    rel = Q - cs.t[:, None, :]
    c, s = np.cos(cs.yaw)[:, None], np.sin(cs.yaw)[:, None]
    floor = cs.geom.support.floor_z(cs.t[:, :2])[:, None]
    m = rel.shape[1]
    x, y = rotate_xy(rel[..., 0], rel[..., 1], c, -s)  # world offsets into the candidate's frame
    out[:, :m, 0] = x / radius
    out[:, :m, 1] = y / radius
    out[:, :m, 2] = (Q[..., 2] - floor) / radius
    out[:, :m, 3] = 1.0
    out[:, :m][~ok] = 0.0
    return out


def local_context(cs, config: FeatureConfig = FeatureConfig()) -> np.ndarray:
    """(N, K, 4) float32 local scene points around each candidate, in the candidate's frame; (N, K +
    wide_k, 5) with the wide room context appended (module docstring)."""
    from gopi_geo.voxel import voxel_downsample

    n = len(cs.t)
    out = np.zeros((n, config.n_points, config.channels), np.float32)
    if "context" in config.drop:
        return out
    out[:, :config.k, :4] = _points_in_frame(cs, voxel_downsample(cs.geom.points, config.context_voxel)[0],
                                             config.k, config.radius)
    if config.wide_k and "wide_context" not in config.drop:
        wide = _points_in_frame(cs, voxel_downsample(cs.geom.points, config.wide_voxel)[0], config.wide_k,
                                config.wide_radius, config.wide_pool)
        out[:, config.k:, :4] = wide
        out[:, config.k:, 4] = wide[..., 3]
    return out


def context_view(P: np.ndarray, have: FeatureConfig, want: FeatureConfig) -> np.ndarray:
    """The context points (N, want.n_points, want.channels) of ``want`` out of P (N, K, C) collected
    with ``have``: a ranker without the wide context reads a wide collection's local rows. A
    GopiInputError when ``have`` does not hold ``want``'s context."""
    same_wide = not want.wide_k or have.wide == want.wide
    if not (have.local == want.local and same_wide) or P.shape[1:] != (have.n_points, have.channels):
        raise GopiInputError("features", f"context points {P.shape[1:]} collected with {have} do not hold {want}'s")
    return P[:, :want.n_points, :want.channels]


def common_config(configs) -> FeatureConfig:
    """The one configuration whose collection serves every FeatureConfig of ``configs``: all the
    descriptors, and the wide context when one of them has it. A GopiInputError when they differ in
    their local context or dropped groups, or have two different wide contexts."""
    from dataclasses import replace

    configs = list(configs)
    if not configs:
        raise GopiInputError("features", "no feature configuration given")
    wide = {f.wide for f in configs if f.wide_k}
    if len({(f.local, f.drop) for f in configs}) > 1 or len(wide) > 1:
        raise GopiInputError("features", "the rankers differ in their context or dropped groups")
    return replace(configs[0], descriptors=DESCRIPTORS, **(dict(zip(WIDE_FIELDS, wide.pop())) if wide else {}))


def feature_view(X: np.ndarray, P: np.ndarray, have: FeatureConfig, want: FeatureConfig) -> tuple:
    """(X (N, D'), P (N, K', C')) of ``want`` out of descriptors X (N, D) and context points P
    (N, K, C) collected with ``have`` (``common_config``): the descriptor columns ``want`` reads, in
    its order, and its context rows (``context_view``)."""
    cols, missing = _columns(have, want)
    if missing or X.shape[1] != len(feature_names(have)):
        raise GopiInputError("features", f"descriptors {X.shape[1:]} collected with {have} lack {list(missing) or want}")
    return X[:, cols], context_view(P, have, want)


@lru_cache(maxsize=64)
def _columns(have: FeatureConfig, want: FeatureConfig) -> tuple:
    """(indices of ``want``'s descriptor columns among ``have``'s, the names ``have`` lacks): once per
    pair, since an ensemble asks for every member on every case."""
    names = feature_names(have)
    missing = tuple(c for c in feature_names(want) if c not in names)
    if missing:
        return None, missing
    cols = np.array([names.index(c) for c in feature_names(want)], np.int64)
    cols.flags.writeable = False  # shared by every caller of the cache
    return cols, missing


def candidate_features(cs, config: FeatureConfig = FeatureConfig()) -> tuple[np.ndarray, np.ndarray]:
    """(descriptors (N, D), context points (N, K, 4), or (N, K + wide_k, 5) with the wide context)
    of a CandidateSet."""
    return descriptor_matrix(cs, config), local_context(cs, config)


def label_distance(e_t: np.ndarray, e_yaw_deg: np.ndarray, e_yaw_sym_deg: np.ndarray, yaw_weight: float = 0.3,
                   plain_yaw_weight: float = 0.0) -> np.ndarray:
    """Training label (N,) from known errors: translation e_t (N,) metres + yaw_weight * symmetry-aware
    yaw error + plain_yaw_weight * plain yaw error (radians; given as (N,) degrees). A small
    ``plain_yaw_weight`` breaks the tie between a symmetric object's equivalent yaws in favour of
    the reference's own."""
    return (np.asarray(e_t, np.float64) + yaw_weight * np.radians(e_yaw_sym_deg)
            + plain_yaw_weight * np.radians(e_yaw_deg))

