"""The placer on analytic box rooms: floor support, inside M, not through a wall, back to the wall."""
import numpy as np
import pytest

from gopi_geo import furniture
from gopi_geo.bench.boxroom import Box, BoxRoom, box_mesh, look_at
from gopi_geo.errors import GopiInputError
from gopi_geo.placer import Placer
from gopi_geo.types import Pose, SceneObservation, wrap_angle

SIZE = (0.5, 1.0, 0.8)  # depth, width, height of the target cabinet


def _case(target_pose_room, boxes=(), size=SIZE, eye=(-2.0, -0.5, 1.5), look=(2.0, 0.5, 0.3), pad=2):
    """Render the room with the target, mask its bounding rectangle, then remove it from the scene."""
    room = BoxRoom((6.0, 5.0, 2.7), 0.6, (3.0, -1.0), 0.4, tuple(boxes) + (Box(target_pose_room, size),))
    w = room.world_from_room
    cam = look_at(w.transform(eye), w.transform(look), 160, 120, 80.0)
    depth, label, rgb = room.render(cam)
    rows, cols = np.nonzero(label == 10 + len(boxes))
    mask = np.zeros(depth.shape, bool)
    mask[max(rows.min() - pad, 0):rows.max() + pad + 1, max(cols.min() - pad, 0):cols.max() + pad + 1] = True
    empty = BoxRoom(room.size, room.yaw, room.offset, room.floor_z, tuple(boxes))
    d2, _, rgb2 = empty.render(cam)  # what the camera sees outside M is the same; inside M is unknown anyway
    return room, SceneObservation(rgb2, d2, mask, cam), room.to_world(target_pose_room)


@pytest.fixture(scope="module")
def backed_case():
    # against the +x wall (inner face at x = 3.0), facing -x into the room
    return _case(Pose([3.0 - SIZE[0] / 2, 0.6, 0.0], np.pi))


@pytest.fixture(scope="module")
def cabinet():
    return furniture.from_mesh(box_mesh(SIZE), "cabinet", "floor", voxel_size=0.02)


def test_places_box_on_floor_inside_mask_back_to_wall(backed_case, cabinet):
    room, scene, ref = backed_case
    p = Placer().place(scene, cabinet, k=3, seed=0)
    assert p.feasible
    assert p.pose.t[2] == pytest.approx(room.floor_z, abs=0.01)  # bottom on the floor
    assert np.linalg.norm(p.pose.t[:2] - ref.t[:2]) < 0.12
    assert abs(np.degrees(wrap_angle(p.pose.yaw - ref.yaw))) < 6.0  # faces away from the wall it backs onto
    assert p.checks["wall"]["pass"] and p.checks["wall"]["penetration_p95_m"] <= 0.05
    assert p.checks["frustum"]["overflow_ratio"] <= 0.1
    assert 1 <= len(p.alternatives) <= 3
    for a in p.alternatives:  # alternatives are distinct
        assert np.linalg.norm(a.pose.t[:2] - p.pose.t[:2]) >= 0.3 or abs(wrap_angle(a.pose.yaw - p.pose.yaw)) >= np.radians(30)
    assert set(p.timing_s) >= {"scene_analysis", "candidates", "checks", "descriptors", "rank", "total"}


def test_same_seed_same_pose(backed_case, cabinet):
    _, scene, _ = backed_case
    a = Placer().place(scene, cabinet, seed=3)
    b = Placer().place(scene, cabinet, seed=3)
    np.testing.assert_array_equal(a.pose.t, b.pose.t)
    assert a.pose.yaw == b.pose.yaw and a.score == b.score


