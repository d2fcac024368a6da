"""One test per bad-input kind: each raises GopiInputError whose message names the field or file."""
import json

import numpy as np
import pytest
from PIL import Image

from gopi_geo.errors import GopiInputError
from gopi_geo.io import Case, load_case, save_case
from gopi_geo.types import Camera, SceneObservation


@pytest.fixture()
def case_dir(tmp_path, scene, cube_prior):
    return save_case(Case(scene, cube_prior), tmp_path / "case")


def _edit_json(path, fn):
    d = json.loads(path.read_text())
    fn(d)
    path.write_text(json.dumps(d))


def _raises(case_dir, match):
    with pytest.raises(GopiInputError, match=match):
        load_case(case_dir)


def test_missing_file(case_dir):
    (case_dir / "scene" / "rgb.png").unlink()
    _raises(case_dir, r"rgb\.png: file is missing")


def test_missing_case_folder(tmp_path):
    with pytest.raises(GopiInputError, match="case folder is missing"):
        load_case(tmp_path / "nope")


def test_mismatched_image_size(case_dir):
    Image.fromarray(np.full((50, 70), 255, np.uint8)).save(case_dir / "scene" / "mask.png")
    _raises(case_dir, r"mask\.png: image is 70x50, but the camera says 160x120")


def test_empty_mask(case_dir):
    Image.fromarray(np.zeros((120, 160), np.uint8)).save(case_dir / "scene" / "mask.png")
    _raises(case_dir, r"mask\.png \(mask\): is empty")


def test_mask_covers_whole_image(case_dir):
    Image.fromarray(np.full((120, 160), 1, np.uint8)).save(case_dir / "scene" / "mask.png")
    _raises(case_dir, r"mask\.png \(mask\): covers the whole image")


def test_negative_depth(case_dir):
    (case_dir / "scene" / "depth.png").unlink()
    d = np.full((120, 160), 2.0, np.float32)
    d[5, 5] = -1.0
    np.save(case_dir / "scene" / "depth.npy", d)
    _raises(case_dir, r"depth\.npy \(depth\): has negative values")


def test_nan_inf_zero_depth_are_invalid_not_errors(case_dir):
    (case_dir / "scene" / "depth.png").unlink()
    d = np.full((120, 160), 2.0, np.float32)
    d[0, :3] = [0.0, np.nan, np.inf]
    np.save(case_dir / "scene" / "depth.npy", d)
    c = load_case(case_dir)
    assert np.all(c.scene.depth[0, :3] == 0)


def test_no_valid_depth_outside_mask(case_dir):
    Image.fromarray(np.zeros((120, 160), np.uint16)).save(case_dir / "scene" / "depth.png")
    _raises(case_dir, r"depth\.png \(depth\): no valid depth outside the mask")


def test_K_not_invertible(case_dir):
    _edit_json(case_dir / "scene" / "camera.json", lambda d: d["K"][0].__setitem__(0, 0.0))
    _raises(case_dir, r"camera\.json: K: focal lengths must be positive")


def test_K_not_pinhole(case_dir):
    _edit_json(case_dir / "scene" / "camera.json", lambda d: d["K"][2].__setitem__(0, 0.3))
    _raises(case_dir, r"camera\.json: K: not a pinhole matrix")


def test_T_not_rigid(case_dir):
    _edit_json(case_dir / "scene" / "camera.json", lambda d: d["T_world_from_camera"][0].__setitem__(0, 2.0))
    _raises(case_dir, r"camera\.json: T_world_from_camera: not a rigid transform")


def test_furniture_without_valid_points(case_dir):
    (case_dir / "furniture" / "mesh.ply").unlink()
    (case_dir / "furniture" / "points.ply").write_text("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\n"
                                                       "property float y\nproperty float z\nend_header\n")
    _raises(case_dir, r"points\.ply: point cloud has no points")


def test_furniture_views_without_valid_depth(box_views):
    from gopi_geo import furniture
    v = box_views[0]
    with pytest.raises(GopiInputError, match="furniture.views: the furniture has no valid points"):
        furniture.from_views([type(v)(v.rgb, np.zeros_like(v.depth), v.mask, v.camera)], "cabinet")


def test_unknown_support(case_dir):
    _edit_json(case_dir / "furniture" / "meta.json", lambda d: d.__setitem__("support", "wall"))
    _raises(case_dir, r"meta\.json: support: must be 'floor' or 'ceiling', got 'wall'")


def test_truncated_png(case_dir):
    p = case_dir / "scene" / "rgb.png"
    p.write_bytes(p.read_bytes()[:200])
    _raises(case_dir, r"rgb\.png: unreadable or truncated image")


def test_truncated_json(case_dir):
    p = case_dir / "scene" / "camera.json"
    p.write_text(p.read_text()[:40])
    _raises(case_dir, r"camera\.json: is not valid JSON")


def test_missing_json_field(case_dir):
    _edit_json(case_dir / "scene" / "camera.json", lambda d: d.pop("K"))
    _raises(case_dir, r"camera\.json: K: field is missing")


def test_depth_png_not_16_bit(case_dir):
    Image.fromarray(np.full((120, 160), 2, np.uint8)).save(case_dir / "scene" / "depth.png")
    _raises(case_dir, r"depth\.png: depth PNG must be 16-bit")


def test_direct_construction_errors_name_fields(camera):
    with pytest.raises(GopiInputError, match="rgb: expected shape 120x160x3"):
        SceneObservation(np.zeros((10, 10, 3), np.uint8), np.ones((120, 160)), np.ones((120, 160)), camera)
    with pytest.raises(GopiInputError, match="width: must be a positive integer"):
        Camera(camera.K, camera.T_world_from_camera, 0, 10)
    with pytest.raises(GopiInputError, match="K: expected shape 3x3"):
        Camera(np.eye(2), camera.T_world_from_camera, 10, 10)
