"""Shared analytic fixtures: a rotated, offset box room with one box obstacle, a known camera, a
masked scene rendered from it, and a cube furniture prior."""
from __future__ import annotations

import numpy as np
import pytest

from gopi_geo import furniture
from gopi_geo.bench.boxroom import Box, BoxRoom, box_mesh, look_at
from gopi_geo.types import Camera, FurnitureView, Pose, SceneObservation

ROOM_YAW = 0.3
ROOM_OFFSET = (1.2, -0.7)
FLOOR_Z = 0.35


@pytest.fixture(scope="session")
def box_room() -> BoxRoom:
    """6 x 5 x 2.7 m room, yaw 0.3 rad, offset (1.2, -0.7), floor at z = 0.35, a 0.6 x 0.8 x 0.9 m
    cabinet at room-frame (2.0, 1.5) with yaw 0.2."""
    return BoxRoom(size=(6.0, 5.0, 2.7), yaw=ROOM_YAW, offset=ROOM_OFFSET, floor_z=FLOOR_Z,
                   boxes=(Box(Pose([2.0, 1.5, 0.0], 0.2), (0.6, 0.8, 0.9)),))


@pytest.fixture(scope="session")
def camera(box_room) -> Camera:
    """160 x 120 camera, 90 deg horizontal FOV, at room-frame (-2, -1.5, 1.5) looking at (1.5, 1, 0.5)."""
    w = box_room.world_from_room
    return look_at(w.transform([-2.0, -1.5, 1.5]), w.transform([1.5, 1.0, 0.5]), 160, 120, 90.0)


@pytest.fixture(scope="session")
def mask_rect() -> tuple:
    """The insertion rectangle (u0, v0, u1, v1), inclusive."""
    return (60, 70, 99, 109)


@pytest.fixture(scope="session")
def scene(box_room, camera, mask_rect) -> SceneObservation:
    """The box room rendered from ``camera`` with ``mask_rect`` as M (depth inside M invalidated)."""
    depth, _, rgb = box_room.render(camera)
    mask = np.zeros(depth.shape, bool)
    u0, v0, u1, v1 = mask_rect
    mask[v0:v1 + 1, u0:u1 + 1] = True
    return SceneObservation(rgb, depth, mask, camera, name="box_room")


@pytest.fixture(scope="session")
def cube_mesh():
    """A 0.5 m cube mesh in the object frame (origin at its bottom centre)."""
    return box_mesh((0.5, 0.5, 0.5))


@pytest.fixture(scope="session")
def cube_prior(cube_mesh):
    """FurniturePrior of the 0.5 m cube (a 'cabinet' standing on the floor), points sampled from the mesh."""
    return furniture.from_mesh(cube_mesh, "cabinet", "floor", voxel_size=0.02)


def render_object_views(mesh_size=(0.5, 0.5, 0.5), n_views=3, size=64):
    """Analytic views of a box object: cameras 2 m from the object centre at 0, 120, 240 deg, 25 deg up."""
    obj = BoxRoom(size=(50.0, 50.0, 50.0), boxes=(Box(Pose([0, 0, 0], 0.0), mesh_size),))
    views = []
    for k in range(n_views):
        a = 2 * np.pi * k / n_views
        c = np.array([0, 0, mesh_size[2] / 2])
        eye = c + 2.0 * np.array([np.cos(a) * np.cos(0.44), np.sin(a) * np.cos(0.44), np.sin(0.44)])
        cam = look_at(eye, c, size, size, 50.0)
        depth, label, rgb = obj.render(cam)
        m = label >= 10
        views.append(FurnitureView(rgb, np.where(m, depth, 0.0), m, cam))
    return views


@pytest.fixture(scope="session")
def box_views():
    """Three analytic RGB-D views of a 0.5 m cube, object frame = its bottom centre."""
    return render_object_views()