def test_impossible_request_is_not_feasible():
    # a 0.35 m gap between two tall cabinets against the wall, masked: a 1.2 m wide wardrobe cannot go there
    boxes = (Box(Pose([2.7, 0.0, 0.0], np.pi), (0.6, 0.6, 2.2)), Box(Pose([2.7, 0.95, 0.0], np.pi), (0.6, 0.6, 2.2)))
    room, scene, _ = _case(Pose([2.85, 0.475, 0.0], np.pi), boxes, size=(0.3, 0.3, 2.0), pad=1)
    wardrobe = furniture.from_mesh(box_mesh((0.6, 1.2, 2.0)), "wardrobe", "floor", voxel_size=0.03)
    p = Placer().place(scene, wardrobe, seed=0)
    assert p.feasible is False
    failed = [name for name, c in p.checks.items() if not c["pass"]]
    assert failed  # the report says why
    assert p.to_json()["feasible"] is False


def test_bad_arguments_raise(backed_case, cabinet):
    _, scene, _ = backed_case
    with pytest.raises(GopiInputError, match="k: must be an integer >= 1"):
        Placer().place(scene, cabinet, k=0)
    with pytest.raises(GopiInputError, match="furniture: expected a FurniturePrior"):
        Placer().place(scene, "chair")


def _desc(**over):
    from gopi_geo.placer import Descriptors

    d = dict.fromkeys(Descriptors.names(), 0.0)
    d.update({"fit_iou": 0.8, "wall_back": 1.0, "axis_align": 1.0}, **over)
    return Descriptors(**{k: np.array([v], float) for k, v in d.items()})


def test_heuristic_armchair_backs_onto_walls_and_faces_furniture():
    from gopi_geo.config import HeuristicWeights
    from gopi_geo.placer import heuristic_score

    w = HeuristicWeights()
    base = heuristic_score(_desc(), "armchair")[0]
    backed = heuristic_score(_desc(wall_back=0.0), "armchair")[0]
    facing = heuristic_score(_desc(ahead_blocked=1.0), "armchair")[0]
    assert backed - base == pytest.approx(w.back_to_wall * (1.0 - np.exp(-1.0 / w.back_to_wall_scale)))
    assert facing - base == pytest.approx(w.faces_furniture)
    # a chair with its table straight ahead beats the same chair turned round (table behind it)
    to_table = heuristic_score(_desc(ahead_blocked=1.0, furniture_ahead=0.6), "chair")[0]
    turned = heuristic_score(_desc(furniture_behind=0.6), "chair")[0]
    assert to_table - turned == pytest.approx(w.faces_furniture + 1.2 * w.furniture_front_back)
    # a free-standing category gets neither term, and a failed check costs more than the back-to-wall bonus
    assert heuristic_score(_desc(wall_back=0.0), "floor_lamp")[0] == heuristic_score(_desc(), "floor_lamp")[0]
    assert heuristic_score(_desc(wall_back=0.0, n_failed=1.0), "armchair")[0] < base


def test_snap_to_axes_only_near_an_axis():
    from gopi_geo.placer.poses import snap_to_axes

    room = 0.3
    yaw = room + np.radians([3.0, -4.0, 92.0, 180.0 + 4.9, 20.0, 45.0, -96.0])
    got = snap_to_axes(yaw, room, np.radians(5.0))
    want = room + np.radians([0.0, 0.0, 90.0, 180.0, 20.0, 45.0, -96.0])
    np.testing.assert_allclose(got, want, atol=1e-12)
    np.testing.assert_array_equal(yaw, room + np.radians([3.0, -4.0, 92.0, 184.9, 20.0, 45.0, -96.0]))  # not in place


