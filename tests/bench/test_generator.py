"""Tests of the procedural benchmark generator (bench/generator), at low resolution so they run fast."""
import filecmp
import json
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import Point, Polygon

from gopi_geo.bench.generator import furniture_models as fm
from gopi_geo.bench.generator.dataset import make_dataset, plan_split, views_per_scene, write_scene
from gopi_geo.bench.generator.generate import GeneratorConfig, build_scene, generate_scene
from gopi_geo.bench.generator.layout import GAP, furnish
from gopi_geo.bench.generator.rooms import ROOM_TYPES, sample_room
from gopi_geo.io import load_case, load_reference
from gopi_geo.types import Pose

CFG = GeneratorConfig(width=160, height=120, object_resolution=32)
TINY = Path(__file__).parents[1] / "data" / "tiny"


@pytest.fixture(scope="module")
def samples():
    """(scene index, Case, Reference) for 8 test-split scenes, all views."""
    out = []
    for j in range(8):
        for case, ref in generate_scene(3, "test", j, views_per_scene(3, "test", j), CFG):
            out.append((j, case, ref))
    return out


def _tree_files(d):
    return sorted(p.relative_to(d) for p in Path(d).rglob("*") if p.is_file())


def test_same_seed_same_bytes(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    for d in (a, b):
        write_scene(str(d), 5, "train", 2, 0, 2, CFG)
    fa, fb = _tree_files(a), _tree_files(b)
    assert fa == fb and len(fa) >= 2 * 15
    _, mismatch, errors = filecmp.cmpfiles(a, b, [str(f) for f in fa], shallow=False)
    assert mismatch == [] and errors == []
    c = tmp_path / "c"
    write_scene(str(c), 6, "train", 2, 0, 2, CFG)  # another seed gives another scene
    assert not filecmp.cmp(a / "train/train_000000/scene/rgb.png", c / "train/train_000000/scene/rgb.png", shallow=False)


def test_case_depends_only_on_seed_and_index():
    p_small, p_big = plan_split(0, "train", 7), plan_split(0, "train", 40)
    assert sum(k for _, _, k in p_small) == 7 and sum(k for _, _, k in p_big) == 40
    assert p_big[:len(p_small) - 1] == p_small[:-1]  # only the split's last scene is cut to fit
    assert all(views_per_scene(0, "train", j) == k for j, _, k in p_big[:-1])
    assert all(1 <= k <= 3 for _, _, k in p_big)


def test_resume_skips_finished_cases(tmp_path):
    m = make_dataset(tmp_path, 3, 1, 1, seed=1, cfg=CFG, progress=False)
    assert m["last_run"]["cases_generated"] == 5
    stamp = (tmp_path / "train/train_000000/scene/rgb.png").stat().st_mtime_ns
    m = make_dataset(tmp_path, 3, 1, 1, seed=1, cfg=CFG, progress=False)
    assert m["last_run"]["cases_generated"] == 0
    assert (tmp_path / "train/train_000000/scene/rgb.png").stat().st_mtime_ns == stamp
    scenes = {s: {c for sc in m["scenes"][s] for c in sc["cases"]} for s in m["scenes"]}
    assert scenes["train"] == set(m["splits"]["train"]) and not scenes["train"] & scenes["test"]


def test_layouts_have_no_interpenetration():
    n_items = 0
    for i in range(60):
        rng = np.random.default_rng(i)
        room = sample_room(rng, ROOM_TYPES[i % 4])
        L = furnish(room, rng)
        inner = room.shape
        boxes = []
        for it in L.items:
            lo, hi = it.mesh.bounds  # object frame: origin at the bottom centre of the box
            assert np.allclose(lo[:2], -hi[:2]) and abs(lo[2]) < 1e-9
            fp = it.footprint()
            assert inner.contains(fp), (i, it.category)
            assert it.z >= 0 and it.z + it.size[2] <= room.height + 1e-9
            boxes.append((fp, it.z, it.z + it.size[2], it.category))
        for a in range(len(boxes)):
            for b in range(a + 1, len(boxes)):
                fa, za0, za1, ca = boxes[a]
                fb, zb0, zb1, cb = boxes[b]
                if za0 < zb1 and zb0 < za1:
                    assert fa.distance(fb) >= GAP - 1e-6, (i, ca, cb)
        for o in room.openings:  # walking clearance: nothing stands in front of a door
            if o.kind != "door":
                continue
            p0, p1, nin = room.walls()[o.wall]
            d = (p1 - p0) / np.linalg.norm(p1 - p0)
            a, b = p0 + d * o.s0, p0 + d * o.s1
            zone = Polygon([a, b, b + 0.8 * nin, a + 0.8 * nin])
            assert not any(zone.intersects(it.footprint()) for it in L.items if it.z < 0.5), (i, "door blocked")
        n_items += len(L.items)
    assert n_items > 60 * 4


def test_every_target_visible_and_inside_its_mask(samples):
    for j, case, ref in samples:
        W = build_scene(3, "test", j, ref.extra["scene_attempt"], CFG)
        k = ref.extra["target_instance"]
        _, depth, inst, _ = W.renderer.render(case.scene.camera, shade=False)
        m = inst == k
        assert m.sum() >= CFG.min_visible_frac * m.size
        assert np.all(case.scene.mask[m]), "instance pixels outside M"
        assert case.scene.mask.mean() <= CFG.max_mask_frac
        assert ref.extra["category"] == W.layout.items[k].category == case.furniture.category
        c = case.scene.camera.center
        lc = (c - W.room.t) @ W.room.R
        assert W.room.shape.buffer(-0.3).contains(Point(lc[:2]))
        assert not any(it.footprint(0.25).contains(Point(lc[:2])) for it in W.layout.items)


def test_reference_pose_matches_rendered_instance(samples):
    for j, case, ref in samples:
        W = build_scene(3, "test", j, ref.extra["scene_attempt"], CFG)
        k = ref.extra["target_instance"]
        _, depth, inst, _ = W.renderer.render(case.scene.camera, shade=False)
        pts, _, _ = case.scene.camera.backproject_depth(depth, inst == k)
        local = ref.pose.inverse().transform(pts)  # object frame via the reference pose
        size = np.array(ref.extra["target_box"]["size"])
        assert np.all(np.abs(local[:, :2]) <= size[:2] / 2 + 2e-3)
        assert local[:, 2].min() >= -2e-3 and local[:, 2].max() <= size[2] + 2e-3
        # and the saved furniture views are in the same object frame
        bb = np.abs(case.furniture.points[:, :2]).max(0)
        assert np.all(bb <= size[:2] / 2 + 2e-3)
        if ref.extra["support"] == "ceiling":
            assert abs(ref.pose.t[2] + size[2] - ref.ceiling_z) < 1e-6
        else:
            assert abs(ref.pose.t[2] - ref.floor_z) < 1e-6


def test_room_rotation_and_offset_vary(samples):
    refs = {r.extra["scene_id"]: r for _, _, r in samples}.values()
    yaws = np.array([r.room_axis_yaw for r in refs])
    floors = np.array([r.floor_z for r in refs])
    offs = np.array([r.room_polygon.mean(0) for r in refs])
    assert len(refs) == 8
    assert np.ptp(yaws) > 0.5 and np.min(np.abs(yaws)) > 1e-3  # not axis aligned
    assert np.ptp(floors) > 1.0 and np.all(np.abs(floors) > 1e-3)
    assert np.ptp(offs[:, 0]) > 5 and np.ptp(offs[:, 1]) > 5
    for r in refs:
        assert Polygon(r.room_polygon).exterior.is_ccw


def test_open_flag_matches_mask_and_both_occur(samples):
    flags = []
    for _, case, ref in samples:
        assert ref.open_mask == case.scene.open_mask
        flags.append(ref.open_mask)
    for d in sorted(TINY.glob("*/*_*")):
        flags.append(load_reference(d).open_mask)
    assert any(flags) and not all(flags)


def test_furniture_builders_cover_categories():
    from gopi_geo.categories import CATEGORIES, rule

    assert set(fm.CATEGORIES) == set(CATEGORIES)  # the generator builds exactly the core's categories
    assert fm.SUPPORT == {c: rule(c).support for c in CATEGORIES}
    for i, c in enumerate(fm.CATEGORIES):
        a, b = fm.build(c, np.random.default_rng(i)), fm.build(c, np.random.default_rng(i + 100))
        assert a.n_faces > 12 and not np.allclose(a.bounds, b.bounds)  # per-instance variation
        assert np.all(a.faces < len(a.vertices))


def test_tiny_split_loads():
    m = json.loads((TINY / "manifest.json").read_text())
    names = [n for s in m["splits"].values() for n in s]
    assert len(names) == 12
    for n in names:
        case = load_case(TINY / n)
        ref = load_reference(TINY / n)
        assert isinstance(ref.pose, Pose) and ref.extra["split"] == n.split("/")[0]
        assert case.furniture.category == ref.extra["category"] and len(case.furniture.views) == 3


def test_rendered_pixels_follow_opencv_K_exactly():
    from gopi_geo.bench.generator.mesh import quad
    from gopi_geo.bench.generator.render import Renderer
    from gopi_geo.types import Camera

    K = np.array([[100.0, 0, 79.5], [0, 100.0, 59.5], [0, 0, 1]])
    cam = Camera(K, np.eye(4), 160, 120)
    # a plane at z = 2 whose left edge projects to u = 100.25 (pixel centres are at integer u)
    x_edge = (100.25 - 79.5) / 100.0 * 2.0
    m = quad((x_edge, -5, 2), (x_edge, 5, 2), (9, 5, 2), (9, -5, 2), (200, 200, 200))
    _, depth, inst, _ = Renderer(m, np.zeros(2, np.int32)).render(cam)
    hit_cols = np.flatnonzero((inst >= 0).all(0))
    assert hit_cols[0] == 101 and (inst[:, :101] == -2).all()
    assert np.allclose(depth[:, 101:], 2.0, atol=1e-5)  # depth along camera z, not ray length


def test_sensor_noise_is_seeded_and_realistic():
    cfg = GeneratorConfig(width=160, height=120, object_resolution=32, noise=True)
    (c1, r1), = generate_scene(4, "val", 0, 1, cfg)
    (c2, _), = generate_scene(4, "val", 0, 1, cfg)
    (c0, _), = generate_scene(4, "val", 0, 1, CFG)
    assert np.array_equal(c1.scene.depth, c2.scene.depth) and r1.extra["noise"]
    both = (c1.scene.depth > 0) & (c0.scene.depth > 0)
    err = np.abs(c1.scene.depth[both] - c0.scene.depth[both])
    assert 0 < np.median(err) < 0.02
    dropped = (c0.scene.depth > 0) & (c1.scene.depth == 0)
    assert 0.005 < dropped.mean() < 0.2


def test_committed_tiny_split_is_reproduced_byte_for_byte(tmp_path):
    """The tiny split was made with --workers 2; one process must give the same bytes. If the generator
    changes on purpose, regenerate it with the command in docs/benchmark.md."""
    m = json.loads((TINY / "manifest.json").read_text())
    cfg = GeneratorConfig(width=m["config"]["width"], height=m["config"]["height"], object_resolution=m["config"]["object_resolution"])
    scene = m["scenes"]["val"][-1]
    first = int(scene["cases"][0].split("_")[-1])
    write_scene(str(tmp_path), m["seed"], "val", int(scene["scene_id"].split("_")[-1]), first, len(scene["cases"]), cfg)
    for name in scene["cases"]:
        files = [str(f) for f in _tree_files(TINY / name)]
        _, mismatch, errors = filecmp.cmpfiles(TINY / name, tmp_path / name, files, shallow=False)
        assert mismatch == [] and errors == [], (name, mismatch, errors)
