"""The composite's lighting and shadow settings on val: PSNR / SSIM inside M at the true pose.

    .venv/bin/python -m gopi_geo.bench.choose_composite [--data data/hard_val/val] [--n 40]

The cases need the image truth (``gopi-geo bench truth``). Prints one line per setting.
"""
from __future__ import annotations

import argparse
import itertools
from pathlib import Path

import numpy as np


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default="data/hard_val/val", help="folder of cases with the image truth")
    ap.add_argument("--n", type=int, default=40, help="the first N cases")
    a = ap.parse_args(argv)

    from gopi_geo.generate.composite import CompositeConfig, composite
    from gopi_geo.io import load_case, load_reference

    from .generator.truth import read_truth
    from .image_metrics import psnr_in, ssim_in

    dirs = sorted(p for p in Path(a.data).iterdir() if (p / "reference.json").is_file())[: a.n]
    loaded = [(load_case(c), load_reference(c), read_truth(c)) for c in dirs]
    for ls, so in itertools.product([0.0, 0.25, 0.5], [0.0, 0.45]):
        cfg = CompositeConfig(light_strength=ls, shadow_opacity=so)
        ps, ss = [], []
        for case, ref, (rgb, _) in loaded:
            g = composite(case.scene, ref.pose, case.furniture, config=cfg)
            ps.append(psnr_in(g.image, rgb, case.scene.mask))
            ss.append(ssim_in(g.image, rgb, case.scene.mask))
        print(f"light_strength {ls:.2f} shadow_opacity {so:.2f}: PSNR {np.mean(ps):.2f} dB, SSIM {np.mean(ss):.3f} "
              f"({len(loaded)} cases)", flush=True)


if __name__ == "__main__":
    main()