def test_furniture_front_back_on_a_known_map():
    from gopi_geo.config import DescriptorConfig
    from gopi_geo.geometry.bev import FREE, OCCUPIED, WALL, BEVMap
    from gopi_geo.placer.descriptors import furniture_front_back

    label = np.full((40, 40), FREE, np.uint8)  # 0.1 m cells from (-2, -2)
    label[25:30, :] = OCCUPIED  # a table for x in [0.5, 1.0)
    label[:12, :] = WALL  # a wall for x < -0.8 (not furniture)
    bev = BEVMap(np.array([-2.0, -2.0]), 0.1, label, np.zeros(label.shape, np.float32))
    t = np.zeros((2, 3))
    f = furniture_front_back(bev, t, np.array([0.0, np.pi]), DescriptorConfig().furniture_reach)  # facing +x, -x
    # samples at 0.3, 0.45, 0.6, 0.8, 1.0 m: 0.6 and 0.8 fall on the table
    np.testing.assert_allclose(f["furniture_ahead"], [0.4, 0.0])
    np.testing.assert_allclose(f["furniture_behind"], [0.0, 0.4])  # the wall behind the first never counts


def test_ranker_gets_the_placers_own_heuristic(backed_case, cabinet):
    from dataclasses import replace

    from gopi_geo.config import HeuristicWeights, PlacerConfig, RankConfig

    class Recorder:
        def score_candidates(self, cs, heuristic=None):
            self.cs, self.heuristic = cs, heuristic
            return -np.arange(len(cs.t), dtype=float)

    _, scene, _ = backed_case
    rec = Recorder()
    cfg = PlacerConfig(ranking=RankConfig(weights=replace(HeuristicWeights(), back_to_wall=5.0, axis=0.0)))
    Placer(cfg, ranker=rec).place(scene, cabinet, seed=0)
    np.testing.assert_array_equal(rec.heuristic, Placer(cfg).heuristic(rec.cs))
    assert not np.array_equal(rec.heuristic, Placer().heuristic(rec.cs))  # the configured weights, not the defaults


def test_furniture_bearing_on_a_known_map():
    from gopi_geo.config import DescriptorConfig
    from gopi_geo.geometry.bev import FREE, OCCUPIED, BEVMap, furniture_bearing
    from gopi_geo.placer.descriptors import faces_nearest_furniture

    label = np.full((40, 40), FREE, np.uint8)  # 0.1 m cells from (-2, -2)
    label[25:30, 18:22] = OCCUPIED  # a table: x in [0.5, 1.0), y in [-0.2, 0.2)
    bev = BEVMap(np.array([-2.0, -2.0]), 0.1, label, np.zeros(label.shape, np.float32))
    t = np.array([[0.0, 0.0, 0.0], [0.75, -1.0, 0.0], [-1.5, 0.0, 0.0]])
    yaw, found = furniture_bearing(bev, t, 8, 1.2, 0.15)
    np.testing.assert_array_equal(found, [True, True, False])  # the third is 2 m away
    np.testing.assert_allclose(yaw[:2], [0.0, np.pi / 2], atol=1e-9)  # the nearest cells are symmetric
    f = faces_nearest_furniture(bev, t[[0, 0, 0, 2]], np.array([0.0, np.pi / 2, np.pi, 0.0]), DescriptorConfig())
    np.testing.assert_allclose(f, [1.0, 0.0, -1.0, 0.0], atol=1e-9)


def test_seat_gets_the_yaw_facing_the_table_off_the_room_axes():
    from gopi_geo.config import CandidateConfig, PlacerConfig

    table = Box(Pose([1.2, 0.4, 0.0], np.radians(25.0)), (0.8, 0.8, 0.75))
    a = np.radians(25.0)  # a table turned 25 deg off the room axes; the chair behind it (seen from the camera), facing it
    chair = Pose([1.2 + 0.7 * np.cos(a), 0.4 + 0.7 * np.sin(a), 0.0], a + np.pi)
    room, scene, ref = _case(chair, boxes=(table,), size=(0.45, 0.45, 0.9))
    prior = furniture.from_mesh(box_mesh((0.45, 0.45, 0.9)), "chair", "floor", voxel_size=0.02)

    def nearest_yaw_error(cfg):
        cs = Placer(cfg).candidates(scene, prior, 0)
        return np.degrees(np.abs(wrap_angle(cs.yaw - ref.yaw)).min()), cs

    with_bearing, cs = nearest_yaw_error(PlacerConfig())
    without, _ = nearest_yaw_error(PlacerConfig(candidates=CandidateConfig(seat_bearing_yaws=False)))
    assert with_bearing < 5.0 and without > 10.0, (with_bearing, without)
    near = np.abs(wrap_angle(cs.yaw - ref.yaw)) < np.radians(5)
    assert cs.desc["faces_nearest_furniture"][near].max() > 0.95  # and it knows it faces the table


