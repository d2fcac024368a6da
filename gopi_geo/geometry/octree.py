"""FCL OcTree of occupied voxels, written from NumPy voxel keys.

python-fcl cannot insert points into an octree: ``fcl.OcTree(resolution, data)`` only reads
octomap's binary node stream. This module encodes that stream from a set of occupied voxel
indices with vectorised NumPy (no per-voxel Python loop), so an FCL OcTree of ~20 k voxels is built
in a few milliseconds.

octomap's binary stream (``OcTree::readBinaryData``): the nodes in pre-order, each inner node as two
bytes holding 2 bits per child (children 0-3 in the first byte, 4-7 in the second; child ``i`` at
bits ``2i, 2i+1``): 00 absent, 01 free leaf, 10 occupied leaf, 11 inner node (its own two bytes
follow later in pre-order). The tree has 16 levels; a world coordinate ``x`` falls in key
``floor(x / res) + 32768`` and the child index at a level is ``x_bit + 2 y_bit + 4 z_bit`` of the
key bit for that level.
"""
from __future__ import annotations

import numpy as np

from ..errors import GopiInputError

TREE_DEPTH = 16
KEY_OFFSET = 1 << 15


def octomap_keys(points: np.ndarray, resolution: float) -> np.ndarray:
    """(N, 3) world points -> (N, 3) int64 octomap keys (``floor(p / res) + 32768``).

    Raises GopiInputError when a point lies outside the octree's range (±32768 voxels).
    """
    k = np.floor(np.asarray(points, dtype=np.float64) / resolution).astype(np.int64) + KEY_OFFSET
    if len(k) and (k.min() < 0 or k.max() >= (1 << TREE_DEPTH)):
        raise GopiInputError("points", f"outside the octree range of ±{KEY_OFFSET * resolution:.0f} m")
    return k


def _morton(keys: np.ndarray) -> np.ndarray:
    """(N, 3) 16-bit keys -> (N,) int64 Morton codes; level bit b of (x, y, z) -> code bits 3b, 3b+1, 3b+2."""
    code = np.zeros(len(keys), dtype=np.int64)
    for b in range(TREE_DEPTH):
        for a in range(3):
            code |= ((keys[:, a] >> b) & 1) << (3 * b + a)
    return code


def octomap_binary(keys: np.ndarray) -> bytes:
    """Encode occupied voxels, (N, 3) int64 octomap keys (N >= 1), as octomap's binary node stream."""
    keys = np.asarray(keys, dtype=np.int64)
    if keys.ndim != 2 or keys.shape[1] != 3 or len(keys) == 0:
        raise GopiInputError("keys", f"expected a non-empty Nx3 array, got shape {keys.shape}")
    leaves = np.unique(_morton(keys))
    # per level d (0 = root): the unique prefixes (nodes at that depth), their pre-order sort key
    nodes_at = [np.unique(leaves >> (3 * (TREE_DEPTH - d))) for d in range(TREE_DEPTH + 1)]
    order_keys, depths, bytes_lo, bytes_hi = [], [], [], []
    for d in range(TREE_DEPTH):
        parents = nodes_at[d]
        children = nodes_at[d + 1]
        code = 2 if d + 1 == TREE_DEPTH else 3  # occupied leaf or inner node
        idx = children & 7
        val = code << (2 * (idx & 3))
        lo = np.where(idx < 4, val, 0)
        hi = np.where(idx >= 4, val, 0)
        par = np.searchsorted(parents, children >> 3)
        # distinct children of one parent set distinct bits, so a sum is their bitwise or
        b_lo = np.bincount(par, weights=lo, minlength=len(parents)).astype(np.int64)
        b_hi = np.bincount(par, weights=hi, minlength=len(parents)).astype(np.int64)
        order_keys.append(parents << (3 * (TREE_DEPTH - d)))
        depths.append(np.full(len(parents), d, np.int64))
        bytes_lo.append(b_lo)
        bytes_hi.append(b_hi)
    ok, dp = np.concatenate(order_keys), np.concatenate(depths)
    order = np.lexsort((dp, ok))  # pre-order: by the subtree's first leaf code, then by depth
    out = np.empty((len(order), 2), np.uint8)
    out[:, 0] = np.concatenate(bytes_lo)[order]
    out[:, 1] = np.concatenate(bytes_hi)[order]
    return out.tobytes()


def fcl_octree(keys: np.ndarray, resolution: float):
    """An ``fcl.OcTree`` of the occupied voxels ``keys`` ((N, 3) int64 octomap keys, N >= 1) with edge
    ``resolution`` metres. Voxel ``k`` is the cube ``[(k - 32768) * res, (k - 32767) * res)``."""
    import fcl

    data = octomap_binary(keys)
    return fcl.OcTree(float(resolution), np.frombuffer(data, np.int8).tolist())
