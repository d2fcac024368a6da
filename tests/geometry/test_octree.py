import fcl
import numpy as np
import pytest

from gopi_geo.errors import GopiInputError
from gopi_geo.geometry.octree import KEY_OFFSET, fcl_octree, octomap_binary, octomap_keys


def _probe(tree_obj, p, half=0.001):
    box = fcl.CollisionObject(fcl.Box(2 * half, 2 * half, 2 * half), fcl.Transform(np.eye(3), np.asarray(p, float)))
    return fcl.collide(tree_obj, box, fcl.CollisionRequest(), fcl.CollisionResult()) > 0


def test_single_voxel_exact_bounds():
    res = 0.05
    keys = octomap_keys(np.array([[1.02, 0.51, 0.26]]), res)
    assert keys.tolist() == [[20 + KEY_OFFSET, 10 + KEY_OFFSET, 5 + KEY_OFFSET]]
    obj = fcl.CollisionObject(fcl_octree(keys, res), fcl.Transform())
    # the voxel is [1.00, 1.05) x [0.50, 0.55) x [0.25, 0.30); probe boxes of half-size 1 mm
    assert _probe(obj, [1.025, 0.525, 0.275])
    assert _probe(obj, [0.9995, 0.52, 0.27])      # overlaps the x = 1.00 face by 0.5 mm
    assert not _probe(obj, [0.9985, 0.52, 0.27])  # 0.5 mm short of it
    assert _probe(obj, [1.0505, 0.52, 0.27])
    assert not _probe(obj, [1.0515, 0.52, 0.27])
    assert not _probe(obj, [1.025, 0.525, 0.3015])


def test_random_voxels_match_dense_lookup():
    rng = np.random.default_rng(0)
    res = 0.1
    pts = rng.uniform(-2, 2, (300, 3))
    keys = np.unique(octomap_keys(pts, res), axis=0)
    obj = fcl.CollisionObject(fcl_octree(keys, res), fcl.Transform())
    occupied = {tuple(k) for k in keys.tolist()}
    probes = rng.uniform(-2.2, 2.2, (400, 3))
    pk = octomap_keys(probes, res)
    want = np.array([tuple(k) in occupied for k in pk.tolist()])
    got = np.array([_probe(obj, p, 1e-4) for p in probes])
    # probes within 0.1 mm of a voxel face may touch the neighbour: exclude them
    frac = probes / res - np.floor(probes / res)
    clear = np.all((frac > 0.002) & (frac < 0.998), axis=1)
    assert want.sum() > 0
    np.testing.assert_array_equal(got[clear], want[clear])


def test_stream_layout_and_errors():
    # one voxel: 16 inner nodes of 2 bytes; the last one's child is an occupied leaf (code 10)
    data = octomap_binary(np.array([[KEY_OFFSET, KEY_OFFSET, KEY_OFFSET]]))
    assert len(data) == 32
    with pytest.raises(GopiInputError):
        octomap_binary(np.zeros((0, 3), np.int64))
    with pytest.raises(GopiInputError):
        octomap_keys(np.array([[1e6, 0, 0]]), 0.01)