def test_wall_contact_moves_poses_out_of_a_wall_and_leaves_the_rest():
    from gopi_geo.geometry.walls import Wall
    from gopi_geo.placer.candidates import wall_contact

    # a wall x = 3 facing -x (inner normal (-1, 0)), observed for y in [-2, 2]; a 0.5 x 1.0 footprint
    wall = Wall(np.array([-1.0, 0.0, 0.0, 3.0]), np.array([-2.0, 2.0]), np.array([0.0, 2.5]), 500)
    fp = np.array([[-0.25, -0.5], [0.25, -0.5], [0.25, 0.5], [-0.25, 0.5]])
    t = np.array([[2.80, 0.0, 0.0],   # back 5 cm into the wall (yaw pi: its back faces +x)
                  [2.70, 0.0, 0.0],   # 5 cm in front: not moved
                  [2.80, 0.0, 0.0],   # turned by 90 degrees: 30 cm into the wall, pushed 0.325 m
                  [2.40, 0.0, 0.0],   # 1.1 m behind the wall's face: not this wall's business
                  [2.80, 3.0, 0.0]])  # beyond the wall's observed extent (+ 0.3 m): not moved
    yaw = np.array([np.pi, np.pi, np.pi / 2, 0.0, np.pi])
    t[3, 0] = 3.0 + 1.1 + 0.25
    out, moved = wall_contact([wall], fp, t, yaw, 0.3, 0.025, 0.4)
    assert moved.tolist() == [True, False, True, False, False]
    np.testing.assert_allclose(out[:, 0], [3.0 - 0.25 - 0.025, 2.70, 3.0 - 0.5 - 0.025, 4.35, 2.80])
    np.testing.assert_allclose(out[:, 1:], t[:, 1:])
    # two walls meeting at a corner: both are cleared
    wall_y = Wall(np.array([0.0, -1.0, 0.0, 2.0]), np.array([-4.0, 4.0]), np.array([0.0, 2.5]), 500)  # y = 2, facing -y
    out, moved = wall_contact([wall, wall_y], fp, np.array([[2.8, 1.6, 0.0]]), np.array([np.pi]), 0.3, 0.025, 0.4)
    np.testing.assert_allclose(out[0], [2.725, 1.475, 0.0])


