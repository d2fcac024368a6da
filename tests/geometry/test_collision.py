import fcl
import numpy as np
import pytest

from gopi_geo import furniture
from gopi_geo.bench.boxroom import box_mesh
from gopi_geo.errors import GopiInputError
from gopi_geo.geometry.collision import check_collision, check_free_space, check_poses, occupancy_grid, prepare_furniture
from gopi_geo.transforms import pose_points
from gopi_geo.types import Pose

CAB = Pose([2.0, 1.5, 0.0], 0.2)  # the shared fixture's cabinet (room frame), size 0.6 x 0.8 x 0.9


def _world(box_room, poses_room):
    ws = [box_room.to_world(p) for p in poses_room]
    return np.array([w.t for w in ws]), np.array([w.yaw for w in ws])


def test_cube_collides_touches_or_is_free(geom, cube, box_room):
    poses = [
        CAB.compose(Pose([-0.40, 0.0, 0.0], 0.0)),   # 0.15 m into the cabinet's -x face
        CAB.compose(Pose([-0.50, 0.0, 0.0], 0.0)),   # 0.05 m in: deeper than contact_tol (0.03)
        CAB.compose(Pose([-0.55, 0.0, 0.0], 0.0)),   # face to face: touching
        CAB.compose(Pose([-0.70, 0.0, 0.0], 0.0)),   # 0.15 m gap
        Pose([0.0, -1.0, 0.0], 0.0),                  # open floor, standing on it
        Pose([2.75, -1.0, 0.0], 0.0),                 # against the +x wall (x = 3): touching
    ]
    t, yaw = _world(box_room, poses)
    res = check_collision(geom.grid, cube, t, yaw)
    assert res.collides.tolist() == [True, True, False, False, False, False]
    assert res.passed.tolist() == [False, False, True, True, True, True]
    assert res.value[0] > 0 and res.value[3] == 0.0
    fs = check_free_space(geom.camera, geom.depth, geom.structure, cube, t, yaw)
    assert fs.passed[2:].all()


def test_behind_a_wall_or_inside_a_seen_cabinet_fails(geom, cube, box_room):
    small = prepare_furniture(furniture.from_mesh(box_mesh((0.3, 0.3, 0.3)), "box", "floor", voxel_size=0.02))
    t, yaw = _world(box_room, [CAB])                      # wholly inside the cabinet
    assert check_collision(geom.grid, small, t, yaw).passed[0]  # no surface contact ...
    fs = check_free_space(geom.camera, geom.depth, geom.structure, small, t, yaw)
    assert not fs.passed[0] and fs.hidden[0] > 0.9      # ... but it is behind the seen cabinet front
    t, yaw = _world(box_room, [Pose([3.5, -1.0, 0.0], 0.0)])  # 0.25 m behind the +x wall
    fs = check_free_space(geom.camera, geom.depth, geom.structure, cube, t, yaw)
    assert not fs.passed[0] and fs.behind_structure[0] > 0.5


def test_prefilter_never_contradicts_fcl(geom, cube, box_room):
    rng = np.random.default_rng(5)
    n = 300
    loc = CAB.t[:2] + rng.uniform(-1.0, 1.0, (n, 2))
    poses = [Pose([x, y, 0.0], a) for (x, y), a in zip(loc, rng.uniform(-np.pi, np.pi, n))]
    t, yaw = _world(box_room, poses)
    res = check_collision(geom.grid, cube, t, yaw)
    req = fcl.CollisionRequest()
    fcl_all = np.zeros(n, bool)
    for i in range(n):
        R = np.array([[np.cos(yaw[i]), -np.sin(yaw[i]), 0], [np.sin(yaw[i]), np.cos(yaw[i]), 0], [0, 0, 1]])
        cube.fcl_object.setTransform(fcl.Transform(R, t[i]))
        fcl_all[i] = fcl.collide(cube.fcl_object, geom.grid.fcl_object, req, fcl.CollisionResult()) > 0
    assert res.collides.sum() > 20 and (~res.collides).sum() > 20
    assert fcl_all[res.prefilter].all()          # a grid hit is always an FCL hit
    np.testing.assert_array_equal(res.collides, fcl_all | res.prefilter)
    assert res.n_fcl < n                          # the AABB / grid prefilters spared FCL some poses


def test_occupancy_grid_cells_and_pose_points():
    g = occupancy_grid(np.array([[0.01, 0.01, 0.01], [0.32, 0.0, 0.0]]), res=0.1)
    assert g.n_occupied == 2 and g.occ.shape == (4, 1, 1)
    q = np.array([[0.05, 0.05, 0.05], [0.15, 0.0, 0.0], [0.399, 0.01, 0.01], [0.4, 0.0, 0.0], [-0.01, 0, 0]])
    assert g.lookup(q).tolist() == [True, False, True, False, False]
    assert g.count_in_boxes(np.array([[0.11, 0, 0]]), np.array([[0.19, 0.05, 0.05]]))[0] >= 0
    assert g.count_in_boxes(np.array([[1.0, 1.0, 1.0]]), np.array([[2.0, 2.0, 2.0]]))[0] == 0
    P = np.array([[1.0, 0.0, 0.0]])
    W = pose_points(P, np.array([[0.0, 0.0, 1.0], [1.0, 2.0, 0.0]]), np.array([np.pi / 2, np.pi]))
    np.testing.assert_allclose(W, [[[0.0, 1.0, 1.0]], [[0.0, 2.0, 0.0]]], atol=1e-12)
    with pytest.raises(GopiInputError):
        check_poses(np.zeros((3, 2)), np.zeros(3))
    with pytest.raises(GopiInputError):
        check_poses(np.zeros((3, 3)), np.zeros(2))
