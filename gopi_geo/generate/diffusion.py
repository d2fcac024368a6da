"""The ``diffusion`` generator: a ``diffusers`` inpainting pipeline from a model directory the user
supplies (``DiffusionConfig.model_dir``; nothing is downloaded: the pipeline is loaded with
``local_files_only`` and the hub offline), conditioned on the conditioning bundle:

- the crop: the generation mask's rectangle grown by ``context`` per side, made square (the pipelines
  work on squares), resized to ``resolution`` (a multiple of 8);
- ``image``: the masked scene with the hole of M filled (``fill``) and the projection pasted in, so
  that the denoising starts (``strength`` < 1) from the geometry-aligned projection;
- ``mask_image``: the generation mask; ``prompt``: ``prompt`` with the furniture's category.
The result is pasted back inside the generation mask only (outside it the picture is the observed
scene), and the furniture's mask is segmented from it (``segment.difference_segmenter`` against the
filled background, or the ``segmenter`` given). Needs the ``diffusion`` extra (diffusers, transformers).
"""
from __future__ import annotations

import functools
import os
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import GopiInputError
from ..geometry.render import RenderConfig, bounding_rect
from ..types import FurniturePrior, SceneObservation
from .base import GeneratedImage, pose_of
from .bundle import build_bundle
from .fill import harmonic_fill
from .segment import SegmentConfig, difference_segmenter


@dataclass(frozen=True)
class DiffusionConfig:
    """``diffusion``: the model directory and the pipeline call."""

    model_dir: str | None = None  # a diffusers inpainting pipeline saved with save_pretrained (required)
    steps: int = 30  # denoising steps
    strength: float = 0.75  # share of the schedule run from the noised projection image (1 = from noise)
    guidance_scale: float = 6.0  # classifier-free guidance
    prompt: str = "a photo of a {category} standing in the room, realistic, consistent lighting and shadows"
    negative_prompt: str = "blurry, distorted, deformed, duplicate, text"
    resolution: int = 512  # px, side of the square the pipeline sees (a multiple of 8)
    context: float = 0.25  # the crop grows the generation rectangle by this share of its size per side
    device: str = "cpu"  # torch device
    dtype: str = "float32"  # torch dtype of the pipeline ("float16" on a GPU)
    render: RenderConfig = field(default_factory=RenderConfig)
    segment: SegmentConfig = field(default_factory=SegmentConfig)


def _check(cfg: DiffusionConfig) -> str:
    if not cfg.model_dir:
        raise GopiInputError("diffusion.model_dir", "no model directory configured: give a diffusers inpainting pipeline "
                                                    "folder (gopi-geo place --diffusion-model DIR, or env GOPI_GEO_DIFFUSION_MODEL)")
    d = os.fspath(cfg.model_dir)
    if not os.path.isfile(os.path.join(d, "model_index.json")):
        raise GopiInputError("diffusion.model_dir", f"{d} is not a diffusers pipeline folder (no model_index.json)")
    if cfg.resolution % 8 or cfg.resolution < 8:
        raise GopiInputError("diffusion.resolution", f"must be a positive multiple of 8, got {cfg.resolution}")
    if cfg.steps < 1 or not (0 < cfg.strength <= 1):
        raise GopiInputError("diffusion.steps", f"steps >= 1 and 0 < strength <= 1, got {cfg.steps}, {cfg.strength}")
    return d


@functools.lru_cache(maxsize=1)
def load_pipeline(model_dir: str, device: str = "cpu", dtype: str = "float32"):
    """The inpainting pipeline saved in ``model_dir`` (loaded once per process; ``local_files_only``: no
    network, whatever the hub settings)."""
    try:
        import torch
        from diffusers import AutoPipelineForInpainting
    except ImportError as exc:
        raise GopiInputError("diffusion", f"needs the diffusion extra: pip install 'gopi-geo[diffusion]' ({exc})") from None
    try:
        pipe = AutoPipelineForInpainting.from_pretrained(model_dir, local_files_only=True, safety_checker=None,
                                                         requires_safety_checker=False)
    except (OSError, ValueError, KeyError) as exc:
        raise GopiInputError("diffusion.model_dir", f"cannot load an inpainting pipeline from {model_dir}: {exc}") from None
    pipe.set_progress_bar_config(disable=True)
    return pipe.to(device, getattr(torch, dtype))


