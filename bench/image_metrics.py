"""Metrics of the image stage (the benchmark knows the truth, so two beyond the paper's).

- ``mask_iou``: IoU of two (H, W) bool masks; Proj-Gen IoU is the generated furniture mask against
  the projection mask (the paper), projection-vs-truth IoU the projection at the predicted pose
  against the true object's visible mask (``reference_object_mask.png``).
- ``psnr_in`` / ``ssim_in``: PSNR (dB, peak 255) and SSIM (Gaussian window sigma 1.5, the usual
  constants, on the luminance) of a picture against the unmasked original (``reference_rgb.png``),
  over the pixels of M only.
``measure_image`` gathers all of them for one case and one generated picture.
"""
from __future__ import annotations

import numpy as np
from scipy import ndimage

from gopi_geo.errors import GopiInputError

SSIM_SIGMA = 1.5
C1, C2 = (0.01 * 255) ** 2, (0.03 * 255) ** 2


def mask_iou(a: np.ndarray, b: np.ndarray) -> float:
    """|a ∩ b| / |a ∪ b| of two (H, W) bool masks; 1.0 when both are empty."""
    A, B = np.asarray(a, bool), np.asarray(b, bool)
    if A.shape != B.shape:
        raise GopiInputError("mask", f"shapes differ: {A.shape} and {B.shape}")
    union = int((A | B).sum())
    return 1.0 if union == 0 else float((A & B).sum()) / union


def _region(mask, shape) -> np.ndarray:
    M = np.asarray(mask, bool)
    if M.shape != shape[:2]:
        raise GopiInputError("mask", f"shape {M.shape} does not match the images' {shape[:2]}")
    if not M.any():
        raise GopiInputError("mask", "is empty: no pixel to measure")
    return M


def psnr_in(image: np.ndarray, truth: np.ndarray, mask: np.ndarray) -> float:
    """PSNR (dB, peak 255) of ``image`` against ``truth`` (H, W, 3) uint8 over the pixels of ``mask``
    (H, W) bool; inf when they are equal there."""
    a, b = np.asarray(image), np.asarray(truth)
    if a.shape != b.shape:
        raise GopiInputError("image", f"shape {a.shape} does not match the truth's {b.shape}")
    M = _region(mask, a.shape)
    mse = float(((a[M].astype(np.float64) - b[M]) ** 2).mean())
    return float("inf") if mse == 0 else 10.0 * np.log10(255.0 ** 2 / mse)


def _luma(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, np.float64)
    return x @ np.array([0.299, 0.587, 0.114]) if x.ndim == 3 else x


def ssim_map(image: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """(H, W) SSIM of the luminance of two (H, W, 3) uint8 pictures (Gaussian window, sigma 1.5 px)."""
    x, y = _luma(image), _luma(truth)
    g = lambda a: ndimage.gaussian_filter(a, SSIM_SIGMA, mode="reflect", truncate=3.5)  # noqa: E731
    mx, my = g(x), g(y)
    sxx, syy, sxy = g(x * x) - mx * mx, g(y * y) - my * my, g(x * y) - mx * my
    return ((2 * mx * my + C1) * (2 * sxy + C2)) / ((mx * mx + my * my + C1) * (sxx + syy + C2))


def ssim_in(image: np.ndarray, truth: np.ndarray, mask: np.ndarray) -> float:
    """Mean SSIM of ``image`` against ``truth`` (H, W, 3) uint8 over the pixels of ``mask`` (H, W) bool."""
    a = np.asarray(image)
    if a.shape != np.asarray(truth).shape:
        raise GopiInputError("image", f"shape {a.shape} does not match the truth's {np.asarray(truth).shape}")
    M = _region(mask, a.shape)
    # the map inside M only needs M's box grown by the window's reach (truncate 3.5 sigma): same values
    r = int(np.ceil(3.5 * SSIM_SIGMA)) + 1
    rows, cols = np.flatnonzero(M.any(1)), np.flatnonzero(M.any(0))
    v0, v1 = max(rows[0] - r, 0), min(rows[-1] + r + 1, M.shape[0])
    u0, u1 = max(cols[0] - r, 0), min(cols[-1] + r + 1, M.shape[1])
    win = (slice(v0, v1), slice(u0, u1))
    return float(ssim_map(a[win], np.asarray(truth)[win])[M[win]].mean())


def measure_image(generated, scene_mask: np.ndarray, truth_rgb: np.ndarray, truth_mask: np.ndarray,
                  segmenter=None) -> dict:
    """The image metrics of one GeneratedImage: proj_gen_iou (its own mask vs the projection),
    proj_gen_iou_seg (the ``segmenter(image, background, region)`` mask vs the projection; default
    ``difference_segmenter``), proj_truth_iou (projection vs the true visible mask), psnr / ssim of the
    picture and of its background (the fill alone) against the original inside M."""
    from gopi_geo.generate.segment import difference_segmenter

    seg = segmenter or difference_segmenter
    pr = generated.bundle.projection
    out = {"proj_gen_iou": mask_iou(generated.mask, pr.mask),
           "proj_truth_iou": mask_iou(pr.mask, truth_mask),
           "projection_pixels": int(pr.mask.sum()), "truth_pixels": int(np.asarray(truth_mask, bool).sum()),
           "psnr": psnr_in(generated.image, truth_rgb, scene_mask), "ssim": ssim_in(generated.image, truth_rgb, scene_mask)}
    if generated.background is not None:
        m = seg(generated.image, generated.background, generated.bundle.generation_mask)
        out["proj_gen_iou_seg"] = mask_iou(m, pr.mask)
        out["psnr_fill"] = psnr_in(generated.background, truth_rgb, scene_mask)
        out["ssim_fill"] = ssim_in(generated.background, truth_rgb, scene_mask)
    return out


def masked_input_scores(scene, truth_rgb: np.ndarray) -> dict:
    """PSNR / SSIM of the masked input itself (black inside M) against the original inside M: the floor
    every generator must beat."""
    return {"psnr": psnr_in(scene.rgb, truth_rgb, scene.mask), "ssim": ssim_in(scene.rgb, truth_rgb, scene.mask)}


__all__ = ["mask_iou", "psnr_in", "ssim_map", "ssim_in", "measure_image", "masked_input_scores"]
