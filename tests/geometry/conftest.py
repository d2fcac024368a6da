"""Geometry-specific analytic fixtures (built on the shared box room in bench/boxroom.py):
a box room rotated by a random yaw, observed with 2 cm depth noise and at least 30% of its floor
masked, and a simple axis-aligned camera for exact projection numbers."""
from __future__ import annotations

import numpy as np
import pytest

from gopi_geo.bench.boxroom import FLOOR, BoxRoom, look_at
from gopi_geo.geometry.collision import prepare_furniture
from gopi_geo.geometry.scene import analyze_scene
from gopi_geo.types import Camera, SceneObservation


def noisy_room_scene(seed: int, width: int = 320, height: int = 240, noise: float = 0.02):
    """(room, scene, floor_masked_fraction): a 6 x 5 x 2.7 m room at a random yaw in [-pi, pi) and
    random offset, floor at a random height, camera in one corner looking across; M is a rectangle
    on the lower-middle image chosen to hide >= 30% of the floor pixels; Gaussian depth noise."""
    rng = np.random.default_rng(seed)
    room = BoxRoom(size=(6.0, 5.0, 2.7), yaw=float(rng.uniform(-np.pi, np.pi)),
                   offset=tuple(rng.uniform(-3, 3, 2)), floor_z=float(rng.uniform(-1, 1)))
    w = room.world_from_room
    cam = look_at(w.transform([-2.4, -1.9, 1.4]), w.transform([1.5, 1.2, 0.4]), width, height, 90.0)
    depth, label, rgb = room.render(cam)
    floor = label == FLOOR
    mask = np.zeros(depth.shape, bool)
    mask[int(0.62 * height):, int(0.3 * width):int(0.7 * width)] = True
    frac = float((mask & floor).sum() / floor.sum())
    noisy = depth + rng.normal(0.0, noise, depth.shape).astype(np.float32)
    return room, SceneObservation(rgb, np.maximum(noisy, 0.0), mask, cam), frac


@pytest.fixture(scope="session", params=[11, 12, 13])
def noisy_room(request):
    return noisy_room_scene(request.param)


@pytest.fixture(scope="session")
def axis_camera() -> Camera:
    """100 x 100 camera at the world origin with camera axes = world axes (x right, y down, z forward),
    f = 100, principal point (50, 50): world (x, y, z) projects to (50 + 100 x / z, 50 + 100 y / z)."""
    K = np.array([[100.0, 0, 50.0], [0, 100.0, 50.0], [0, 0, 1]])
    return Camera(K, np.eye(4), 100, 100)


@pytest.fixture(scope="module")
def geom(scene):
    """The shared box room scene, analysed with the default configuration."""
    return analyze_scene(scene)


@pytest.fixture(scope="module")
def cube(cube_prior):
    """The 0.5 m cube's collision data."""
    return prepare_furniture(cube_prior)
