import numpy as np
import pytest

from gopi_geo import furniture
from gopi_geo.errors import GopiInputError
from gopi_geo.voxel import voxel_downsample


def test_fused_views_lie_on_the_cube_surface(box_views):
    prior = furniture.from_views(box_views, "cabinet", "floor", voxel_size=0.01)
    P = prior.points
    assert len(P) > 500
    # every fused point is on the surface of the 0.5 m cube whose bottom centre is the origin
    d = np.abs(P - [0, 0, 0.25])
    on_face = np.isclose(d.max(1), 0.25, atol=0.006)
    assert on_face.mean() > 0.99
    np.testing.assert_allclose(prior.bounds, [[-0.25, -0.25, 0.0], [0.25, 0.25, 0.5]], atol=0.01)


def test_fusion_voxel_size_is_configurable(box_views):
    fine = furniture.from_views(box_views, "cabinet", voxel_size=0.01)
    coarse = furniture.from_views(box_views, "cabinet", voxel_size=0.05)
    # a 0.5 m cube's surface touches at most 6 * 11^2 voxels of 5 cm
    assert len(coarse.points) <= 6 * 11 * 11 < len(fine.points)


def test_mesh_surface_points(cube_mesh):
    prior = furniture.from_mesh(cube_mesh, "cabinet", voxel_size=0.02)
    np.testing.assert_allclose(prior.size, [0.5, 0.5, 0.5], atol=1e-9)  # bounds come from the mesh
    assert np.abs(prior.points - [0, 0, 0.25]).max() <= 0.25 + 1e-9
    assert prior.colors.dtype == np.uint8


def test_voxel_downsample_averages_exactly():
    pts = np.array([[0.001, 0.001, 0.001], [0.009, 0.009, 0.009], [0.015, 0.0, 0.0]])
    out, cols = voxel_downsample(pts, 0.01, np.array([[0, 0, 0], [10, 20, 30], [255, 255, 255]], np.uint8))
    np.testing.assert_allclose(out, [[0.005, 0.005, 0.005], [0.015, 0.0, 0.0]])
    np.testing.assert_array_equal(cols, [[5, 10, 15], [255, 255, 255]])


def test_no_valid_points_raises(box_views):
    v = box_views[0]
    empty = type(v)(v.rgb, np.zeros_like(v.depth), v.mask, v.camera)
    with pytest.raises(GopiInputError, match="no valid points"):
        furniture.from_views([empty], "cabinet")


def test_mesh_face_colours_are_kept():
    from gopi_geo.bench.boxroom import box_mesh
    prior = furniture.from_mesh(box_mesh((0.4, 0.4, 0.4), (120, 80, 60)), "cabinet", voxel_size=0.02)
    np.testing.assert_array_equal(np.unique(prior.colors, axis=0), [[120, 80, 60]])
