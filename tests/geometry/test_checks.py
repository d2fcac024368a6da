import numpy as np
import pytest

from gopi_geo import furniture
from gopi_geo.bench.boxroom import box_mesh
from gopi_geo.config import SceneConfig
from gopi_geo.geometry.checks import check_frustum, check_support, check_walls
from gopi_geo.geometry.collision import prepare_furniture
from gopi_geo.geometry.scene import analyze_scene
from gopi_geo.types import Pose


def test_support_floor_and_ceiling(geom, cube, box_room):
    t = np.array([[1.0, 0.0, box_room.floor_z], [1.0, 0.0, box_room.floor_z + 0.1], [2.0, -1.0, box_room.floor_z - 0.02]])
    r = check_support(geom, cube, t, np.zeros(3))
    np.testing.assert_allclose(r.value, [0.0, 0.1, -0.02], atol=1e-5)
    assert r.passed.tolist() == [True, False, True]
    lamp = prepare_furniture(furniture.from_mesh(box_mesh((0.4, 0.4, 0.3)), "lamp", "ceiling", voxel_size=0.02))
    t = np.array([[1.0, 0.0, box_room.ceiling_z - 0.3], [1.0, 0.0, box_room.ceiling_z - 0.5]])
    r = check_support(geom, lamp, t, np.zeros(2))
    np.testing.assert_allclose(r.value, [0.0, 0.2], atol=1e-5)
    assert r.passed.tolist() == [True, False]


def test_wall_check_penetration(geom, cube, box_room):
    poses = [box_room.to_world(Pose(p, 0.0)) for p in ([2.75, -1.0, 0.0], [3.4, -1.0, 0.0], [0.0, -1.0, 0.0])]
    t, yaw = np.array([p.t for p in poses]), np.array([p.yaw for p in poses])
    r = check_walls(geom, cube, t, yaw)
    # shrunk footprint (0.44 m) in a 7 x 7 grid: at x = 3.4 its columns lie 0.18 .. 0.62 m behind the wall
    want = np.percentile(np.repeat(np.linspace(0.18, 0.62, 7), 7), 95)
    assert r.value[0] == 0.0 and r.value[2] == 0.0
    assert r.value[1] == pytest.approx(want, abs=1e-3) and r.max_depth[1] == pytest.approx(0.62, abs=1e-3)
    assert r.passed.tolist() == [True, False, True]


def test_frustum_check_inside_and_outside_m(geom, scene, box_room):
    small = prepare_furniture(furniture.from_mesh(box_mesh((0.25, 0.25, 0.25)), "box", "floor", voxel_size=0.02))
    u0, v0, u1, v1 = scene.mask_rect
    uv = np.array([(u0 + u1) / 2, (v0 + v1) / 2 + 8])
    # the floor point seen through M's centre (depth along the pixel's ray down to the floor plane)
    ray = scene.camera.rays(uv)
    c = scene.camera.center
    p = c + ray * (box_room.floor_z - c[2]) / ray[2]
    far = box_room.to_world(Pose([-1.5, 2.0, 0.0], 0.0)).t
    r = check_frustum(geom, small, np.stack([p, far]), np.zeros(2))
    assert r.value[0] == 0.0 and r.passed[0]   # its whole visible rectangle lies in M
    ru0, rv0, ru1, rv1 = r.rect[0]
    assert u0 <= ru0 <= ru1 <= u1 and v0 <= rv0 <= rv1 <= v1
    assert 0.05 < r.coverage[0] < 1.0 and r.inside[0] == 1.0
    assert not r.passed[1] and r.value[1] > 0.9 and r.inside[1] == 0.0


def test_scene_analysis_is_deterministic(geom, scene):
    g2 = analyze_scene(scene, SceneConfig(), seed=0)
    np.testing.assert_array_equal(g2.points, geom.points)
    np.testing.assert_array_equal(g2.support.floor, geom.support.floor)
    assert g2.room_yaw == geom.room_yaw and g2.grid.n_occupied == geom.grid.n_occupied


def test_frustum_overflow_limit_r_at_most_0_1(geom, scene, box_room):
    # a 0.25 m box on the floor seen just right of M's right edge (u1 = 99): its visible rectangle,
    # 14 columns wide, sticks out by 1 column (r = 1/14, passes) or by 5 (r = 5/14, fails)
    small = prepare_furniture(furniture.from_mesh(box_mesh((0.25, 0.25, 0.25)), "box", "floor", voxel_size=0.02))
    u0, v0, u1, v1 = scene.mask_rect
    c = scene.camera.center
    rays = scene.camera.rays(np.array([[u1 - 6.0, (v0 + v1) / 2 + 8], [u1 - 2.0, (v0 + v1) / 2 + 8]]))
    t = c + rays * ((box_room.floor_z - c[2]) / rays[:, 2])[:, None]
    r = check_frustum(geom, small, t, np.zeros(2))
    assert r.rect[:, 2].tolist() == [u1 + 1, u1 + 5] and (r.rect[:, 2] - r.rect[:, 0] + 1).tolist() == [14, 14]
    np.testing.assert_allclose(r.value, [1 / 14, 5 / 14])
    assert r.passed.tolist() == [True, False]