def crop_box(rect, width: int, height: int, context: float) -> tuple[int, int, int, int]:
    """(u0, v0, u1, v1) inclusive: the crop the pipeline sees, holding ``rect`` (u0, v0, u1, v1) grown by
    ``context`` of its larger side per side, square where the image allows (clipped to the image)."""
    u0, v0, u1, v1 = rect
    side = max(u1 - u0 + 1, v1 - v0 + 1) * (1 + 2 * context)
    sw, sh = int(min(max(side, u1 - u0 + 1), width)), int(min(max(side, v1 - v0 + 1), height))
    a = int(np.clip(np.floor((u0 + u1) / 2 - sw / 2 + 0.5), 0, width - sw))
    b = int(np.clip(np.floor((v0 + v1) / 2 - sh / 2 + 0.5), 0, height - sh))
    return a, b, a + sw - 1, b + sh - 1


def _pipeline_size(w: int, h: int, resolution: int) -> tuple[int, int]:
    """(width, height) multiples of 8 with the larger side ``resolution`` and the crop's aspect."""
    k = resolution / max(w, h)
    return max(8, int(round(w * k / 8)) * 8), max(8, int(round(h * k / 8)) * 8)


def diffusion(scene: SceneObservation, placement, furniture: FurniturePrior, *, scale: float = 1.0, seed: int = 0,
              config: DiffusionConfig | None = None, segmenter=None) -> GeneratedImage:
    """The picture of ``furniture`` at ``placement`` in ``scene`` from the configured inpainting pipeline
    (``seed`` seeds its noise). GopiInputError('diffusion.model_dir', ...) when no model is configured."""
    cfg = config or DiffusionConfig()
    model_dir = _check(cfg)
    t0 = time.perf_counter()
    pipe = load_pipeline(model_dir, cfg.device, cfg.dtype)
    t1 = time.perf_counter()
    import torch
    from PIL import Image

    pose = pose_of(placement)
    bundle = build_bundle(scene, furniture, pose, scale, cfg.render)
    pr, G = bundle.projection, bundle.generation_mask
    background = harmonic_fill(scene.rgb, scene.mask)
    init = background.copy()
    init[pr.mask] = pr.rgb[pr.mask]
    cam = scene.camera
    a, b, a1, b1 = crop_box(bounding_rect(G), cam.width, cam.height, cfg.context)
    win = (slice(b, b1 + 1), slice(a, a1 + 1))
    cw, ch = a1 - a + 1, b1 - b + 1
    pw, ph = _pipeline_size(cw, ch, cfg.resolution)
    img_in = Image.fromarray(init[win]).resize((pw, ph), Image.BICUBIC)
    mask_in = Image.fromarray(G[win].astype(np.uint8) * 255).resize((pw, ph), Image.NEAREST)
    gen = torch.Generator(device="cpu").manual_seed(int(seed))
    res = pipe(prompt=cfg.prompt.format(category=furniture.category.replace("_", " ")), negative_prompt=cfg.negative_prompt,
               image=img_in, mask_image=mask_in, height=ph, width=pw, num_inference_steps=int(cfg.steps),
               strength=float(cfg.strength), guidance_scale=float(cfg.guidance_scale), generator=gen, output_type="np")
    t2 = time.perf_counter()
    out_crop = np.clip(np.rint(np.asarray(res.images[0]) * 255.0), 0, 255).astype(np.uint8)
    out_crop = np.asarray(Image.fromarray(out_crop).resize((cw, ch), Image.BICUBIC))
    out = scene.rgb.copy()
    out[G] = background[G]
    crop = out[win]
    g = G[win]
    crop[g] = out_crop[g]
    mask = (segmenter or (lambda i, bg, r: difference_segmenter(i, bg, r, config=cfg.segment)))(out, background, G)
    return GeneratedImage(out, np.asarray(mask, bool), "diffusion", bundle, background,
                          {"load": t1 - t0, "pipeline": t2 - t1, "total": time.perf_counter() - t0})


__all__ = ["DiffusionConfig", "load_pipeline", "crop_box", "diffusion"]
