"""What real captures and real users do to a rendered frame: depth sensor models, hand-drawn masks,
and errors in the camera a capture app reports. Used by the ``hard`` preset (``presets.py``).

Each function takes the exact rendering and an ``rng`` and returns the degraded version; nothing is
modified in place. Depth: metres along camera z, 0 = no reading. World z up, metres, radians.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from gopi_geo.camera import Camera
from gopi_geo.transforms import axis_rotation

SENSORS = ("kinect_v1", "kinect_v2", "realsense", "phone_lidar")

@dataclass(frozen=True)
class SensorModels:
    """The depth sensor models' parameters (a GeneratorConfig field, so they are in every manifest)."""

    kinect1_fb: float = 0.075 * 580.0 * 8.0  # Kinect v1: baseline 7.5 cm x f 580 px x 1/8-px steps: z = FB / round(FB / z)
    kinect1_range: tuple = (0.5, 4.5)  # m
    kinect1_sigma: tuple = (0.0012, 0.0019)  # m + m per (z - 0.4 m)^2 (structured-light noise)
    kinect2_sigma: tuple = (0.0015, 0.0015)  # Kinect v2 (time of flight): m + m per m
    kinect2_range: tuple = (0.5, 4.5)  # m
    realsense_sigma: float = 0.002  # RealSense D4xx (active stereo): m per m^2
    realsense_range: tuple = (0.3, 6.0)  # m
    realsense_blob: int = 8  # px, size of the texture-less hole blobs
    realsense_blob_sd: float = 1.6  # blobs where the smoothed noise exceeds this many of its sd
    lidar_size: tuple = (192, 256)  # phone LiDAR (ARKit) depth map, rows x columns
    lidar_sigma: float = 0.01  # m
    lidar_range: tuple = (0.2, 5.0)  # m
    edge_jump: float = 0.05  # relative depth jump between neighbours that makes a depth edge
    grazing_cos: float = 0.12  # |cos(incidence)| below which structured light / stereo get no reading
    dropout: float = 0.01  # share of random missing pixels


def _edges(z: np.ndarray, jump_rel: float, width: int = 1) -> np.ndarray:
    """(H, W) bool: pixels within ``width`` of a relative depth jump > ``jump_rel`` to a neighbour."""
    e = np.zeros(z.shape, bool)
    for ax in (0, 1):
        a, b = np.take(z, range(0, z.shape[ax] - 1), ax), np.take(z, range(1, z.shape[ax]), ax)
        jump = (np.abs(a - b) > jump_rel * np.maximum(a, b)) & (a > 0) & (b > 0)
        sl = [slice(None)] * 2
        sl[ax] = slice(0, -1)
        e[tuple(sl)] |= jump
        sl[ax] = slice(1, None)
        e[tuple(sl)] |= jump
    return ndimage.binary_dilation(e, iterations=width - 1) if width > 1 else e


def _out_of_range(z: np.ndarray, rng_m: tuple) -> np.ndarray:
    return (z < rng_m[0]) | (z > rng_m[1])


def sensor_depth(depth: np.ndarray, incidence: np.ndarray, sensor: str, rng: np.random.Generator,
                 models: SensorModels = SensorModels()) -> np.ndarray:
    """The exact depth (H, W) seen through a ``sensor`` model (one of SENSORS), float32 metres."""
    m = models
    z = depth.astype(np.float64)
    valid = z > 0
    H, W = z.shape
    if sensor == "kinect_v1":
        sig = m.kinect1_sigma[0] + m.kinect1_sigma[1] * (z - 0.4) ** 2
        out = z + rng.normal(0, 1, z.shape) * sig
        with np.errstate(divide="ignore"):
            out = np.where(out > 0, m.kinect1_fb / np.maximum(np.round(m.kinect1_fb / np.maximum(out, 1e-3)), 1), 0.0)
        bad = (incidence < m.grazing_cos) | _edges(z, m.edge_jump, 2) | _out_of_range(z, m.kinect1_range)
    elif sensor == "kinect_v2":
        out = z + rng.normal(0, 1, z.shape) * (m.kinect2_sigma[0] + m.kinect2_sigma[1] * z)
        edge = _edges(z, m.edge_jump, 1)  # flying pixels: a random mix of the pixel and its far neighbour
        far = ndimage.maximum_filter(z, size=3)
        mix = rng.uniform(0, 1, z.shape)
        out = np.where(edge, mix * out + (1 - mix) * far, out)
        bad = (incidence < 0.5 * m.grazing_cos) | _out_of_range(z, m.kinect2_range)
    elif sensor == "realsense":
        out = np.round((z + rng.normal(0, 1, z.shape) * m.realsense_sigma * z ** 2) * 1000.0) / 1000.0
        b = m.realsense_blob
        blobs = ndimage.gaussian_filter(rng.normal(0, 1, (H // b + 1, W // b + 1)), 1.0)
        holes = np.kron(blobs > m.realsense_blob_sd * blobs.std(), np.ones((b, b), bool))[:H, :W]
        bad = holes | (incidence < m.grazing_cos) | _edges(z, m.edge_jump, 1) | _out_of_range(z, m.realsense_range)
    elif sensor == "phone_lidar":
        rows = np.clip(((np.arange(m.lidar_size[0]) + 0.5) * H / m.lidar_size[0]).astype(int), 0, H - 1)
        cols = np.clip(((np.arange(m.lidar_size[1]) + 0.5) * W / m.lidar_size[1]).astype(int), 0, W - 1)
        low = ndimage.median_filter(z, size=3)[np.ix_(rows, cols)]
        low = low + rng.normal(0, m.lidar_sigma, low.shape)
        up_r = np.clip((np.arange(H) * m.lidar_size[0] / H).astype(int), 0, m.lidar_size[0] - 1)
        up_c = np.clip((np.arange(W) * m.lidar_size[1] / W).astype(int), 0, m.lidar_size[1] - 1)
        out = low[np.ix_(up_r, up_c)]  # nearest-neighbour upsampling, as apps do
        bad = _out_of_range(z, m.lidar_range) | (out <= 0)  # misses stay misses (no reading where nothing was hit)
    else:
        raise ValueError(f"unknown sensor {sensor!r}; known: {', '.join(SENSORS)}")
    out[bad | ~valid | (rng.random(z.shape) < m.dropout)] = 0.0
    return np.maximum(out, 0.0).astype(np.float32)


def rough_rect(box, image_size, rng: np.random.Generator, pad: tuple, tight_p: float, tight: tuple) -> tuple:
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
