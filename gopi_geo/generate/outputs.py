"""What ``gopi-geo place --generate NAME`` writes next to a placement json OUT.json:

OUT.generated.png        (H, W, 3) the generated picture
OUT.generated_mask.png   (H, W) the furniture's pixels in it (255)
OUT.bundle/              the conditioning bundle (``bundle.FILES``)

``generated_files`` returns them as (path, bytes) pairs, so that the batch's one writer writes each
atomically (the placement json last)."""
from __future__ import annotations

from pathlib import Path

from .base import generate
from .bundle import png_bytes


def generated_paths(out_path) -> dict[str, Path]:
    """{"image", "mask", "bundle"}: the paths the generated outputs of placement json ``out_path`` take."""
    out = Path(out_path)
    stem = out.with_suffix("")
    return {"image": Path(f"{stem}.generated.png"), "mask": Path(f"{stem}.generated_mask.png"), "bundle": Path(f"{stem}.bundle")}


def generator_config(generator: str, diffusion_model: str | None = None):
    """The configuration ``generate`` gets for ``generator`` from the command line's options."""
    if generator == "diffusion":
        from .diffusion import DiffusionConfig

        return DiffusionConfig(model_dir=diffusion_model)
    return None


def check_generator(generator: str, diffusion_model: str | None = None) -> None:
    """GopiInputError now (before any case is placed) for an unknown generator or a diffusion model
    folder that is missing or not a pipeline."""
    from .base import get_generator

    get_generator(generator)
    if generator == "diffusion":
        from .diffusion import _check

        _check(generator_config(generator, diffusion_model))


def generated_files(scene, placement, furniture, out_path, generator: str, diffusion_model: str | None = None,
                    seed: int = 0) -> list[tuple[Path, bytes]]:
    """Generate the picture of ``furniture`` at ``placement`` in ``scene``; returns [(path, bytes)] of the
    picture, its mask and the bundle's files (``generated_paths(out_path)``)."""
    g = generate(scene, placement, furniture, generator, seed=seed, config=generator_config(generator, diffusion_model))
    p = generated_paths(out_path)
    files = [(p["image"], png_bytes(g.image)), (p["mask"], png_bytes(g.mask))]
    files += [(p["bundle"] / name, data) for name, data in g.bundle.encoded().items()]
    return files


__all__ = ["generated_paths", "generator_config", "check_generator", "generated_files"]
