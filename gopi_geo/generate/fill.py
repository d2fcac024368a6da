"""Filling a hole of an image from its surroundings, a diffusion of the neighbouring colours: a
push-pull pyramid (2x2 block means of the known pixels down to a level with no hole), then, coarse
to fine, each level's hole pixels start from the upsampled coarser level and relax by Jacobi steps of
the Laplace equation with the known pixels fixed (a multigrid harmonic fill). Vectorised, no learned
model."""
from __future__ import annotations

import numpy as np
from ..errors import GopiInputError

def _down(img: np.ndarray, w: np.ndarray):
    """2x2 block means of img (h, w, C) weighted by w (h, w) in [0, 1], and the blocks' weights
    (capped at 1); odd sides are padded with weight 0."""
    h, wd = w.shape
    H2, W2 = -(-h // 2) * 2, -(-wd // 2) * 2
    iw = np.zeros((H2, W2, img.shape[2]))
    ww = np.zeros((H2, W2))
    iw[:h, :wd] = img * w[..., None]
    ww[:h, :wd] = w
    s = iw.reshape(H2 // 2, 2, W2 // 2, 2, -1).sum((1, 3))
    n = ww.reshape(H2 // 2, 2, W2 // 2, 2).sum((1, 3))
    mean = s / np.maximum(n, 1e-12)[..., None]
    return mean, np.minimum(n, 1.0)


def _relax(est: np.ndarray, fixed: np.ndarray, w: np.ndarray, iterations: int) -> np.ndarray:
    """Jacobi steps of the Laplace equation on the pixels with weight w < 1 (blended back towards the
    known value ``fixed`` by w; known pixels stay)."""
    if iterations <= 0 or w.min() >= 1:
        return est
    W = w[..., None].astype(np.float32)
    base = (W * fixed).astype(np.float32)
    keep = (1 - W).astype(np.float32)
    est = est.astype(np.float32)
    p = np.empty((est.shape[0] + 2, est.shape[1] + 2, est.shape[2]), np.float32)
    for _ in range(iterations):
        p[1:-1, 1:-1] = est
        p[0, 1:-1], p[-1, 1:-1], p[1:-1, 0], p[1:-1, -1] = est[0], est[-1], est[:, 0], est[:, -1]
        sm = (p[:-2, 1:-1] + p[2:, 1:-1] + p[1:-1, :-2] + p[1:-1, 2:]) * np.float32(0.25)
        est = base + keep * sm
    return est.astype(np.float64)


def push_pull(image: np.ndarray, hole: np.ndarray, iterations: int = 8) -> np.ndarray:
    """(H, W, C) float64: ``image`` (H, W, C) with the pixels of ``hole`` (H, W) bool filled from the
    known ones (at least one pixel must be known), ``iterations`` Jacobi steps per pyramid level (a
    quarter of them on the two finest levels)."""
    img = np.asarray(image, np.float64)
    known = ~np.asarray(hole, bool)
    if not known.any():
        raise GopiInputError("hole", "covers the whole image: nothing to fill from")
    levels = [(img, known.astype(np.float64))]
    while levels[-1][1].min() == 0 and min(levels[-1][1].shape) > 1:
        levels.append(_down(*levels[-1]))
    est = levels[-1][0]
    for i in range(len(levels) - 2, -1, -1):
        im, w = levels[i]
        up = np.repeat(np.repeat(est, 2, 0), 2, 1)[:w.shape[0], :w.shape[1]]
        n = iterations if i >= 2 else max(1, iterations // 4)  # the two finest levels only smooth the upsampling
        est = _relax(w[..., None] * im + (1 - w[..., None]) * up, im, w, n)
    return est


def harmonic_fill(image: np.ndarray, hole: np.ndarray, iterations: int = 8) -> np.ndarray:
    """(H, W, C) uint8: ``image`` (H, W, C) uint8 with ``hole`` (H, W) bool filled from its surroundings
    (``push_pull`` on the hole's bounding box grown by half its size). Pixels outside the hole are
    returned unchanged; the caller's array is not modified."""
    img = np.asarray(image)
    H = np.asarray(hole, bool)
    if img.ndim != 3 or img.shape[:2] != H.shape:
        raise GopiInputError("hole", f"shape {H.shape} does not match the image's {img.shape[:2]}")
    out = img.copy()
    if not H.any():
        return out
    rows, cols = np.flatnonzero(H.any(1)), np.flatnonzero(H.any(0))
    pv, pu = max(4, (rows[-1] - rows[0]) // 2), max(4, (cols[-1] - cols[0]) // 2)
    v0, v1 = max(rows[0] - pv, 0), min(rows[-1] + pv + 1, H.shape[0])
    u0, u1 = max(cols[0] - pu, 0), min(cols[-1] + pu + 1, H.shape[1])
    h = H[v0:v1, u0:u1]
    if h.all():  # the hole fills its box: fill from the whole image
        v0, v1, u0, u1 = 0, H.shape[0], 0, H.shape[1]
        h = H
    est = push_pull(img[v0:v1, u0:u1], h, iterations)
    crop = out[v0:v1, u0:u1]
    crop[h] = np.clip(np.rint(est[h]), 0, 255).astype(out.dtype)
    return out


__all__ = ["push_pull", "harmonic_fill"]
