"""What real captures and real users do to a rendered frame: depth sensor models, hand-drawn masks,
and errors in the camera a capture app reports. Used by the ``hard`` preset (``presets.py``).

Each function takes the exact rendering and an ``rng`` and returns the degraded version; nothing is
modified in place. Depth: metres along camera z, 0 = no reading. World z up, metres, radians.
"""
from __future__ import annotations

import numpy as np
from scipy import ndimage

from gopi_geo.camera import Camera
from gopi_geo.transforms import axis_rotation

SENSORS = ("kinect_v1", "kinect_v2", "realsense", "phone_lidar")

# Kinect v1 (structured light): disparity quantised to 1/8 px of a 7.5 cm baseline, f = 580 px, range 0.5-4.5 m
KINECT1_FB = 0.075 * 580.0 * 8.0  # focal x baseline x subpixel steps: z = FB / round(FB / z)
KINECT1_RANGE = (0.5, 4.5)
# Kinect v2 (time of flight): noise grows linearly, pixels across a depth edge mix both surfaces
KINECT2_SIGMA = (0.0015, 0.0015)  # m + m per m
KINECT2_RANGE = (0.5, 4.5)
# RealSense D4xx (active stereo): sigma ~ 0.2% z^2, texture-less blobs without a reading
REALSENSE_SIGMA = 0.002  # m per m^2
REALSENSE_RANGE = (0.3, 6.0)
# phone LiDAR (ARKit): 256x192 depth upsampled to the image, about 1 cm noise, 5 m range
LIDAR_SIZE = (192, 256)  # rows, columns
LIDAR_SIGMA = 0.01  # m
LIDAR_RANGE = (0.2, 5.0)
EDGE_JUMP = 0.05  # relative depth jump between neighbours that makes a depth edge
GRAZING_COS = 0.12  # |cos(incidence)| below which structured light / stereo get no reading
DROPOUT = 0.01  # share of random missing pixels


def _edges(z: np.ndarray, width: int = 1) -> np.ndarray:
    """(H, W) bool: pixels within ``width`` of a relative depth jump > EDGE_JUMP to a neighbour."""
    e = np.zeros(z.shape, bool)
    for ax in (0, 1):
        a, b = np.take(z, range(0, z.shape[ax] - 1), ax), np.take(z, range(1, z.shape[ax]), ax)
        jump = (np.abs(a - b) > EDGE_JUMP * np.maximum(a, b)) & (a > 0) & (b > 0)
        sl = [slice(None)] * 2
        sl[ax] = slice(0, -1)
        e[tuple(sl)] |= jump
        sl[ax] = slice(1, None)
        e[tuple(sl)] |= jump
    return ndimage.binary_dilation(e, iterations=width - 1) if width > 1 else e


def _out_of_range(z: np.ndarray, rng_m: tuple) -> np.ndarray:
    return (z < rng_m[0]) | (z > rng_m[1])


