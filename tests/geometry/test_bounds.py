"""Resource bounds by design (issue 19): the occupancy grid is sparse beyond a bounded box, the scene
keeps only points of the working volume, depth beyond the maximum indoor range is no reading."""
import dataclasses

import numpy as np
import pytest

from gopi_geo.config import MAX_DEPTH_M, SceneConfig
from gopi_geo.errors import GopiInputError
from gopi_geo.geometry.collision import check_collision, occupancy_grid
from gopi_geo.geometry.scene import analyze_scene
from gopi_geo.types import Camera, SceneObservation


def test_sparse_grid_answers_exactly_like_the_dense_one(geom, cube):
    rng = np.random.default_rng(3)
    P = rng.uniform([0, 0, 0], [2.0, 1.5, 1.0], (3000, 3))
    dense = occupancy_grid(P, 0.03, build_fcl=False)
    sparse = occupancy_grid(P, 0.03, build_fcl=False, max_dense_cells=1000)
    assert not dense.sparse and sparse.sparse and sparse.occ is None
    assert sparse.n_occupied == dense.n_occupied == len(np.unique(np.floor(P / 0.03), axis=0))
    assert sparse.shape == dense.shape == dense.occ.shape and sparse.sat_factor == 16  # 5 x 4 x 3 coarse cells <= 1000 // 8
    q = rng.uniform(-0.2, 2.2, (20000, 3))
    np.testing.assert_array_equal(sparse.lookup(q), dense.lookup(q))
    assert sparse.lookup(P).all()
    lo = rng.uniform(-0.5, 2.0, (500, 3))
    hi = lo + rng.uniform(0.0, 0.2, (500, 3))
    d, s = dense.count_in_boxes(lo, hi), sparse.count_in_boxes(lo, hi)
    assert np.all((d > 0) <= (s > 0))  # conservative: a box the dense table finds occupied the sparse one does too
    # the scene's real grid: the same collision answers dense and sparse
    g = geom.grid
    pts = np.stack(np.nonzero(g.occ), 1) + g.origin
    sp = occupancy_grid((pts + 0.5) * g.res, g.res, max_dense_cells=10)
    t = np.c_[rng.uniform(-1, 3, (200, 2)), np.zeros(200)] @ np.eye(3)
    t[:, 2] = geom.support.floor_z(t[:, :2])
    yaw = rng.uniform(-np.pi, np.pi, 200)
    a, b = check_collision(g, cube, t, yaw), check_collision(sp, cube, t, yaw)
    np.testing.assert_array_equal(a.collides, b.collides)
    np.testing.assert_array_equal(a.value, b.value)


def test_a_kilometre_wide_obstacle_cloud_stays_small():
    P = np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.5], [900.0, 900.0, 900.0]])
    g = occupancy_grid(P, 0.03, build_fcl=False)  # dense: 2.7e13 voxels = 27 TB of bool
    assert g.sparse and g.n_occupied == 3 and g.shape == (30001, 30001, 30001)
    assert g.sat.size <= ((1 << 25) // 8 + 1) * 1.2 and g.sat_factor == 256
    assert g.lookup(np.array([[0.01, 0.01, 0.01], [900.01, 900.01, 900.01], [450.0, 450.0, 450.0]])).tolist() == [
        True, True, False]
    assert g.count_in_boxes(np.array([[400.0, 400.0, 400.0]]), np.array([[401.0, 401.0, 401.0]])).tolist() == [0]


def test_depth_beyond_the_maximum_indoor_range_is_no_reading(scene):
    d = np.array(scene.depth)
    d[0, :10] = MAX_DEPTH_M + 0.01
    d[1, :10] = MAX_DEPTH_M
    s = SceneObservation(scene.rgb, d, scene.mask, scene.camera)
    assert s.depth[0, :10].tolist() == [0.0] * 10 and s.depth[1, :10].tolist() == [MAX_DEPTH_M] * 10
    assert d[0, 0] == np.float32(MAX_DEPTH_M + 0.01)  # the caller's array is untouched
    with pytest.raises(GopiInputError, match=r"^depth: median depth 65.54 m is beyond the 15 m indoor range"):
        SceneObservation(scene.rgb, np.full(d.shape, 65.535, np.float32), scene.mask, scene.camera)
    d = np.zeros(d.shape, np.float32)
    d[scene.mask] = 2.0  # the only readings are inside M
    d[0, :3] = 20.0
    with pytest.raises(GopiInputError, match="^depth: no valid depth outside the mask$"):
        SceneObservation(scene.rgb, d, scene.mask, scene.camera)


def test_points_outside_the_working_volume_are_dropped(scene):
    base = analyze_scene(scene)
    cfg = SceneConfig(working_half_size=3.0)
    g = analyze_scene(scene, cfg)
    c = g.camera.center
    assert np.abs(g.points - c).max() <= 3.0 and np.abs(base.points - c).max() > 3.0
    note = [f for f in g.fallbacks if f.startswith("working_volume:")]
    assert len(note) == 1 and note[0].endswith("beyond 3 m") and not any(
        f.startswith("working_volume:") for f in base.fallbacks)
    K = np.array(scene.camera.K)
    K[1, 1] = 1e-9  # every point 1e9 m off: nothing is left in the working volume
    cam = Camera(K, scene.camera.T_world_from_camera, scene.camera.width, scene.camera.height)
    bad = SceneObservation(scene.rgb, scene.depth, scene.mask, cam)
    with pytest.raises(GopiInputError, match="no valid depth within 30 m of the camera"):
        analyze_scene(bad)
    assert dataclasses.replace(cfg).working_half_size == 3.0 and SceneConfig().working_half_size == 2 * MAX_DEPTH_M
