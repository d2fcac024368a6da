"""The conditioning bundle: what an inpainting or try-on diffusion model takes, written next to
placement.json.

DIR/masked_scene.png      (H, W, 3) the scene with the generation mask blanked (0)
DIR/projection.png        (H, W, 3) the geometry-aligned projection of the posed furniture (0 elsewhere)
DIR/projection_mask.png   (H, W) its visible pixels (255)
DIR/generation_mask.png   (H, W) the generation mask: the bounding rectangle of M ∪ the projection (255)
DIR/reference.png         one picture of the furniture assembled from its views (white background)
DIR/bundle.json           pose, T_world_from_object, the scene camera, the views' cameras, the rectangles
                          (u0, v0, u1, v1 inclusive pixels), the scale, the category and the file names
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..camera import Camera
from ..errors import GopiInputError
from ..geometry.render import Projection, RenderConfig, bounding_rect, generation_mask, render_furniture
from ..types import FurniturePrior, Pose, SceneObservation

FILES = {"masked_scene": "masked_scene.png", "projection": "projection.png", "projection_mask": "projection_mask.png",
         "generation_mask": "generation_mask.png", "reference": "reference.png", "meta": "bundle.json"}
REFERENCE_HEIGHT = 256  # px, height of each view in the reference picture


@dataclass(frozen=True, eq=False)
class ConditioningBundle:
    """masked_scene (H, W, 3) uint8; projection: the Projection at the pose; generation_mask (H, W) bool;
    reference (h, w, 3) uint8; meta: the JSON-able description (pose, cameras, rectangles, scale)."""

    masked_scene: np.ndarray
    projection: Projection
    generation_mask: np.ndarray
    reference: np.ndarray
    meta: dict = field(default_factory=dict)

    def encoded(self) -> dict[str, bytes]:
        """{file name: bytes} of the bundle's files (``FILES``: PNGs and the JSON)."""
        out = {FILES[k]: png_bytes(a) for k, a in (("masked_scene", self.masked_scene), ("projection", self.projection.rgb),
                                                   ("projection_mask", self.projection.mask),
                                                   ("generation_mask", self.generation_mask), ("reference", self.reference))}
        out[FILES["meta"]] = json.dumps(self.meta, indent=1).encode("utf-8")
        return out

    def save(self, out_dir) -> Path:
        """Write the bundle's files (``FILES``) into ``out_dir`` (created), each atomically; returns it."""
        from ..io.atomic import atomic_write

        d = Path(out_dir)
        d.mkdir(parents=True, exist_ok=True)
        for name, data in self.encoded().items():
            atomic_write(d / name, lambda p, b=data: Path(p).write_bytes(b))
        return d


def png_bytes(image: np.ndarray) -> bytes:
    """PNG bytes of an (H, W, 3) uint8 picture or an (H, W) bool mask (255 = True)."""
    import io

    from PIL import Image

    a = np.asarray(image)
    if a.dtype == bool:
        a = a.astype(np.uint8) * 255
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(a, dtype=np.uint8)).save(buf, format="PNG")
    return buf.getvalue()


def _view_crop(view) -> np.ndarray | None:
    m = view.mask if view.mask is not None else view.depth > 0
    if not m.any():
        return None
    u0, v0, u1, v1 = bounding_rect(m)
    rgb = np.where(m[..., None], view.rgb, 255).astype(np.uint8)[v0:v1 + 1, u0:u1 + 1]
    from PIL import Image

    h, w = rgb.shape[:2]
    W = max(1, int(round(w * REFERENCE_HEIGHT / h)))
    return np.asarray(Image.fromarray(rgb).resize((W, REFERENCE_HEIGHT), Image.BILINEAR))


def _canonical_view(furniture: FurniturePrior) -> np.ndarray:
    """The furniture drawn from the front-left, 30 degrees above (for a prior without views)."""
    lo, hi = furniture.bounds
    c = (lo + hi) / 2
    r = float(np.linalg.norm(hi - lo)) / 2 + 1e-6
    az, el = np.radians(30.0), np.radians(30.0)
    eye = c + 2.6 * r * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    z = (c - eye) / np.linalg.norm(c - eye)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.stack([x, np.cross(z, x), z], 1)
    T[:3, 3] = eye
    S = REFERENCE_HEIGHT
    f = S / 2 / np.tan(np.radians(25.0))
    cam = Camera(np.array([[f, 0, (S - 1) / 2], [0, f, (S - 1) / 2], [0, 0, 1]]), T, S, S)
    pr = render_furniture(cam, furniture, Pose(np.zeros(3), 0.0), config=RenderConfig(use_mesh=False, splat_scale=2.0))
    return np.where(pr.mask[..., None], pr.rgb, 255).astype(np.uint8)


def reference_image(furniture: FurniturePrior) -> np.ndarray:
    """(REFERENCE_HEIGHT, w, 3) uint8: the furniture's views (their object pixels on white, each cropped
    and scaled to the same height) side by side, 4 px apart; a drawn view when there are none."""
    crops = [c for c in (_view_crop(v) for v in furniture.views) if c is not None]
    if not crops:
        return _canonical_view(furniture)
    gap = np.full((REFERENCE_HEIGHT, 4, 3), 255, np.uint8)
    parts = []
    for c in crops:
        parts += [c, gap]
    return np.concatenate(parts[:-1], 1)


def _camera_json(cam: Camera, key: str) -> dict:
    return {"width": cam.width, "height": cam.height, "K": cam.K.tolist(), key: cam.T_world_from_camera.tolist()}


def build_bundle(scene: SceneObservation, furniture: FurniturePrior, pose: Pose, scale: float = 1.0,
                 render: RenderConfig = RenderConfig()) -> ConditioningBundle:
    """The conditioning bundle of ``furniture`` at ``pose`` (scaled by ``scale``) in ``scene``."""
    if not isinstance(scene, SceneObservation):
        raise GopiInputError("scene", f"expected a SceneObservation, got {type(scene).__name__}")
    if not isinstance(furniture, FurniturePrior):
        raise GopiInputError("furniture", f"expected a FurniturePrior, got {type(furniture).__name__}")
    pr = render_furniture(scene.camera, furniture, pose, scene.depth, scene.mask, scale=scale, config=render)
    G = generation_mask(scene.mask, pr.mask)
    masked = scene.rgb.copy()
    masked[G] = 0
    meta = {
        "pose": pose.to_json(), "T_world_from_object": pose.matrix.tolist(), "scale": float(scale),
        "category": furniture.category, "support": furniture.support,
        "camera": _camera_json(scene.camera, "T_world_from_camera"),
        "views": [_camera_json(v.camera, "T_object_from_camera") for v in furniture.views],
        "mask_rect": list(bounding_rect(scene.mask)), "projection_rect": list(bounding_rect(pr.mask)),
        "generation_rect": list(bounding_rect(G)), "projection_pixels": int(pr.mask.sum()),
        "files": {k: v for k, v in FILES.items() if k != "meta"},
    }
    for a in (masked, G):
        a.setflags(write=False)
    return ConditioningBundle(masked, pr, G, reference_image(furniture), meta)


__all__ = ["FILES", "ConditioningBundle", "png_bytes", "reference_image", "build_bundle"]