def test_wall_pull_copies_wall_backed_poses_back_along_the_viewing_ray_onto_the_wall():
    from gopi_geo.geometry.walls import Wall
    from gopi_geo.placer.candidates import wall_pull

    # the wall x = 3 facing -x (inner normal (-1, 0)), observed for y in [-2, 2]; camera at the origin
    wall = Wall(np.array([-1.0, 0.0, 0.0, 3.0]), np.array([-2.0, 2.0]), np.array([0.0, 2.5]), 500)
    fp = np.array([[-0.25, -0.5], [0.25, -0.5], [0.25, 0.5], [-0.25, 0.5]])
    t = np.array([[2.30, 0.0, 0.1],   # back 0.45 m in front of the wall, on the ray: pulled 0.425 m
                  [2.30, 0.6, 0.1],   # off the axis: along its ray, 0.425 / cos(ray, normal) metres
                  [2.30, 0.0, 0.1],   # faces the wall (yaw 0): no copy
                  [1.50, 0.0, 0.1],   # 1.25 m in front: beyond max_pull 0.8
                  [2.72, 0.0, 0.1],   # 3 cm in front: below min_pull 0.05
                  [2.30, 2.8, 0.1]])  # the moved footprint leaves the wall's extent (+ 0.3 m)
    yaw = np.array([np.pi, np.pi, 0.0, np.pi, np.pi, np.pi])
    idx, out = wall_pull([wall], fp, t, yaw, np.zeros(2), 0.3, 0.025, 0.8, np.radians(30), 0.05)
    assert idx.tolist() == [0, 1]
    step = 0.425 / (2.3 / np.hypot(2.3, 0.6))
    np.testing.assert_allclose(out, [[2.725, 0.0, 0.1], [2.725, 0.6 + step * 0.6 / np.hypot(2.3, 0.6), 0.1]])
    # turned 40 degrees off the wall's normal: beyond max_angle, no copy
    idx, _ = wall_pull([wall], fp, t[:1], np.array([np.pi + np.radians(40)]), np.zeros(2), 0.3, 0.025, 0.8,
                       np.radians(30), 0.05)
    assert len(idx) == 0
    # no wall: nothing
    idx, out = wall_pull([], fp, t, yaw, np.zeros(2), 0.3, 0.025, 0.8, np.radians(30), 0.05)
    assert idx.shape == (0,) and out.shape == (0, 3)


def test_placer_pushes_the_best_fit_out_of_the_wall_behind_it(cabinet):
    from gopi_geo.config import CandidateConfig, PlacerConfig

    # against the +x wall (inner face at room x = 3), 2 cm off it; the best fit to M is 5-6 cm deeper
    room, scene, ref = _case(Pose([3.0 - SIZE[0] / 2 - 0.02, 0.6, 0.0], np.pi), pad=2)
    inv = room.world_from_room.inverse()
    backs = {}
    for push in (0.0, 0.3):
        pl = Placer(PlacerConfig(candidates=CandidateConfig(mask="auto", wall_push=push))).place(scene, cabinet, seed=0)
        local = inv.transform(np.asarray(pl.pose.t)[None])[0]
        backs[push] = local[0] + SIZE[0] / 2  # room-frame x of its back (yaw pi)
        assert abs(wrap_angle(pl.pose.yaw - ref.yaw)) < np.radians(5)
    assert backs[0.0] > 3.0  # without the push: into the wall (within the checks' 5 cm tolerance)
    assert backs[0.3] == pytest.approx(3.0 - 0.025, abs=0.005)  # with it: 2.5 cm in front


def test_wall_backed_furniture_tries_the_yaw_of_a_slanted_wall(cabinet):
    from gopi_geo.config import CandidateConfig, PlacerConfig

    # a wall across the room's (+x, +y) corner, 60 degrees off the room axes (a chamfer), the
    # cabinet backed onto it: its yaw is neither a room axis nor a diagonal
    a = np.radians(60.0)
    n = np.array([-np.cos(a), -np.sin(a)])  # the chamfer's face towards the room
    c = np.array([2.35, 1.75])
    chamfer = Box(Pose([c[0], c[1], 0.0], a), (0.1, 3.6, 2.7))
    tc = c + n * (0.05 + SIZE[0] / 2 + 0.01)
    room, scene, ref = _case(Pose([tc[0], tc[1], 0.0], a + np.pi), boxes=(chamfer,))
    errs = {}
    for k in (0, 2):
        pl = Placer(PlacerConfig(candidates=CandidateConfig(wall_yaw_walls=k))).place(scene, cabinet, seed=0)
        errs[k] = (np.degrees(abs(wrap_angle(pl.pose.yaw - ref.yaw))), np.linalg.norm(pl.pose.t[:2] - ref.t[:2]))
    assert errs[2][0] < 3.0 and errs[2][1] < 0.08, errs  # with the wall's yaw: on it, backed onto it
    assert errs[0][0] > 10.0, errs  # the room axes and diagonals alone miss it
