"""The checks stage: every feasibility check of the geometric core on the candidates, as one
``Checks`` record. World z up, metres, radians."""
from __future__ import annotations

import numpy as np

from ..config import CheckConfig
from ..geometry.checks import SupportCheck, check_collision, check_free_space, check_frustum, check_support, check_walls
from ..geometry.collision import FurnitureGeometry
from ..geometry.scene import SceneGeometry
from .records import Candidates, Checks


def run_checks(geom: SceneGeometry, furn: FurnitureGeometry, cands: Candidates, config: CheckConfig,
               fallbacks: list) -> Checks:
    """Support, collision, free space, frustum and wall checks of the candidates. When their height
    was sampled under an unseen ceiling (``cands.free_z``) support cannot be verified: it passes
    with a zero gap and the fallback is recorded in ``fallbacks``."""
    t, yaw = cands.t, cands.yaw
    support = check_support(geom, furn, t, yaw, config)
    if cands.free_z:  # the ceiling was not seen: its height came from the projection fit, unverifiable
        support = SupportCheck(np.ones(len(t), bool), np.zeros(len(t)), support.support_z)
        fallbacks.append("support:ceiling_height_from_projection")
    return Checks(
        support=support,
        collision=check_collision(geom.grid, furn, t, yaw),
        free_space=check_free_space(geom.camera, geom.depth, geom.structure, furn, t, yaw, config),
        frustum=check_frustum(geom, furn, t, yaw, config),
        wall=check_walls(geom, furn, t, yaw, config),
    )
