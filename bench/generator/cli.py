"""CLI commands `gopi-geo bench make` and `gopi-geo bench show` (added to the `bench` group in gopi_geo/cli.py)."""
from __future__ import annotations

import click


def _res(value: str, name: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in value.lower().split("x"))
        assert w > 0 and h > 0
        return w, h
    except Exception:
        raise click.BadParameter(f"expected WIDTHxHEIGHT like 640x480, got {value!r}", param_hint=name) from None


@click.command("make")
@click.option("--out", required=True, type=click.Path(file_okay=False), help="output folder (data/front3d-ins)")
@click.option("--n-train", default=16676, show_default=True, type=click.IntRange(0))
@click.option("--n-val", default=500, show_default=True, type=click.IntRange(0))
@click.option("--n-test", default=1527, show_default=True, type=click.IntRange(0))
@click.option("--seed", default=0, show_default=True, type=int)
@click.option("--workers", default=1, show_default=True, type=click.IntRange(1), help="worker processes")
@click.option("--resolution", default="640x480", show_default=True, help="scene image size WxH (paper: 1920x1080)")
@click.option("--object-resolution", default=256, show_default=True, type=click.IntRange(16), help="furniture view size (paper: 1024)")
@click.option("--noise/--no-noise", default=False, show_default=True, help="depth sensor noise, grazing-angle holes, dropout")
@click.option("--mesh/--no-mesh", "with_mesh", default=False, show_default=True, help="also write furniture/mesh.ply")
def make_cmd(out, n_train, n_val, n_test, seed, workers, resolution, object_resolution, noise, with_mesh):
    """Generate (or resume) a procedural Front3D-Insertion-style benchmark."""
    from .dataset import make_dataset
    from .generate import GeneratorConfig

    w, h = _res(resolution, "--resolution")
    cfg = GeneratorConfig(width=w, height=h, object_resolution=object_resolution, noise=noise, with_mesh=with_mesh)
    m = make_dataset(out, n_train, n_val, n_test, seed=seed, workers=workers, cfg=cfg)
    r = m["last_run"]
    click.echo(f"{out}: {sum(len(v) for v in m['splits'].values())} cases; generated {r['cases_generated']} in {r['seconds']} s")


@click.command("show")
@click.argument("case", nargs=-1, required=True, type=click.Path(exists=True, file_okay=False))
@click.option("--out", required=True, type=click.Path(dir_okay=False), help="PNG to write")
@click.option("--dpi", default=80, show_default=True, type=click.IntRange(20, 400))
def show_cmd(case, out, dpi):
    """Gallery of one or more cases: RGB with mask, depth, top-down plan, furniture views."""
    from .gallery import gallery

    gallery(case, out, dpi=dpi)
    click.echo(f"wrote {out}")
