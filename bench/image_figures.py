"""Before / after pictures of the image stage: for each case, the masked scene, the projection overlay
(the geometry-aligned projection over it, M in yellow, the generation mask in cyan), the composite,
and, for a benchmark case with its image truth, the original photo. One PNG per case.

    .venv/bin/python -m gopi_geo.bench.image_figures CASE [CASE ...] --method geo+scorer --out docs/images
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

PANEL_W = 320  # px, width of each panel


def _outline(img: np.ndarray, mask: np.ndarray, color) -> None:
    from scipy import ndimage

    edge = mask & ~ndimage.binary_erosion(mask, iterations=2)
    img[edge] = color


def overlay(scene, projection, generation_mask, alpha: float = 0.65) -> np.ndarray:
    """(H, W, 3) uint8: the masked scene with the projection blended in, M outlined yellow and the
    generation mask cyan."""
    out = scene.rgb.astype(np.float64)
    m = projection.mask
    out[m] = (1 - alpha) * out[m] + alpha * projection.rgb[m]
    out = np.clip(np.rint(out), 0, 255).astype(np.uint8)
    _outline(out, generation_mask, (0, 220, 255))
    _outline(out, scene.mask, (255, 220, 0))
    return out


def figure(case_dir, out_png, method: str = "geo+scorer", seed: int = 0, placement=None) -> Path:
    """Write the panels of one case (placed by ``method``, or at ``placement``) to ``out_png``."""
    from PIL import Image

    from gopi_geo.generate import generate
    from gopi_geo.io import load_case
    from gopi_geo.methods import run_method

    from .generator.truth import has_truth, read_truth

    case = load_case(case_dir)
    pl = placement or run_method(method, case.scene, case.furniture, seed=seed)
    g = generate(case.scene, pl, case.furniture)
    panels = [case.scene.rgb, overlay(case.scene, g.bundle.projection, g.bundle.generation_mask), g.image]
    if has_truth(case_dir):
        panels.append(read_truth(case_dir)[0])
    H, W = case.scene.rgb.shape[:2]
    h = int(round(H * PANEL_W / W))
    gap = np.full((h, 4, 3), 255, np.uint8)
    row = []
    for p in panels:
        row += [np.asarray(Image.fromarray(p).resize((PANEL_W, h), Image.LANCZOS)), gap]
    out = Path(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.concatenate(row[:-1], 1)).save(out, optimize=True)
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="+")
    ap.add_argument("--method", default="geo+scorer")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="docs/images")
    a = ap.parse_args(argv)
    for c in a.cases:
        p = figure(c, Path(a.out) / f"image_stage_{Path(c).name}.png", a.method, a.seed)
        print(f"wrote {p} ({p.stat().st_size // 1024} kB)")


if __name__ == "__main__":
    main()
