"""Plausibility of the inputs (issue 19, gopi_geo.validate): each fault an error naming the field, or a
warning on an infeasible placement; the case reader makes no silent choice."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

import gopi_geo
from gopi_geo import furniture as fur
from gopi_geo.bench.boxroom import box_mesh
from gopi_geo.errors import GopiInputError
from gopi_geo.io import load_case
from gopi_geo.methods import run_method
from gopi_geo.types import Camera, FurnitureView, Placement, SceneObservation
from gopi_geo.validate import (camera_roll_deg, check_category, check_furniture, check_intrinsics, check_scene,
                               warnings_from_fallbacks)

EXAMPLE = Path(gopi_geo.__file__).parent / "data" / "example_case"


def _K(fx, fy, cx, cy):
    return np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1.0]])


def test_intrinsics_implausible_for_the_image_size():
    check_intrinsics(_K(458.0, 458.0, 319.5, 239.5), 640, 480, "K")  # the example's: fine
    with pytest.raises(GopiInputError, match=r"^K: fy = 1e-09 px gives a 180 degree field of view over 480 px"):
        check_intrinsics(_K(458.0, 1e-9, 319.5, 239.5), 640, 480, "K")
    with pytest.raises(GopiInputError, match=r"fx = 1e\+06 px gives a 0.0367 degree field of view over 640 px"):
        check_intrinsics(_K(1e6, 1e6, 319.5, 239.5), 640, 480, "K")
    with pytest.raises(GopiInputError, match=r"fx / fy = 0.4: pixels are about square"):
        check_intrinsics(_K(200.0, 500.0, 319.5, 239.5), 640, 480, "K")
    with pytest.raises(GopiInputError, match=r"principal point \(50000, 239.5\) px lies outside the 640x480 image"):
        check_intrinsics(_K(458.0, 458.0, 50000.0, 239.5), 640, 480, "K")
    check_intrinsics(_K(458.0, 458.0, 640.0, 0.0), 640, 480, "K")  # on the border: still in the image


def _rolled(camera, deg):
    a = np.radians(deg)
    T = np.array(camera.T_world_from_camera)
    T[:3, :3] = T[:3, :3] @ np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1.0]])
    return Camera(camera.K, T, camera.width, camera.height)


def test_a_rolled_or_upside_down_camera_is_a_warning(scene):
    assert camera_roll_deg(scene.camera.T_world_from_camera) == pytest.approx(0.0, abs=1e-9)
    assert camera_roll_deg(_rolled(scene.camera, 90).T_world_from_camera) == pytest.approx(-90.0)
    assert check_scene(scene) == []
    assert check_scene(SceneObservation(scene.rgb, scene.depth, scene.mask, _rolled(scene.camera, 29))) == []
    w = check_scene(SceneObservation(scene.rgb, scene.depth, scene.mask, _rolled(scene.camera, 180)))
    assert len(w) == 1 and w[0].startswith("camera.T_world_from_camera: the image's up is 180 degrees from world +z")
    down = np.eye(4)
    down[:3, :3] = np.diag([1.0, -1.0, -1.0])  # looking straight down: no roll to measure
    assert camera_roll_deg(down) is None


def test_depth_in_the_wrong_unit_is_an_error(scene):
    with pytest.raises(GopiInputError, match=r"^depth: median depth 3\d{3} m is beyond the 15 m indoor range"):
        SceneObservation(scene.rgb, scene.depth * 1000.0, scene.mask, scene.camera)
    v = FurnitureView(np.zeros((4, 4, 3), np.uint8), np.full((4, 4), 2.0), None, _cam4())
    assert v.depth.max() == 2.0
    with pytest.raises(GopiInputError, match=r"^view.depth: median depth 1000 m"):
        FurnitureView(np.zeros((4, 4, 3), np.uint8), np.full((4, 4), 1000.0), None, _cam4())


def _cam4():
    return Camera(_K(4.0, 4.0, 1.5, 1.5), np.eye(4), 4, 4)


def test_too_little_valid_depth_outside_the_mask(scene):
    outside = int((~scene.mask).sum())  # 160 x 120 minus the 40 x 40 mask = 17600
    d = np.zeros(scene.depth.shape, np.float32)
    d[0, :10] = 2.0
    with pytest.raises(GopiInputError, match=r"^depth: only 10 valid depth pixels outside the mask \(at least 500 needed\)$"):
        check_scene(SceneObservation(scene.rgb, d, scene.mask, scene.camera))
    d = np.array(scene.depth)
    d[20:] = 0.0  # 20 of 120 rows left: under a quarter of the outside pixels
    s = SceneObservation(scene.rgb, d, scene.mask, scene.camera)
    share = round(100 * int(s.valid.sum()) / outside)
    assert check_scene(s) == [f"depth: only {share} % of the pixels outside the mask have valid depth (under 25 %)"]


def test_furniture_size_points_and_category(cube_prior):
    assert check_furniture(cube_prior) == []  # a 0.5 m cabinet
    with pytest.raises(GopiInputError, match=r"^furniture.points: only 1 fused point \(at least 30\)"):
        check_furniture(fur.from_points(np.zeros((1, 3)), None, "chair"))
    with pytest.raises(GopiInputError, match=r"^furniture.size: 100 x 100 x 100 m: does not fit in a room"):
        check_furniture(fur.from_mesh(box_mesh((100.0, 100.0, 100.0)), "chair"))
    with pytest.raises(GopiInputError, match=r"^furniture.size: 0.001 x 0.001 x 0.001 m: smaller than 0.05 m"):
        check_furniture(fur.from_mesh(box_mesh((0.001, 0.001, 0.001)), "chair", voxel_size=0.0001))
    big = fur.from_mesh(box_mesh((1.0, 3.0, 1.0)), "chair")
    assert check_furniture(big) == ["furniture.size: 1 x 3 x 1 m is implausible for a chair (largest side typically 0.4-1.1 m)"]
    assert check_furniture(fur.from_mesh(box_mesh((1.0, 3.0, 1.0)), "other")) == []
    with pytest.raises(GopiInputError, match=r"^furniture.category: unknown category 'spaceship'; known: bed, "):
        check_furniture(fur.from_mesh(box_mesh((1.0, 1.0, 1.0)), "spaceship"))
    assert [check_category(c) for c in ("Chair", " Office Chair", "pendant-lamp", "OTHER")] == [
        "chair", "office_chair", "pendant_lamp", "other"]


def test_a_view_inconsistent_with_the_others_is_a_warning(box_views):
    prior = fur.from_views(box_views, "cabinet")
    assert check_furniture(prior) == []
    v = box_views[2]
    far = FurnitureView(v.rgb, v.depth * 3.0, v.mask, v.camera)  # depth x3: its points span 3x as much
    w = check_furniture(fur.from_views([box_views[0], box_views[1], far], "cabinet"))
    assert len(w) == 1 and w[0].startswith("furniture.views[2]: its points span") and "inconsistent" in w[0]
    empty = FurnitureView(v.rgb, np.zeros_like(v.depth), v.mask, v.camera)
    w = check_furniture(fur.from_views([box_views[0], box_views[1], empty], "cabinet"))
    assert w == ["furniture.views[2]: no valid depth inside its mask: the view adds nothing"]


def test_untrusted_fallbacks_become_warnings():
    assert warnings_from_fallbacks(["floor:camera_height", "ceiling:floor_plus_default"], 1.4) == [
        "scene: the floor is not in view; it was assumed 1.4 m below the camera"]
    assert warnings_from_fallbacks(["floor:ransac", "room_yaw:normals"], 1.4) == []
    # a floor at the lowest points seen is a guess too; a ceiling furniture cares about the ceiling
    assert warnings_from_fallbacks(["floor:lowest_points"], 1.4) == [
        "scene: no floor plane in view; the floor was assumed at the lowest points seen"]
    assert warnings_from_fallbacks(["floor:floor_strip"], 1.4) == []  # a small plane of floor: seen
    assert warnings_from_fallbacks(["floor:camera_height", "ceiling:floor_plus_default"], 1.4, "ceiling", 2.6) == [
        "scene: the ceiling is not in view; it was assumed 2.6 m above the floor"]


def test_a_placement_with_warnings_is_never_feasible(scene, cube_prior, tmp_path):
    ok = run_method("geo", scene, cube_prior, seed=0)
    assert ok.warnings == [] and "warnings" not in ok.to_json()
    rolled = SceneObservation(scene.rgb, scene.depth, scene.mask, _rolled(scene.camera, 90))
    pl = run_method("geo", rolled, cube_prior, seed=0)
    assert not pl.feasible and pl.warnings[0].startswith("camera.T_world_from_camera")
    # rolled, the floor is seen as a wall: no floor plane, and that is said too
    assert pl.warnings[1:] == ["scene: no floor plane in view; the floor was assumed at the lowest points seen"]
    pl.save(tmp_path / "p.json")
    back = Placement.load(tmp_path / "p.json")
    assert back.warnings == pl.warnings and not back.feasible
    with pytest.raises(GopiInputError, match="^furniture: expected a FurniturePrior, got str$"):
        run_method("geo", scene, "chair")


def _copy(tmp_path):
    d = tmp_path / "case"
    shutil.copytree(EXAMPLE, d)
    return d


def test_the_case_reader_makes_no_silent_choice(tmp_path):
    d = _copy(tmp_path)
    np.save(d / "scene" / "depth.npy", np.full((480, 640), 2.0, np.float32))
    with pytest.raises(GopiInputError, match=r"scene/depth.npy: both depth.png and depth.npy exist: keep one of them$"):
        load_case(d)
    (d / "scene" / "depth.npy").unlink()
    (d / "furniture" / "views" / "01_camera.json").unlink()
    with pytest.raises(GopiInputError, match=r"views/01_camera.json: file is missing \(the view 01 has 01_depth.png, "
                                             r"01_mask.png, 01_rgb.png\)$"):
        load_case(d)
    shutil.rmtree(d / "furniture" / "views")
    meta = d / "furniture" / "meta.json"
    meta.write_text(json.dumps({"category": "Chair", "support": "floor"}))
    assert load_case(d).furniture.category == "chair"  # the catalogue's spelling
    meta.write_text(json.dumps({"category": "spaceship", "support": "floor"}))
    with pytest.raises(GopiInputError, match=r"meta.json: category: unknown category 'spaceship'.*\(or 'other' for anything else\)$"):
        load_case(d)
    meta.write_text(json.dumps({"category": "other", "support": "floor"}))
    assert load_case(d).furniture.category == "other"
    shutil.copy(d / "furniture" / "mesh.ply", d / "furniture" / "mesh.obj")
    with pytest.raises(GopiInputError, match=r"mesh.obj: several meshes \(mesh.ply, mesh.obj\): keep one of them$"):
        load_case(d)
    cam = json.loads((d / "scene" / "camera.json").read_text())
    cam["K"][1][1] = 1e-9
    (d / "scene" / "camera.json").write_text(json.dumps(cam))
    (d / "furniture" / "mesh.obj").unlink()
    with pytest.raises(GopiInputError, match=r"scene/camera.json: K: fy = 1e-09 px gives a 180 degree field of view"):
        load_case(d)


def test_noise_is_not_a_depth_map(scene):
    rng = np.random.default_rng(0)
    noise = rng.uniform(0.1, 15.0, scene.depth.shape).astype(np.float32)  # within the range: only smoothness tells
    with pytest.raises(GopiInputError, match=r"^depth: not a depth map: the median relative step between neighbouring "
                                             r"pixels is 0\.\d\d \(at most 0.2\): noise\?$"):
        check_scene(SceneObservation(scene.rgb, noise, scene.mask, scene.camera))
    bumpy = scene.depth * (1 + 0.05 * rng.standard_normal(scene.depth.shape)).astype(np.float32)  # 5 % sensor noise
    assert check_scene(SceneObservation(scene.rgb, bumpy, scene.mask, scene.camera)) == []


def test_a_floor_not_in_view_is_never_feasible_even_for_a_direct_placer_call(scene, cube_prior):
    # every pixel of the box room's floor (z = 0.35) and up to 0.3 m above it made invalid: what is
    # left below the camera is wall; the floor comes from the lowest points seen, a guess
    from gopi_geo.placer.placer import Placer
    H, W = scene.depth.shape
    v, u = np.mgrid[0:H, 0:W]
    z = scene.camera.backproject(np.stack([u, v], -1).astype(float), scene.depth)[..., 2]
    d = np.where(z < 0.35 + 0.3, 0.0, scene.depth)
    blind = SceneObservation(scene.rgb, d, scene.mask, scene.camera)
    want = ["scene: no floor plane in view; the floor was assumed at the lowest points seen"]
    for pl in (Placer().place(blind, cube_prior), run_method("geo", blind, cube_prior)):
        assert pl.fallbacks[0] == "floor:lowest_points" and pl.warnings == want and not pl.feasible
    ok = Placer().place(scene, cube_prior)  # the same direct call with the floor in view: trusted
    assert ok.warnings == [] and "floor:lowest_points" not in ok.fallbacks


def test_an_input_is_checked_once_for_the_registry_and_its_placer(scene, cube_prior, monkeypatch):
    import gopi_geo.validate as V

    calls = []
    real = V.check_scene
    monkeypatch.setattr(V, "check_scene", lambda s, c=V.DEFAULT: calls.append(1) or real(s, c))
    fresh = SceneObservation(scene.rgb, scene.depth, scene.mask, scene.camera)
    run_method("geo", fresh, cube_prior, seed=0)  # run_method and Placer.place both ask
    assert len(calls) == 1
    rolled = SceneObservation(scene.rgb, scene.depth, scene.mask, _rolled(scene.camera, 90))
    a = V.check_inputs(rolled, cube_prior)
    assert V.check_inputs(rolled, cube_prior) == a and len(calls) == 2 and a[0].startswith("camera.")
    V.check_inputs(rolled, cube_prior, V.ValidationConfig(max_roll_deg=120.0))  # another config: checked again
    assert len(calls) == 3
