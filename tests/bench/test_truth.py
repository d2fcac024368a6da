"""The benchmark's image truth (bench/generator/truth.py): written by the generator next to
reference.json, never read by load_case, and rebuilt for a dataset made without it."""
from __future__ import annotations

import filecmp

import numpy as np
import pytest

from gopi_geo.bench.generator.dataset import make_dataset
from gopi_geo.bench.generator.generate import GeneratorConfig
from gopi_geo.bench.generator.truth import TRUTH_MASK, TRUTH_RGB, read_truth, write_dataset_truth
from gopi_geo.errors import GopiInputError
from gopi_geo.io import load_case
from gopi_geo.io.images import write_mask

CFG = GeneratorConfig(width=160, height=120, object_resolution=32)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    d = tmp_path_factory.mktemp("truth")
    make_dataset(d, 0, 3, 0, seed=2, cfg=CFG, progress=False)
    return d


def test_truth_is_the_unmasked_image_and_the_target_inside_m(dataset):
    for i in range(3):
        case_dir = dataset / f"val/val_{i:06d}"
        rgb, obj = read_truth(case_dir)
        case = load_case(case_dir)
        M = case.scene.mask
        assert np.array_equal(rgb[~M], case.scene.rgb[~M])  # the stored scene is the truth with M blanked
        assert np.any(rgb[M] != 0)
        assert obj.any() and not (obj & ~M).any()  # the target's visible pixels lie inside its (tight) M
        assert obj.sum() == __import__("json").loads((case_dir / "reference.json").read_text())["visible_pixels"]


def test_load_case_does_not_read_the_truth(dataset, tmp_path):
    import shutil

    src = dataset / "val/val_000000"
    dst = tmp_path / "case"
    shutil.copytree(src, dst)
    (dst / TRUTH_RGB).unlink()
    (dst / TRUTH_MASK).write_bytes(b"not a png")
    a, b = load_case(src), load_case(dst)
    assert np.array_equal(a.scene.rgb, b.scene.rgb) and np.array_equal(a.furniture.points, b.furniture.points)
    with pytest.raises(GopiInputError, match="reference_rgb.png.*bench truth"):
        read_truth(dst)


def test_dataset_truth_is_rebuilt_from_the_manifest(dataset, tmp_path):
    import shutil

    d = tmp_path / "old"
    shutil.copytree(dataset, d)
    for i in range(3):
        for f in (TRUTH_RGB, TRUTH_MASK):
            (d / f"val/val_{i:06d}" / f).unlink()
    assert write_dataset_truth(d, "val", limit=2, progress=False) == 2
    for i in range(2):
        for f in (TRUTH_RGB, TRUTH_MASK):
            assert filecmp.cmp(d / f"val/val_{i:06d}" / f, dataset / f"val/val_{i:06d}" / f, shallow=False)
    assert not (d / "val/val_000002" / TRUTH_RGB).exists()  # beyond the limit
    assert write_dataset_truth(d, "val", progress=False) == 1  # the rest; finished cases are skipped
    # a stored case that is not what the manifest makes is refused
    (d / "val/val_000002" / TRUTH_RGB).unlink()
    write_mask(np.ones((120, 160), bool) & (np.arange(160) < 5), d / "val/val_000002/scene/mask.png")
    with pytest.raises(GopiInputError, match="differs"):
        write_dataset_truth(d, "val", progress=False)
    with pytest.raises(GopiInputError, match="manifest"):
        write_dataset_truth(tmp_path, "val")
