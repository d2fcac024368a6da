"""The benchmark's image truth: the unmasked scene image and the target's visible mask, written next to
reference.json for the image-stage metrics only (``gopi_geo.bench.image_metrics``). ``load_case``
never reads them; a placement method never sees them.

CASE/reference_rgb.png          (H, W, 3) uint8, the rendered scene before M was blanked
CASE/reference_object_mask.png  (H, W) 8-bit, 255 = a pixel of the target object (visible, unoccluded)

Datasets made before these files existed get them from their manifest (seed and generator settings
determine every case): ``write_dataset_truth`` regenerates each scene and writes only these two files,
after checking that the regenerated case is the stored one (same M, same RGB outside M).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from gopi_geo.errors import GopiInputError
from gopi_geo.io.images import read_mask, read_rgb, write_mask, write_rgb

TRUTH_RGB = "reference_rgb.png"
TRUTH_MASK = "reference_object_mask.png"


def write_truth(case_dir, rgb: np.ndarray, object_mask: np.ndarray) -> None:
    """Write the unmasked image (H, W, 3) uint8 and the target's visible mask (H, W) bool into case_dir."""
    d = Path(case_dir)
    write_rgb(rgb, d / TRUTH_RGB)
    write_mask(object_mask, d / TRUTH_MASK)


def has_truth(case_dir) -> bool:
    d = Path(case_dir)
    return (d / TRUTH_RGB).is_file() and (d / TRUTH_MASK).is_file()


def read_truth(case_dir) -> tuple[np.ndarray, np.ndarray]:
    """(rgb (H, W, 3) uint8 unmasked image, object_mask (H, W) bool) of a benchmark case; GopiInputError
    naming the missing file (with the command that writes it) when the case has none."""
    d = Path(case_dir)
    for f in (TRUTH_RGB, TRUTH_MASK):
        if not (d / f).is_file():
            raise GopiInputError(str(d / f), "missing: image metrics need the benchmark's image truth; write it with "
                                             "`gopi-geo bench truth --data DATASET` (or regenerate with `gopi-geo bench make`)")
    return read_rgb(d / TRUTH_RGB), read_mask(d / TRUTH_MASK)


def write_dataset_truth(data, split: str, limit: int | None = None, progress: bool = True) -> int:
    """Write the image truth of the first ``limit`` cases (None = all) of ``split`` of the dataset ``data``
    (made by ``make_dataset``; its manifest gives the seed and settings). Cases that have it are skipped.
    Returns the number of cases written. GopiInputError when a regenerated case differs from the stored
    one (another generator version or settings)."""
    from dataclasses import fields

    from gopi_geo.io.case import load_scene

    from . import __version__
    from .generate import GeneratorConfig, generate_scene

    data = Path(data)
    mpath = data / "manifest.json"
    if not mpath.is_file():
        raise GopiInputError(str(mpath), "missing: not a dataset made by `gopi-geo bench make`")
    m = json.loads(mpath.read_text())
    if m.get("generator_version") != __version__:
        raise GopiInputError(str(mpath), f"made by generator {m.get('generator_version')}, this is {__version__}")
    names = {f.name for f in fields(GeneratorConfig)}
    conf = {k: (tuple(v) if isinstance(v, list) else v) for k, v in m["config"].items() if k in names}
    if "sensor_models" in conf:
        from .sensors import SensorModels

        conf["sensor_models"] = SensorModels(**{k: (tuple(v) if isinstance(v, list) else v)
                                                for k, v in conf["sensor_models"].items()})
    cfg = GeneratorConfig(**conf)
    from .dataset import config_json

    if config_json(cfg) != {**config_json(GeneratorConfig()), **m["config"]}:
        raise GopiInputError(str(mpath), "its generator settings cannot be rebuilt by this generator")
    if split not in m["scenes"]:
        raise GopiInputError("split", f"unknown split {split!r}")
    wanted = m["splits"][split][:limit] if limit is not None else m["splits"][split]
    wanted = {c for c in wanted if (data / c).is_dir() and not has_truth(data / c)}
    scenes = [s for s in m["scenes"][split] if wanted & set(s["cases"])]
    from tqdm import tqdm

    n = 0
    for s in tqdm(scenes, unit="scene", disable=not progress):
        j = int(s["scene_id"].split("_")[-1])
        out = generate_scene(int(m["seed"]), split, j, len(s["cases"]), cfg, truth=True)
        for name, (case, _, truth) in zip(s["cases"], out):
            if name not in wanted:
                continue
            stored = load_scene(data / name / "scene")
            if not (np.array_equal(stored.mask, case.scene.mask) and np.array_equal(stored.rgb, case.scene.rgb)):
                raise GopiInputError(str(data / name), "the regenerated case differs from the stored one; cannot write its truth")
            write_truth(data / name, truth["rgb"], truth["object_mask"])
            n += 1
    return n


__all__ = ["TRUTH_RGB", "TRUTH_MASK", "write_truth", "has_truth", "read_truth", "write_dataset_truth"]