def sensor_depth(depth: np.ndarray, incidence: np.ndarray, sensor: str, rng: np.random.Generator) -> np.ndarray:
    """The exact depth (H, W) seen through a ``sensor`` model (one of SENSORS), float32 metres."""
    z = depth.astype(np.float64)
    valid = z > 0
    H, W = z.shape
    if sensor == "kinect_v1":
        sig = 0.0012 + 0.0019 * (z - 0.4) ** 2
        out = z + rng.normal(0, 1, z.shape) * sig
        with np.errstate(divide="ignore"):
            out = np.where(out > 0, KINECT1_FB / np.maximum(np.round(KINECT1_FB / np.maximum(out, 1e-3)), 1), 0.0)
        bad = (incidence < GRAZING_COS) | _edges(z, 2) | _out_of_range(z, KINECT1_RANGE)
    elif sensor == "kinect_v2":
        out = z + rng.normal(0, 1, z.shape) * (KINECT2_SIGMA[0] + KINECT2_SIGMA[1] * z)
        edge = _edges(z, 1)  # flying pixels: a random mix of the pixel and its far neighbour
        far = ndimage.maximum_filter(z, size=3)
        mix = rng.uniform(0, 1, z.shape)
        out = np.where(edge, mix * out + (1 - mix) * far, out)
        bad = (incidence < 0.5 * GRAZING_COS) | _out_of_range(z, KINECT2_RANGE)
    elif sensor == "realsense":
        out = np.round((z + rng.normal(0, 1, z.shape) * REALSENSE_SIGMA * z ** 2) * 1000.0) / 1000.0
        blobs = ndimage.gaussian_filter(rng.normal(0, 1, (H // 8 + 1, W // 8 + 1)), 1.0)
        holes = np.kron(blobs > 1.6 * blobs.std(), np.ones((8, 8), bool))[:H, :W]
        bad = holes | (incidence < GRAZING_COS) | _edges(z, 1) | _out_of_range(z, REALSENSE_RANGE)
    elif sensor == "phone_lidar":
        rows = np.clip(((np.arange(LIDAR_SIZE[0]) + 0.5) * H / LIDAR_SIZE[0]).astype(int), 0, H - 1)
        cols = np.clip(((np.arange(LIDAR_SIZE[1]) + 0.5) * W / LIDAR_SIZE[1]).astype(int), 0, W - 1)
        low = ndimage.median_filter(z, size=3)[np.ix_(rows, cols)]
        low = low + rng.normal(0, LIDAR_SIGMA, low.shape)
        up_r = np.clip((np.arange(H) * LIDAR_SIZE[0] / H).astype(int), 0, LIDAR_SIZE[0] - 1)
        up_c = np.clip((np.arange(W) * LIDAR_SIZE[1] / W).astype(int), 0, LIDAR_SIZE[1] - 1)
        out = low[np.ix_(up_r, up_c)]  # nearest-neighbour upsampling, as apps do
        bad = _out_of_range(z, LIDAR_RANGE) | (out <= 0)  # misses stay misses (no reading where nothing was hit)
    else:
        raise ValueError(f"unknown sensor {sensor!r}; known: {', '.join(SENSORS)}")
    out[bad | ~valid | (rng.random(z.shape) < DROPOUT)] = 0.0
    return np.maximum(out, 0.0).astype(np.float32)


def rough_rect(box, image_size, rng: np.random.Generator, pad=(0.0, 0.3), tight_p: float = 0.25,
               tight=(0.02, 0.06)) -> tuple:
    """A hand-drawn rectangle around the instance's bounding box (u0, v0, u1, v1) (inclusive): each
    side padded by its own U(pad) share of the box side, and with probability ``tight_p`` one random
    side drawn U(tight) too tight (cutting into the object); clipped to the image (W, H)."""
    u0, v0, u1, v1 = box
    pu, pv = u1 - u0 + 1, v1 - v0 + 1
    p = rng.uniform(*pad, 4)
    if rng.random() < tight_p:
        p[int(rng.integers(4))] = -rng.uniform(*tight)
    W, H = image_size
    r = (np.floor(u0 - p[0] * pu), np.floor(v0 - p[2] * pv), np.ceil(u1 + p[1] * pu), np.ceil(v1 + p[3] * pv))
    return (int(np.clip(r[0], 0, W - 1)), int(np.clip(r[1], 0, H - 1)), int(np.clip(r[2], 0, W - 1)),
            int(np.clip(r[3], 0, H - 1)))


def tilted_camera(camera: Camera, pivot: np.ndarray, max_deg: float, rng: np.random.Generator) -> Camera:
    """``camera`` as a capture app with a gravity error reports it: its pose rotated by up to
    ``max_deg`` degrees about a random horizontal axis through ``pivot`` (3,) (the target's floor
    contact, so the reference pose stays valid there); same intrinsics."""
    a = rng.uniform(0, 2 * np.pi)
    axis = np.array([np.cos(a), np.sin(a), 0.0])
    ang = np.radians(rng.uniform(0, max_deg))
    R = axis_rotation(axis, np.sin(ang), np.cos(ang))
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = pivot - R @ pivot
    return Camera(camera.K, T @ camera.T_world_from_camera, camera.width, camera.height)


def reported_intrinsics(camera: Camera, focal_err: float, pp_err_px: float, rng: np.random.Generator) -> Camera:
    """``camera`` with the intrinsics a capture app reports: focal lengths off by up to ``focal_err``
    (relative, the same for fx and fy) and the principal point off by up to ``pp_err_px`` pixels."""
    K = camera.K.copy()
    s = 1.0 + rng.uniform(-focal_err, focal_err)
    K[0, 0] *= s
    K[1, 1] *= s
    K[0, 2] += rng.uniform(-pp_err_px, pp_err_px)
    K[1, 2] += rng.uniform(-pp_err_px, pp_err_px)
    return Camera(K, camera.T_world_from_camera, camera.width, camera.height)
