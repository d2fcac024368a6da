"""PNG / NPY image readers and writers for RGB, depth and masks (Pillow)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image, UnidentifiedImageError

from ..errors import GopiInputError

_DEPTH_MODES = ("I;16", "I;16B", "I;16L", "I;16N")


def open_image(path) -> Image.Image:
    """The decoded Pillow image at ``path``; GopiInputError naming it when missing or unreadable."""
    path = Path(path)
    if not path.is_file():
        raise GopiInputError(str(path), "file is missing")
    try:
        im = Image.open(path)
        im.load()
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError) as exc:
        raise GopiInputError(str(path), f"unreadable or truncated image ({exc})") from None
    return im


def read_rgb(path) -> np.ndarray:
    """Read an image as (H, W, 3) uint8 RGB (grey and RGBA are converted)."""
    im = open_image(path)
    if im.mode not in ("RGB", "RGBA", "L", "P"):
        raise GopiInputError(str(path), f"expected an 8-bit RGB image, got mode {im.mode}")
    return np.asarray(im.convert("RGB"), dtype=np.uint8).copy()


def read_mask(path) -> np.ndarray:
    """Read a mask image as (H, W) bool: nonzero (any channel) = True."""
    a = np.asarray(open_image(path))
    return (a.reshape(a.shape[0], a.shape[1], -1) != 0).any(-1)


def read_depth(path) -> np.ndarray:
    """Read depth as (H, W) float32 metres: a uint16 millimetre PNG, or a float32 metre .npy.

    0, NaN and inf are invalid pixels (kept as they are, not errors).
    """
    path = Path(path)
    if path.suffix == ".npy":
        return read_depth_npy(path)
    im = open_image(path)
    if im.mode not in _DEPTH_MODES:
        raise GopiInputError(str(path), f"depth PNG must be 16-bit (uint16 millimetres), got mode {im.mode}")
    return np.asarray(im, dtype=np.uint16).astype(np.float32) / 1000.0


def load_npy(path) -> np.ndarray:
    """The array in the .npy file ``path`` (no pickles); GopiInputError naming it when missing or unreadable."""
    path = Path(path)
    if not path.is_file():
        raise GopiInputError(str(path), "file is missing")
    try:
        return np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError) as exc:
        raise GopiInputError(str(path), f"unreadable or truncated .npy ({exc})") from None


def read_depth_npy(path) -> np.ndarray:
    """Read a (H, W) float .npy of metres as float32; GopiInputError naming the file otherwise."""
    a = load_npy(path)
    if a.ndim != 2 or not np.issubdtype(a.dtype, np.floating):
        raise GopiInputError(str(path), f"expected a 2-D float array of metres, got {a.dtype} {a.shape}")
    return a.astype(np.float32)


def write_rgb(rgb: np.ndarray, path) -> None:
    """Write (H, W, 3) uint8 as PNG."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.ascontiguousarray(rgb, dtype=np.uint8)).save(path)


def write_mask(mask: np.ndarray, path) -> None:
    """Write an (H, W) bool mask as an 8-bit PNG (255 = True)."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.asarray(mask, dtype=bool).astype(np.uint8) * 255).save(path)


def write_depth(depth: np.ndarray, path) -> None:
    """Write (H, W) metres: ``.png`` as uint16 millimetres (invalid -> 0, clipped at 65.535 m), ``.npy`` as float32."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    d = np.asarray(depth, dtype=np.float32)
    if path.suffix == ".npy":
        np.save(path, d)
        return
    d = np.where(np.isfinite(d) & (d > 0), d, 0.0)
    mm = np.clip(np.round(d * 1000.0), 0, 65535).astype(np.uint16)
    Image.fromarray(mm).save(path)
