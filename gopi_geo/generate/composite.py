"""The ``composite`` generator: the embedded default, no learned model, instant.

1. the geometry-aligned projection of the posed furniture (``geometry.render``: occluded by the
   observed scene);
2. the hole of M filled from its surroundings (``fill.harmonic_fill``): the background;
3. the furniture's colours matched to the scene's lighting around M: per channel, the ratio of the
   mean colour of a ring of observed pixels around M to the furniture's mean colour, raised to
   ``light_strength`` and clipped (a partial white balance and brightness match, not a repaint);
4. a soft contact shadow under floor furniture: the footprint rectangle on the floor, spread by
   ``shadow_spread`` of its size, drawn with the scene camera (hidden by observed geometry in front),
   blurred and multiplied into the background inside the generation mask;
5. the lit furniture pasted over it. The mask is the projection's visible pixels. Outside the
   generation mask the picture is the scene as observed.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from ..geometry.render import RenderConfig, splat_zbuffer
from ..geometry.projection import visibility_at
from ..types import FurniturePrior, SceneObservation
from .base import GeneratedImage, pose_of
from .bundle import build_bundle
from .fill import harmonic_fill


@dataclass(frozen=True)
class CompositeConfig:
    """``composite``: lighting, shadow and fill."""

    render: RenderConfig = field(default_factory=RenderConfig)
    ring_px: int = 12  # px, width of the ring of observed pixels around M whose colour sets the lighting
    light_strength: float = 0.25  # exponent of the (ring / furniture) colour ratio: 0 = the views' colours as they are
    light_clip: tuple = (0.75, 1.33)  # the per-channel gain's range
    shadow_opacity: float = 0.45  # darkening right under the furniture (0 = no shadow)
    shadow_spread: float = 0.25  # the shadow reaches this share of the footprint's larger side beyond it
    shadow_step: float = 0.02  # m, grid of the shadow's floor samples
    shadow_blur_px: float = 2.0  # px, Gaussian blur of the drawn shadow
    shadow_fade_px: float = 8.0  # px, the shadow fades to 0 at the generation mask's border over this distance
    fill_iterations: int = 40  # Jacobi steps of the harmonic fill


def light_gain(scene: SceneObservation, colors: np.ndarray, config: CompositeConfig = CompositeConfig()) -> np.ndarray:
    """(3,) per-channel gain for the furniture's colours (N, 3) uint8: (mean ring colour / mean furniture
    colour) ** light_strength, clipped to light_clip; ones when the ring or the colours are empty."""
    M = scene.mask
    ring = ndimage.binary_dilation(M, iterations=int(config.ring_px)) & ~M & (scene.depth > 0)
    if not ring.any() or len(colors) == 0 or config.light_strength == 0:
        return np.ones(3)
    ring_c = scene.rgb[ring].astype(np.float64).mean(0) + 1.0
    furn_c = np.asarray(colors, np.float64).mean(0) + 1.0
    return np.clip((ring_c / furn_c) ** config.light_strength, *config.light_clip)


def contact_shadow(scene: SceneObservation, furniture: FurniturePrior, pose, scale: float = 1.0,
                   config: CompositeConfig = CompositeConfig()) -> np.ndarray:
    """(H, W) float in [0, 1]: the contact shadow's strength at each pixel (0 for ceiling furniture):
    1 under the footprint, falling as exp(-(d / spread)^2) with the distance d beyond it, drawn on the
    floor plane of the pose (its z) with the scene camera, hidden where observed geometry is nearer."""
    cam = scene.camera
    H, W = cam.height, cam.width
    if furniture.support != "floor" or config.shadow_opacity <= 0:
        return np.zeros((H, W))
    lo, hi = furniture.bounds[:, :2] * float(scale)
    spread = config.shadow_spread * float(np.max(hi - lo)) + 1e-6
    step = config.shadow_step
    xs = np.arange(lo[0] - 2 * spread, hi[0] + 2 * spread + step / 2, step)
    ys = np.arange(lo[1] - 2 * spread, hi[1] + 2 * spread + step / 2, step)
    X, Y = np.meshgrid(xs, ys)
    dx = np.maximum(np.maximum(lo[0] - X, X - hi[0]), 0)
    dy = np.maximum(np.maximum(lo[1] - Y, Y - hi[1]), 0)
    w = np.exp(-(np.hypot(dx, dy) / spread) ** 2).ravel()
    T = pose.matrix
    P = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], 1) @ T[:3, :3].T + T[:3, 3] + [0, 0, 0.005]
    index, depth = splat_zbuffer(cam, P, step, RenderConfig(splat_scale=1.5))
    drawn = index >= 0
    flat = np.flatnonzero(drawn)
    vis = np.zeros(H * W, bool)
    vis[flat] = visibility_at(flat, depth.reshape(-1)[flat], np.ones(len(flat), bool), scene.depth, scene.mask,
                              config.render.zbuffer_eps)
    s = np.zeros(H * W)
    s[vis] = w[index.reshape(-1)[vis]]
    s = s.reshape(H, W)
    if config.shadow_blur_px > 0:
        s = ndimage.gaussian_filter(s, config.shadow_blur_px)
    return np.clip(s, 0.0, 1.0)


def composite(scene: SceneObservation, placement, furniture: FurniturePrior, *, scale: float = 1.0, seed: int = 0,
              config: CompositeConfig | None = None) -> GeneratedImage:
    """The composite picture of ``furniture`` at ``placement`` (a Placement or a Pose) in ``scene``
    (deterministic: ``seed`` is unused). Returns a GeneratedImage whose mask is the visible projection."""
    cfg = config or CompositeConfig()
    t0 = time.perf_counter()
    pose = pose_of(placement)
    bundle = build_bundle(scene, furniture, pose, scale, cfg.render)
    t1 = time.perf_counter()
    background = harmonic_fill(scene.rgb, scene.mask, cfg.fill_iterations)
    t2 = time.perf_counter()
    pr = bundle.projection
    G = bundle.generation_mask  # nothing changes outside it; the shadow fades out over the last shadow_fade_px inside
    fade = np.clip(ndimage.distance_transform_edt(G) / max(cfg.shadow_fade_px, 1e-6), 0.0, 1.0)
    shadow = contact_shadow(scene, furniture, pose, scale, cfg) * fade
    img = background.astype(np.float64) * (1.0 - cfg.shadow_opacity * shadow)[..., None]
    gain = light_gain(scene, pr.rgb[pr.mask], cfg)
    img[pr.mask] = pr.rgb[pr.mask] * gain
    out = np.clip(np.rint(img), 0, 255).astype(np.uint8)
    t3 = time.perf_counter()
    return GeneratedImage(out, pr.mask.copy(), "composite", bundle, background,
                          {"bundle": t1 - t0, "fill": t2 - t1, "compose": t3 - t2, "total": t3 - t0})


__all__ = ["CompositeConfig", "light_gain", "contact_shadow", "composite"]
