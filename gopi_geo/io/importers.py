"""Readers that turn real RGB-D captures into the arrays of a case (``gopi-geo import``).

Depth formats (``DEPTH_FORMATS``): "mm" (uint16 PNG millimetres, 0 = invalid), "tum" (uint16 PNG,
value / 5000 = metres, TUM RGB-D), "sunrgbd" (uint16 PNG of millimetres rotated left by 3 bits, SUN
RGB-D), "arkit" (low-resolution uint16 PNG millimetres such as 256x192, upsampled to the RGB size by
nearest neighbour), "npy" (float32 metres). Readings outside [MIN_DEPTH_M, MAX_DEPTH_M] are no
reading (0). Intrinsics: a 3x3 given by the caller, a SUN RGB-D ``intrinsics.txt`` (9 numbers, row
major), a JSON with fx, fy, cx, cy, a ``.npy`` 3x3, or an assumed horizontal field of view.
Camera pose: SUN RGB-D ``extrinsics/`` (gravity from the annotated tilt) or a camera-to-world pose
file (7-Scenes 4x4 text, TUM line, .npy); gravity from the depth itself is
``gopi_geo.geometry.gravity`` (this layer cannot import geometry).

Every reader returns what it assumed as a ``provenance`` dict, written to ``scene/import.json``.
Frames: OpenCV camera (x right, y down, z forward), depth in metres along camera z, world z up.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..camera import UPRIGHT_FROM_OPENCV, as_array, check_intrinsics
from ..config import MAX_DEPTH_M  # noqa: F401  (re-exported: farther readings are no reading)
from ..errors import GopiInputError
from ..validate import check_intrinsics as check_plausible_intrinsics
from .images import load_npy, open_image, read_depth_npy, read_mask, read_rgb
from .jsonio import read_json, write_json

DEPTH_FORMATS = ("mm", "tum", "sunrgbd", "arkit", "npy")
MIN_DEPTH_M = 0.1  # m, nearer readings are no reading: below every consumer depth sensor's minimum range
MM_PER_M = 1000.0  # "mm", "sunrgbd", "arkit": PNG value in millimetres
TUM_UNITS_PER_M = 5000.0  # TUM RGB-D depth PNGs: value / 5000 = metres
SUN_ROTATE_BITS = 3  # SUN RGB-D depth PNGs hold millimetres rotated left by 3 bits within 16 bits
WORD_BITS = 16  # bit width of the depth PNG word
WORD_MASK = 0xFFFF
ASPECT_TOL = 0.01  # relative difference of RGB and depth aspect ratios allowed when upsampling
ROTATION_TOL = 1e-2  # max |R^T R - I| of a pose file's rotation (text files hold rounded numbers)
# SUN RGB-D's axes (x right, y forward, z up) from OpenCV camera axes (x right, y down, z forward)
SUN_FROM_CV = UPRIGHT_FROM_OPENCV
IMPORT_RECORD = "import.json"  # written next to the case's scene files
_DEPTH_DECODING = {
    "mm": "metres = value / 1000",
    "tum": "metres = value / 5000",
    "sunrgbd": "mm = ((d >> 3) | (d << 13)) & 0xFFFF; metres = mm / 1000",
    "arkit": "metres = value / 1000, nearest-neighbour upsampled to the RGB size",
    "npy": "float32 metres as stored",
}


@dataclass(frozen=True, eq=False)
class RawFrame:
    """One imported RGB-D frame: rgb (H, W, 3) uint8; depth (H, W) float32 metres, 0 = no reading;
    K (3, 3) intrinsics for the RGB size; provenance: what was read and assumed (JSON-ready)."""

    rgb: np.ndarray
    depth: np.ndarray
    K: np.ndarray
    provenance: dict


# ----------------------------------------------------------------------------- depth
def sunrgbd_to_mm(raw: np.ndarray) -> np.ndarray:
    """SUN RGB-D depth words (uint16, any shape) -> millimetres (uint16): a 3-bit right rotation."""
    d = np.asarray(raw).astype(np.uint32)
    return (((d >> SUN_ROTATE_BITS) | (d << (WORD_BITS - SUN_ROTATE_BITS))) & WORD_MASK).astype(np.uint16)


def mm_to_sunrgbd(mm: np.ndarray) -> np.ndarray:
    """Millimetres (uint16, any shape) -> SUN RGB-D depth words: the inverse of ``sunrgbd_to_mm``."""
    d = np.asarray(mm).astype(np.uint32)
    return (((d << SUN_ROTATE_BITS) | (d >> (WORD_BITS - SUN_ROTATE_BITS))) & WORD_MASK).astype(np.uint16)


def clip_depth_range(depth: np.ndarray) -> np.ndarray:
    """Copy of (H, W) metres with NaN, inf and readings outside [MIN_DEPTH_M, MAX_DEPTH_M] set to 0."""
    d = np.array(depth, dtype=np.float32)
    bad = ~np.isfinite(d) | (d < MIN_DEPTH_M) | (d > MAX_DEPTH_M)
    d[bad] = 0.0
    return d


def decode_depth(raw: np.ndarray, depth_format: str) -> np.ndarray:
    """Raw depth (H, W) (uint16 words, or float metres for "npy") -> float32 metres, range-clipped."""
    check_depth_format(depth_format)
    a = np.asarray(raw)
    if depth_format == "npy":
        return clip_depth_range(a.astype(np.float32))
    if depth_format == "sunrgbd":
        a = sunrgbd_to_mm(a)
    scale = TUM_UNITS_PER_M if depth_format == "tum" else MM_PER_M
    return clip_depth_range(a.astype(np.float64) / scale)


def upsample_nearest(a: np.ndarray, height: int, width: int) -> np.ndarray:
    """(h, w) array -> (height, width) by nearest neighbour (output pixel centre mapped into the
    input; an integer factor replicates each input pixel factor x factor times)."""
    a = np.asarray(a)
    h, w = a.shape[:2]
    rows = np.minimum(((np.arange(height) + 0.5) * h / height).astype(np.int64), h - 1)
    cols = np.minimum(((np.arange(width) + 0.5) * w / width).astype(np.int64), w - 1)
    return a[rows[:, None], cols[None, :]]


def check_depth_format(depth_format: str) -> str:
    """``depth_format`` if it is one of DEPTH_FORMATS, else GopiInputError naming --depth-format."""
    if depth_format not in DEPTH_FORMATS:
        raise GopiInputError("--depth-format", f"must be one of {', '.join(DEPTH_FORMATS)}, got {depth_format!r}")
    return depth_format


def read_raw_depth(path, depth_format: str) -> np.ndarray:
    """The stored depth of ``path``: (H, W) uint16 for PNG formats, float32 for "npy"."""
    check_depth_format(depth_format)
    if depth_format == "npy":
        return read_depth_npy(path)
    im = open_image(path)
    if not im.mode.startswith("I;16") and im.mode != "I":
        raise GopiInputError(str(path), f"depth format {depth_format!r} needs a 16-bit PNG, got mode {im.mode}")
    a = np.asarray(im)
    if a.min(initial=0) < 0 or a.max(initial=0) > WORD_MASK:
        raise GopiInputError(str(path), "depth values do not fit 16 bits")
    return a.astype(np.uint16)


# ----------------------------------------------------------------------------- intrinsics
def intrinsics_from_values(fx: float, fy: float, cx: float, cy: float, name: str = "K") -> np.ndarray:
    """(3, 3) pinhole matrix from focal lengths and principal point (pixels)."""
    return check_intrinsics([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]], name)


def parse_numbers(text: str, n: int, name: str) -> list[float]:
    """``n`` numbers separated by commas or whitespace (a command-line value like "fx,fy,cx,cy")."""
    parts = [p for p in re.split(r"[,\s]+", str(text).strip()) if p]
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        raise GopiInputError(name, f"expected {n} numbers separated by commas, got {text!r}") from None
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise GopiInputError(name, f"expected {n} finite numbers, got {text!r}")
    return vals


def _text_numbers(path: Path) -> np.ndarray:
    if not path.is_file():
        raise GopiInputError(str(path), "file is missing")
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise GopiInputError(str(path), f"cannot be read ({exc})") from None
    try:
        return np.array([float(p) for p in re.split(r"[,\s]+", text.strip()) if p], dtype=np.float64)
    except ValueError:
        raise GopiInputError(str(path), "expected numbers separated by spaces or commas") from None


def _npy(path: Path, shape: tuple) -> np.ndarray:
    return as_array(load_npy(path), str(path), shape)


def read_intrinsics(path) -> tuple[np.ndarray, dict]:
    """K (3, 3) from a file: ``.txt`` 9 numbers row-major (SUN RGB-D intrinsics.txt), ``.json`` with
    fx, fy, cx, cy, or ``.npy`` 3x3. Returns (K, provenance)."""
    path = Path(path)
    if path.suffix == ".json":
        d = read_json(path)
        missing = [k for k in ("fx", "fy", "cx", "cy") if k not in d]
        if missing:
            raise GopiInputError(str(path), f"intrinsics JSON needs fx, fy, cx, cy; missing {', '.join(missing)}")
        try:
            vals = [float(d[k]) for k in ("fx", "fy", "cx", "cy")]
        except (TypeError, ValueError):
            raise GopiInputError(str(path), "fx, fy, cx, cy must be numbers") from None
        return intrinsics_from_values(*vals, name=str(path)), {"source": "json fx/fy/cx/cy", "file": str(path)}
    if path.suffix == ".npy":
        return check_intrinsics(_npy(path, (3, 3)), str(path)), {"source": "npy 3x3", "file": str(path)}
    v = _text_numbers(path)
    if len(v) != 9:
        raise GopiInputError(str(path), f"expected 9 numbers (a 3x3 matrix, row-major), got {len(v)}")
    return check_intrinsics(v.reshape(3, 3), str(path)), {"source": "text 3x3 row-major (SUN RGB-D style)",
                                                           "file": str(path)}


def hfov_intrinsics(hfov_deg: float, width: int, height: int) -> np.ndarray:
    """K (3, 3) of an assumed horizontal field of view: square pixels, principal point at the centre."""
    if not 0.0 < float(hfov_deg) < 180.0:
        raise GopiInputError("--hfov", f"must be in (0, 180) degrees, got {hfov_deg}")
    f = (width / 2.0) / math.tan(math.radians(hfov_deg) / 2.0)
    return intrinsics_from_values(f, f, (width - 1) / 2.0, (height - 1) / 2.0)


def scale_intrinsics(K: np.ndarray, sx: float, sy: float) -> np.ndarray:
    """K (3, 3) for an image resized by (sx, sy): focal lengths scale, the principal point maps by
    pixel centres (c' = (c + 0.5) s - 0.5)."""
    K = check_intrinsics(K)
    return intrinsics_from_values(K[0, 0] * sx, K[1, 1] * sy, (K[0, 2] + 0.5) * sx - 0.5, (K[1, 2] + 0.5) * sy - 0.5)


# ----------------------------------------------------------------------------- camera pose
def nearest_rotation(R, name: str) -> np.ndarray:
    """The rotation nearest to a (3, 3) matrix of rounded numbers (SVD); GopiInputError if it is not
    within ROTATION_TOL of orthonormal with det +1."""
    R = as_array(R, name, (3, 3))
    if np.abs(R.T @ R - np.eye(3)).max() > ROTATION_TOL or np.linalg.det(R) <= 0:
        raise GopiInputError(name, "the 3x3 block is not a rotation (orthonormal, det +1)")
    u, _, vt = np.linalg.svd(R)
    return u @ vt


def read_sunrgbd_extrinsics(path) -> tuple[np.ndarray, dict]:
    """SUN RGB-D tilt Rtilt (3, 3) from a 3x4 extrinsics file, or from an ``extrinsics/`` folder (its
    last .txt by name: the latest annotation). Returns (Rtilt, provenance)."""
    path = Path(path)
    if path.is_dir():
        files = sorted(path.glob("*.txt"))
        if not files:
            raise GopiInputError(str(path), "extrinsics folder has no .txt file")
        path = files[-1]
    v = _text_numbers(path)
    if len(v) != 12:
        raise GopiInputError(str(path), f"expected a 3x4 matrix (12 numbers), got {len(v)}")
    return nearest_rotation(v.reshape(3, 4)[:, :3], str(path)), {"file": str(path)}


def pose_from_sunrgbd(Rtilt: np.ndarray) -> np.ndarray:
    """T_world_from_camera (4, 4) from SUN RGB-D's tilt: world = Rtilt @ SUN_FROM_CV @ camera, so
    world z is up (gravity -z) and world y the camera's forward direction made horizontal. SUN
    extrinsics hold no position: the camera is at the world origin."""
    T = np.eye(4)
    T[:3, :3] = nearest_rotation(Rtilt, "Rtilt") @ SUN_FROM_CV
    return T


def _quat_matrix(qx: float, qy: float, qz: float, qw: float, name: str) -> np.ndarray:
    q = np.array([qw, qx, qy, qz])
    n = np.linalg.norm(q)
    if n == 0:
        raise GopiInputError(name, "quaternion is zero")
    w, x, y, z = q / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def read_pose(path) -> tuple[np.ndarray, dict]:
    """A camera-to-world pose T (4, 4): ``.npy`` 4x4, or text with 16 numbers (7-Scenes 4x4), 12 (3x4),
    8 (one TUM line: timestamp tx ty tz qx qy qz qw) or 7 (tx ty tz qx qy qz qw). The world frame is
    taken as it is: it must have z up (7-Scenes poses do not: their world is not gravity-aligned).
    Returns (T, provenance)."""
    path = Path(path)
    T = np.eye(4)
    if path.suffix == ".npy":
        A, kind = _npy(path, (4, 4)), "npy 4x4"
        T[:3] = A[:3]
    else:
        v = _text_numbers(path)
        if len(v) in (16, 12):
            T[:3] = v.reshape(-1, 4)[:3]
            kind = "text 4x4 (7-Scenes style)" if len(v) == 16 else "text 3x4"
        elif len(v) in (8, 7):
            t, q = v[-7:-4], v[-4:]
            T[:3, :3], T[:3, 3] = _quat_matrix(*q, str(path)), t
            kind = "TUM line (tx ty tz qx qy qz qw)"
        else:
            raise GopiInputError(str(path), f"expected one pose (16, 12, 8 or 7 numbers), got {len(v)}")
    T[:3, :3] = nearest_rotation(T[:3, :3], str(path))
    return T, {"file": str(path), "kind": kind}


# ----------------------------------------------------------------------------- mask
def mask_from_rect(rect, width: int, height: int, name: str = "--mask") -> np.ndarray:
    """(H, W) bool mask of the rectangle (x0, y0, x1, y1), inclusive pixel indices."""
    x0, y0, x1, y1 = (round(float(v)) for v in rect)
    if not (0 <= x0 <= x1 < width and 0 <= y0 <= y1 < height):
        raise GopiInputError(name, f"rectangle {x0},{y0},{x1},{y1} must satisfy 0 <= x0 <= x1 < {width} "
                                   f"and 0 <= y0 <= y1 < {height}")
    m = np.zeros((height, width), bool)
    m[y0:y1 + 1, x0:x1 + 1] = True
    return m


def read_mask_png(path, width: int, height: int) -> np.ndarray:
    """(H, W) bool mask from a PNG of the RGB's size (nonzero = inside)."""
    m = read_mask(path)
    if m.shape != (height, width):
        raise GopiInputError(str(path), f"mask is {m.shape[1]}x{m.shape[0]}, the RGB is {width}x{height}")
    return m


# ----------------------------------------------------------------------------- frame
def read_frame(rgb_path, depth_path, depth_format: str, K=None, intrinsics_path=None, hfov_deg=None,
               k_for: str = "auto") -> RawFrame:
    """Read an RGB image and its depth into a RawFrame at the RGB size.

    Exactly one of K (3, 3), intrinsics_path or hfov_deg (an assumed horizontal field of view of the
    RGB). k_for says which image a given K describes when depth and RGB sizes differ (only "arkit"
    allows that): "rgb", "depth", or "auto" (the one whose size is nearer to twice the principal point).
    """
    check_depth_format(depth_format)
    if sum(x is not None for x in (K, intrinsics_path, hfov_deg)) != 1:
        raise GopiInputError("--intrinsics", "give exactly one of --intrinsics FILE, --K fx,fy,cx,cy or --hfov DEG")
    if k_for not in ("auto", "rgb", "depth"):
        raise GopiInputError("k_for", f"must be 'auto', 'rgb' or 'depth', got {k_for!r}")
    rgb = read_rgb(rgb_path)
    H, W = rgb.shape[:2]
    raw = read_raw_depth(depth_path, depth_format)
    h, w = raw.shape
    depth = decode_depth(raw, depth_format)
    n_range = int(((depth == 0) & (np.asarray(raw) > 0)).sum())
    dprov = {"file": str(depth_path), "format": depth_format, "decoding": _DEPTH_DECODING[depth_format],
             "valid_range_m": [MIN_DEPTH_M, MAX_DEPTH_M], "out_of_range_pixels": n_range, "stored_size": [w, h]}
    if (h, w) != (H, W):
        if depth_format != "arkit":
            raise GopiInputError(str(depth_path), f"depth is {w}x{h}, the RGB is {W}x{H} "
                                                  "(only --depth-format arkit is upsampled)")
        if abs((W / H) / (w / h) - 1.0) > ASPECT_TOL:
            raise GopiInputError(str(depth_path), f"depth {w}x{h} and RGB {W}x{H} have different aspect ratios")
        depth = upsample_nearest(depth, H, W)
        dprov["upsampled"] = f"nearest neighbour {w}x{h} -> {W}x{H}"
    dprov["valid_fraction"] = round(float((depth > 0).mean()), 4)
    if hfov_deg is not None:
        Kr = hfov_intrinsics(hfov_deg, W, H)
        kprov = {"source": f"ASSUMED horizontal field of view {float(hfov_deg):g} deg, principal point at the centre"}
    else:
        if intrinsics_path is not None:
            Kr, kprov = read_intrinsics(intrinsics_path)
        else:
            Kr, kprov = check_intrinsics(K, "--K"), {"source": "given fx, fy, cx, cy"}
        if (h, w) != (H, W):
            near_depth = abs(2 * (Kr[0, 2] + 0.5) - w) < abs(2 * (Kr[0, 2] + 0.5) - W)
            if k_for == "depth" or (k_for == "auto" and near_depth):
                Kr = scale_intrinsics(Kr, W / w, H / h)
                kprov["scaled"] = f"given for the {w}x{h} depth, scaled to the {W}x{H} RGB"
    # plausible for the image, as the case reader will demand (a 1e-9 degree field of view, a
    # principal point 50,000 px off): refused here, naming the option that gave K
    k_field = "--hfov" if hfov_deg is not None else (str(intrinsics_path) if intrinsics_path is not None else "--K")
    check_plausible_intrinsics(Kr, W, H, k_field)
    kprov["K"] = Kr.tolist()
    prov = {"rgb": {"file": str(rgb_path), "size": [W, H]}, "depth": dprov, "intrinsics": kprov}
    return RawFrame(rgb, depth, Kr, prov)


def write_import_record(case_dir, provenance: dict) -> Path:
    """Write ``provenance`` to CASE/scene/import.json (an addition to the case format)."""
    path = Path(case_dir) / "scene" / IMPORT_RECORD
    write_json(provenance, path)
    return path
