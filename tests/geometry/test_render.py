"""gopi_geo.geometry.render: the projection of a known cube with a known camera, occlusion by a known
wall, the generation mask."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh

from gopi_geo.errors import GopiInputError
from gopi_geo.geometry.render import (RenderConfig, bounding_rect, generation_mask, render_furniture, splat_zbuffer)
from gopi_geo.types import Camera, FurniturePrior, Pose

S = 64
F = 100.0
# OpenCV camera at the world origin looking along world +x (camera x = world -y, camera y = world -z)
CAM = Camera(np.array([[F, 0, 32.0], [0, F, 32.0], [0, 0, 1]]),
             np.array([[0, 0, 1, 0], [-1, 0, 0, 0], [0, -1, 0, 0], [0, 0, 0, 1.0]]), S, S)
# a 0.4 m cube centred 2 m ahead: its front face x = 1.8 spans |u - 32| <= 100 * 0.2 / 1.8 = 11.1 px
POSE = Pose([2.0, 0.0, -0.2], 0.0)
CUBE_PIX = np.arange(21, 44)  # pixel centres 21..43


def _cube_points(step=0.01):
    """Points on the six faces of the 0.4 m cube (object frame, origin bottom centre); the -x face
    (the one the camera sees) red, the others blue."""
    g = np.arange(-0.2, 0.2 + 1e-9, step)
    a, b = np.meshgrid(g, g)
    a, b = a.ravel(), b.ravel()
    faces, cols = [], []
    for axis in range(3):
        for sgn in (-1, 1):
            p = np.zeros((len(a), 3))
            p[:, axis] = 0.2 * sgn
            p[:, [i for i in range(3) if i != axis]] = np.stack([a, b], 1)
            faces.append(p)
            cols.append(np.tile([255, 0, 0] if (axis, sgn) == (0, -1) else [0, 0, 255], (len(a), 1)))
    P = np.concatenate(faces) + [0, 0, 0.2]
    return P, np.concatenate(cols).astype(np.uint8)


def _cube(with_mesh: bool) -> FurniturePrior:
    P, C = _cube_points()
    mesh = trimesh.creation.box((0.4, 0.4, 0.4)) if with_mesh else None
    if mesh is not None:
        mesh.apply_translation([0, 0, 0.2])
    return FurniturePrior(P, C, "cabinet", "floor", mesh=mesh)


def _square(lo, hi):
    m = np.zeros((S, S), bool)
    m[lo:hi + 1, lo:hi + 1] = True
    return m


def test_mesh_projection_of_a_cube_gives_the_expected_pixels():
    pr = render_furniture(CAM, _cube(True), POSE, config=RenderConfig(shade_mesh="never"))
    want = _square(21, 43)
    assert np.array_equal(pr.mask, want)
    assert np.array_equal(pr.drawn, want)
    assert np.allclose(pr.depth[want], 1.8, atol=1e-5) and np.all(pr.depth[~want] == 0)
    # the near face's colour (at its edge the nearest point may be a side face's: same place)
    assert np.all(pr.rgb[_square(22, 42)] == [255, 0, 0]) and np.all(pr.rgb[~want] == 0)


def test_mesh_pixels_of_uncaptured_colours_are_shaded_by_their_normal():
    # no views: the colours are albedo; the face seen head-on (normal along the centre ray, not upward)
    # gets 0.55 + 0.3 * 1 + 0.2 * 0 = 0.85 of its colour at the image centre
    pr = render_furniture(CAM, _cube(True), POSE)
    assert pr.rgb[32, 32].tolist() == [217, 0, 0]
    assert pr.rgb[21, 21, 0] < 217  # off-centre rays meet the face obliquely: darker


def test_splat_projection_of_a_cube_covers_its_pixels_within_a_splat():
    pr = render_furniture(CAM, _cube(False), POSE)
    # splats of side ceil(1.5 * 100 * 0.01 / 1.8) = 1 px at the front face: the points' own pixels,
    # |u - 32| <= 11.1 -> 21..43, no hole (1 cm points are 0.56 px apart)
    assert np.array_equal(pr.mask, _square(21, 43))
    assert np.allclose(pr.depth[pr.mask], 1.8, atol=1e-4)
    assert np.all(pr.rgb[_square(22, 42)] == [255, 0, 0])


def test_splats_grow_with_nearness_and_fill_the_gaps():
    P = np.array([[1.0, 0.0, 0.0], [4.0, 0.2, 0.0]])  # world points 1 m and 4 m ahead
    idx, depth = splat_zbuffer(CAM, P, spacing=0.05, config=RenderConfig(splat_scale=1.0))
    # sides ceil(100 * 0.05 / 1) = 5 px and ceil(100 * 0.05 / 4) = 2 px
    assert (idx == 0).sum() == 25 and (idx == 1).sum() == 4
    assert np.allclose(depth[idx == 0], 1.0) and np.allclose(depth[idx == 1], 4.0)
    near = np.argwhere(idx == 0)
    assert near.min(0).tolist() == [30, 30] and near.max(0).tolist() == [34, 34]  # centred on pixel (32, 32)


def test_a_known_wall_hides_the_right_part():
    depth = np.full((S, S), 5.0, np.float32)
    depth[:, 32:] = 1.5  # a wall in front of the cube's right half (columns 32..63)
    for mesh in (True, False):
        pr = render_furniture(CAM, _cube(mesh), POSE, depth)
        want = _square(21, 43)
        want[:, 32:] = False
        assert np.array_equal(pr.mask, want), mesh
        assert np.array_equal(pr.drawn, _square(21, 43))
        assert np.all(pr.rgb[~want] == 0) and np.all(pr.depth[~want] == 0)
    # inside M the scene is unknown: the part of the cube there shows through the "wall"
    M = np.zeros((S, S), bool)
    M[:, 36:] = True
    pr = render_furniture(CAM, _cube(True), POSE, depth, M)
    want = _square(21, 43)
    want[:, 32:36] = False
    assert np.array_equal(pr.mask, want)
    # a wall behind the cube (3 m) and one within zbuffer_eps in front of it hide nothing
    for d in (3.0, 1.8 - 0.02):
        pr = render_furniture(CAM, _cube(True), POSE, np.full((S, S), d, np.float32))
        assert np.array_equal(pr.mask, _square(21, 43)), d


def test_generation_mask_is_the_bounding_rectangle_of_m_and_the_projection():
    M = np.zeros((S, S), bool)
    M[10:21, 5:16] = True  # rows 10..20, columns 5..15
    pr = render_furniture(CAM, _cube(True), POSE)
    G = generation_mask(M, pr.mask)
    want = np.zeros((S, S), bool)
    want[10:44, 5:44] = True  # rows 10..43, columns 5..43
    assert np.array_equal(G, want)
    assert bounding_rect(G) == (5, 10, 43, 43)
    assert bounding_rect(np.zeros((S, S), bool)) == (-1, -1, -2, -2)
    assert np.array_equal(generation_mask(M, np.zeros_like(M)), M)  # M itself when nothing is visible


def test_scale_shrinks_about_the_bottom_centre():
    # scale 0.5 about the bottom centre (0, 0, 0) in the object frame: a 0.2 m cube from z 0 to 0.2 at
    # world x 1.9..2.1, front face at 1.9 m: |u - 32| <= 100 * 0.1 / 1.9 = 5.26 -> columns 27..37;
    # rows: world z -0.2..0 -> v = 32 + 100 * (0.2..0) / 1.9 -> 32..42.5 -> rows 32..42
    pr = render_furniture(CAM, _cube(True), POSE, scale=0.5)
    want = np.zeros((S, S), bool)
    want[32:43, 27:38] = True
    assert np.array_equal(pr.mask, want)
    assert np.allclose(pr.depth[want], 1.9, atol=1e-5)


def test_bad_input_is_refused_and_caller_arrays_are_kept():
    depth = np.full((S, S), 5.0, np.float32)
    before = depth.copy()
    render_furniture(CAM, _cube(False), POSE, depth)
    assert np.array_equal(depth, before)
    with pytest.raises(GopiInputError, match="scene_depth"):
        render_furniture(CAM, _cube(False), POSE, np.zeros((3, 3)))
    with pytest.raises(GopiInputError, match="scene_mask"):
        render_furniture(CAM, _cube(False), POSE, depth, np.zeros((3, 3), bool))
    with pytest.raises(GopiInputError, match="scale"):
        render_furniture(CAM, _cube(False), POSE, scale=0.0)
    with pytest.raises(GopiInputError, match="projection_mask"):
        generation_mask(np.zeros((S, S), bool), np.zeros((3, 3), bool))
