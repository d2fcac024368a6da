"""The typed records the placer's stages hand each other (dataclasses of arrays; names defined once).

candidates -> ``Candidates`` -> checks -> ``Checks`` -> descriptors -> ``Descriptors`` ->
ranking (over a ``CandidateSet``, all three plus the analysed scene and furniture) -> report.
N is the number of candidates; world z up, metres, radians.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ..geometry.checks import CollisionCheck, FreeSpaceCheck, FrustumCheck, SupportCheck, WallCheck
from ..geometry.collision import FurnitureGeometry
from ..geometry.scene import SceneGeometry
from ..types import FurniturePrior


@dataclass(frozen=True)
class Candidates:
    """Candidate poses: t (N, 3) object origin, yaw (N,), fit_iou (N,) IoU of the visible projection's
    rectangle with the one a careful user would draw inside M; mask_fit (N,) in (0, 1]: how typical
    M's margins around it are (``fit.mask_log_likelihood`` per side, relative to the case's best;
    = fit_iou under mask="iou"); n_generated: poses scored before the checked subset was picked;
    free_z: the ceiling was not seen, so heights were sampled, not supported."""

    t: np.ndarray
    yaw: np.ndarray
    fit_iou: np.ndarray
    n_generated: int
    free_z: bool = False
    mask_fit: np.ndarray | None = None

    def __post_init__(self):
        if self.mask_fit is None:
            object.__setattr__(self, "mask_fit", self.fit_iou)

    def __len__(self) -> int:
        return len(self.t)


@dataclass(frozen=True)
class Checks:
    """The feasibility checks of N candidates, one result per check (each with ``passed`` (N,))."""

    support: SupportCheck
    collision: CollisionCheck
    free_space: FreeSpaceCheck
    frustum: FrustumCheck
    wall: WallCheck

    @classmethod
    def names(cls) -> tuple:
        """The check names, in report order."""
        return tuple(f.name for f in fields(cls))

    @property
    def passed(self) -> np.ndarray:
        """(N,) bool: every check passes."""
        return np.logical_and.reduce([getattr(self, n).passed for n in self.names()])

    @property
    def n_failed(self) -> np.ndarray:
        """(N,) float: how many checks fail (0 = feasible)."""
        return sum((~getattr(self, n).passed) * 1.0 for n in self.names())

    def to_json(self, i: int) -> dict:
        """The checks of candidate ``i`` as placement.json writes them: {name: {"pass": bool, measures}}."""
        fr = self.frustum
        return {
            "support": {"pass": bool(self.support.passed[i]), "gap_m": float(self.support.value[i]),
                        "support_z": float(self.support.support_z[i])},
            "collision": {"pass": bool(self.collision.passed[i]), "occupied_share": float(self.collision.value[i])},
            "free_space": {"pass": bool(self.free_space.passed[i]), "hidden_share": float(self.free_space.hidden[i]),
                           "behind_structure_share": float(self.free_space.behind_structure[i])},
            "frustum": {"pass": bool(fr.passed[i]), "overflow_ratio": float(fr.value[i]),
                        "mask_coverage": float(fr.coverage[i]), "visible_rect": [int(x) for x in fr.rect[i]]},
            "wall": {"pass": bool(self.wall.passed[i]), "penetration_p95_m": float(self.wall.value[i])},
        }


@dataclass(frozen=True)
class Descriptors:
    """What the ranking sees of each candidate, (N,) each (``placer.descriptors`` computes them).

    Projection fit: fit_iou, mask_fit (see Candidates), overflow (r), coverage of M, inside_frustum (share of points inside the
    lateral frustum), edge_* (signed offsets of the visible rectangle's sides from M's, / M's side).
    Walls: wall_back / _front / _left / _right free distance (m) from each face to the nearest wall,
    wall_pen (m, p95 penetration). Axes: axis_align cos(4 (yaw - room yaw)), faces_camera cos.
    Free space: ahead_free / ahead_blocked / ahead_unknown shares of the BEV along the front,
    under_occupied, hidden, behind_structure, collision (share of points in occupied voxels),
    collides, n_failed (failed checks). Layout: cam_dist (m), support_gap (m), furniture_ahead /
    _behind shares, faces_nearest_furniture cos.
    """

    fit_iou: np.ndarray
    mask_fit: np.ndarray
    overflow: np.ndarray
    coverage: np.ndarray
    inside_frustum: np.ndarray
    edge_left: np.ndarray
    edge_top: np.ndarray
    edge_right: np.ndarray
    edge_bottom: np.ndarray
    wall_back: np.ndarray
    wall_front: np.ndarray
    wall_left: np.ndarray
    wall_right: np.ndarray
    wall_pen: np.ndarray
    axis_align: np.ndarray
    faces_camera: np.ndarray
    ahead_free: np.ndarray
    ahead_blocked: np.ndarray
    ahead_unknown: np.ndarray
    under_occupied: np.ndarray
    hidden: np.ndarray
    behind_structure: np.ndarray
    collision: np.ndarray
    collides: np.ndarray
    n_failed: np.ndarray
    cam_dist: np.ndarray
    support_gap: np.ndarray
    furniture_ahead: np.ndarray
    furniture_behind: np.ndarray
    faces_nearest_furniture: np.ndarray

    @classmethod
    def names(cls) -> tuple:
        """Every descriptor name, in field order."""
        return tuple(f.name for f in fields(cls))

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self.names():
            raise KeyError(name)
        return getattr(self, name)

    def __contains__(self, name) -> bool:
        return name in self.names()


@dataclass(frozen=True, eq=False)
class CandidateSet:
    """Everything the ranking sees about one case's checked candidates: the candidates, their checks
    and descriptors, the analysed scene and furniture, the prior, and the fallbacks used so far."""

    candidates: Candidates
    checks: Checks
    desc: Descriptors
    geom: SceneGeometry
    furn: FurnitureGeometry
    prior: FurniturePrior
    fallbacks: tuple = ()

    @property
    def t(self) -> np.ndarray:
        """(N, 3) candidate translations."""
        return self.candidates.t

    @property
    def yaw(self) -> np.ndarray:
        """(N,) candidate yaws."""
        return self.candidates.yaw

    @property
    def n_failed(self) -> np.ndarray:
        """(N,) failed checks per candidate."""
        return self.desc.n_failed

    def world_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """The candidates' t (N, 3), yaw (N,) in the caller's world: the scene analysis may have
        levelled the reported gravity (``geom.level``), and everything here is in its levelled world."""
        if not self.geom.level_deg:
            return self.t, self.yaw
        from ..geometry.level import unlevel_poses

        return unlevel_poses(self.t, self.yaw, self.geom.level, self.geom.camera.center)

    @property
    def feasible(self) -> np.ndarray:
        """(N,) bool: every check passes."""
        return self.desc.n_failed == 0
