"""Segmenting the furniture in a generated image: the pixels of the generation region that differ from
the background estimate (the scene with the hole filled, without furniture) in colour, or, when depth
maps are given, in depth. The default segmenter of the image metrics for generators that do not
report their own mask (``diffusion``); any callable ``fn(image, background, region) -> (H, W) bool``
can replace it."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from ..errors import GopiInputError


@dataclass(frozen=True)
class SegmentConfig:
    """``difference_segmenter``."""

    color_threshold: float = 10.0  # RGB distance (0-255 per channel) above which a pixel is furniture (chosen on val)
    shadow_chroma: float = 0.01  # a darker pixel whose chromaticity (r, g, b) / (r + g + b) is within this of the
    shadow_ratio: tuple = (0.3, 0.97)  # background's, at this brightness ratio, is a shadow, not furniture
    depth_threshold: float = 0.05  # m, depth difference above which a pixel is furniture (when depths are given)
    min_area: int = 20  # px, smaller connected pieces are dropped (noise)
    close_px: int = 1  # px, closing of the mask (a furniture colour equal to the floor's in a few pixels)


def difference_segmenter(image: np.ndarray, background: np.ndarray, region: np.ndarray, depth=None,
                         background_depth=None, config: SegmentConfig = SegmentConfig()) -> np.ndarray:
    """(H, W) bool furniture mask: pixels of ``region`` (H, W) bool where ``image`` (H, W, 3) uint8 differs
    from ``background`` (H, W, 3) uint8 by more than ``color_threshold`` (Euclidean RGB), or where the
    optional ``depth`` (H, W) metres is nearer than ``background_depth`` (H, W) by more than
    ``depth_threshold``; a pixel that is only darker than the background at its chromaticity is a shadow
    (``shadow_chroma``, ``shadow_ratio``); closed by ``close_px``, pieces under ``min_area`` pixels removed."""
    im, bg, R = np.asarray(image), np.asarray(background), np.asarray(region, bool)
    if im.shape != bg.shape or im.ndim != 3 or im.shape[:2] != R.shape:
        raise GopiInputError("background", f"shapes differ: image {im.shape}, background {bg.shape}, region {R.shape}")
    out = np.zeros(R.shape, bool)
    if not R.any():
        return out
    rows, cols = np.flatnonzero(R.any(1)), np.flatnonzero(R.any(0))
    win = (slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1))  # everything happens inside the region's box
    d = bd = None
    if depth is not None and background_depth is not None:
        d, bd = np.asarray(depth, np.float64)[win], np.asarray(background_depth, np.float64)[win]
    out[win] = _segment(im[win].astype(np.float64), bg[win].astype(np.float64), R[win], d, bd, config)
    return out


def _segment(im, bg, R, d, bd, config: SegmentConfig) -> np.ndarray:
    m = np.sqrt(((im - bg) ** 2).sum(-1)) > config.color_threshold
    if config.shadow_chroma > 0:
        si, sb = im.sum(-1) + 1e-6, bg.sum(-1) + 1e-6
        chroma = np.abs(im / si[..., None] - bg / sb[..., None]).max(-1)
        ratio = si / sb
        m &= ~((chroma < config.shadow_chroma) & (ratio >= config.shadow_ratio[0]) & (ratio <= config.shadow_ratio[1]))
    if d is not None:
        m |= (d > 0) & ((bd <= 0) | (d < bd - config.depth_threshold))
    m &= R
    if config.close_px > 0 and m.any():
        m = ndimage.binary_closing(m, np.ones((3, 3), bool), iterations=config.close_px) & R
    if config.min_area > 1 and m.any():
        lab, n = ndimage.label(m)
        sizes = np.bincount(lab.ravel())
        keep = sizes >= config.min_area
        keep[0] = False
        m = keep[lab]
    return m


__all__ = ["SegmentConfig", "difference_segmenter"]
