import json

import numpy as np
import pytest

from gopi_geo import furniture
from gopi_geo.io import Case, Reference, load_case, load_reference, save_case
from gopi_geo.types import Pose, SceneObservation


def _reference():
    return Reference(Pose([1.0, 2.0, 0.35], 0.3), 0.35, 3.05, np.array([[0, 0], [4, 0], [4, 3], [0, 3.0]]), 0.3,
                     [{"category": "bed", "center": [1, 1, 0.6], "size": [2, 1.6, 0.5], "yaw": 0.3}],
                     "test", True, {"room_type": "bedroom", "seed": 7})


@pytest.mark.parametrize("depth_format", ["png", "npy"])
def test_save_load_roundtrip_identical(tmp_path, scene, box_views, depth_format):
    # quantise to millimetres first so the PNG path is lossless too
    s = SceneObservation(scene.rgb, np.round(scene.depth * 1000) / 1000, scene.mask, scene.camera)
    views = [type(v)(v.rgb, np.round(v.depth * 1000) / 1000, v.mask, v.camera) for v in box_views]
    prior = furniture.from_views(views, "cabinet", "floor", name="cube")
    save_case(Case(s, prior, "c"), tmp_path / "c", _reference(), depth_format)
    c = load_case(tmp_path / "c")
    np.testing.assert_array_equal(c.scene.rgb, s.rgb)
    np.testing.assert_array_equal(c.scene.depth, s.depth)
    np.testing.assert_array_equal(c.scene.mask, s.mask)
    np.testing.assert_array_equal(c.scene.camera.K, s.camera.K)
    np.testing.assert_array_equal(c.scene.camera.T_world_from_camera, s.camera.T_world_from_camera)
    assert (c.furniture.category, c.furniture.support, c.furniture.name) == ("cabinet", "floor", "cube")
    assert len(c.furniture.views) == 3
    for a, b in zip(c.furniture.views, views):
        np.testing.assert_array_equal(a.depth, b.depth)
        np.testing.assert_array_equal(a.mask, b.mask)
        np.testing.assert_array_equal(a.rgb, b.rgb)
    np.testing.assert_allclose(c.furniture.points, prior.points)
    np.testing.assert_array_equal(c.furniture.colors, prior.colors)


def test_reference_only_by_load_reference(tmp_path, scene, cube_prior):
    save_case(Case(scene, cube_prior), tmp_path / "c", _reference())
    c = load_case(tmp_path / "c")
    assert not hasattr(c, "reference")
    r = load_reference(tmp_path / "c")
    np.testing.assert_allclose(r.pose.t, [1.0, 2.0, 0.35])
    assert r.open_mask is True and r.extra == {"room_type": "bedroom", "seed": 7}
    np.testing.assert_allclose(r.objects[0]["size"], [2, 1.6, 0.5])
    # extra fields are written back unchanged
    assert json.loads((tmp_path / "c" / "reference.json").read_text())["room_type"] == "bedroom"


def test_loader_invalidates_rgbd_inside_mask(tmp_path, scene, cube_prior):
    save_case(Case(scene, cube_prior), tmp_path / "c")
    # an outside tool wrote real values inside M: the reader must throw them away
    from gopi_geo.io import write_depth, write_rgb
    write_depth(np.full(scene.depth.shape, 2.0), tmp_path / "c" / "scene" / "depth.png")
    write_rgb(np.full(scene.rgb.shape, 200, np.uint8), tmp_path / "c" / "scene" / "rgb.png")
    c = load_case(tmp_path / "c")
    assert np.all(c.scene.depth[scene.mask] == 0) and np.all(c.scene.rgb[scene.mask] == 0)
    assert np.all(c.scene.depth[~scene.mask] == pytest.approx(2.0))


def test_mesh_and_points_furniture(tmp_path, scene, cube_mesh):
    save_case(Case(scene, furniture.from_mesh(cube_mesh, "cabinet")), tmp_path / "m")
    m = load_case(tmp_path / "m").furniture
    assert m.mesh is not None and len(m.mesh.faces) == 12
    np.testing.assert_allclose(m.size, [0.5, 0.5, 0.5], atol=1e-6)
    pts = np.random.default_rng(0).uniform(-0.2, 0.2, (300, 3))
    save_case(Case(scene, furniture.from_points(pts, None, "ceiling_lamp", "ceiling", None)), tmp_path / "p")
    p = load_case(tmp_path / "p").furniture
    assert p.support == "ceiling" and p.mesh is None
    np.testing.assert_allclose(np.sort(p.points, 0), np.sort(pts, 0))


def test_save_does_not_modify_inputs(tmp_path, scene, cube_prior):
    before = scene.depth.copy()
    save_case(Case(scene, cube_prior), tmp_path / "c")
    np.testing.assert_array_equal(scene.depth, before)


def test_scene_observation_copies_and_invalidates(camera):
    depth = np.full((camera.height, camera.width), 3.0, np.float32)
    rgb = np.full((camera.height, camera.width, 3), 9, np.uint8)
    mask = np.zeros(depth.shape, bool)
    mask[10:20, 10:20] = True
    depth[0, 0] = np.nan
    s = SceneObservation(rgb, depth, mask, camera)
    assert depth[15, 15] == 3.0 and rgb[15, 15, 0] == 9  # the caller's arrays are untouched
    assert s.depth[15, 15] == 0 and s.rgb[15, 15, 0] == 0 and s.depth[0, 0] == 0
    assert s.mask_rect == (10, 10, 19, 19) and not s.open_mask
