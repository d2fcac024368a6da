"""`gopi-geo bench make | show | compare | merge`: the synthetic benchmark (a thin click layer over
``gopi_geo.bench``)."""
from __future__ import annotations

from pathlib import Path

import click

from ..config import MASK_MODES
from .batch_options import executor_config, executor_options


@click.group()
def bench():
    """The synthetic benchmark: generate, show, compare, merge."""


def _res(value: str, name: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in value.lower().split("x"))
        assert w > 0 and h > 0
        return w, h
    except Exception:
        raise click.BadParameter(f"expected WIDTHxHEIGHT like 640x480, got {value!r}", param_hint=name) from None


@bench.command("make")
@click.option("--out", required=True, type=click.Path(file_okay=False), help="output folder (data/front3d-ins)")
@click.option("--n-train", default=16676, show_default=True, type=click.IntRange(0))
@click.option("--n-val", default=500, show_default=True, type=click.IntRange(0))
@click.option("--n-test", default=1527, show_default=True, type=click.IntRange(0))
@click.option("--seed", default=0, show_default=True, type=int)
@click.option("--workers", default=1, show_default=True, type=click.IntRange(1), help="worker processes")
@click.option("--resolution", default="640x480", show_default=True, help="scene image size WxH (paper: 1920x1080)")
@click.option("--object-resolution", default=256, show_default=True, type=click.IntRange(16), help="furniture view size (paper: 1024)")
@click.option("--preset", default="hard", show_default=True, type=click.Choice(["hard", "f3d-v1"]),  # presets.PRESETS
              help="hard: sensor noise, hand-drawn masks, camera errors, clutter, textures, open doorways, non-Manhattan rooms, furniture off the room axes; f3d-v1: the first benchmark (exact depth, tight masks)")
@click.option("--noise/--no-noise", default=False, show_default=True,
              help="f3d-v1 only: its depth noise model (grazing-angle holes, dropout)")
@click.option("--mesh/--no-mesh", "with_mesh", default=False, show_default=True, help="also write furniture/mesh.ply")
@executor_options
def make_cmd(out, n_train, n_val, n_test, seed, workers, resolution, object_resolution, preset, noise, with_mesh, **executor):
    """Generate (or resume) a procedural Front3D-Insertion-style benchmark."""
    from ..bench.generator.dataset import make_dataset
    from ..bench.generator.presets import preset_config

    w, h = _res(resolution, "--resolution")
    if noise and preset != "f3d-v1":
        raise click.UsageError("--noise is the f3d-v1 noise model; the hard preset always models a depth sensor")
    cfg = preset_config(preset, width=w, height=h, object_resolution=object_resolution, noise=noise,
                        with_mesh=with_mesh)
    ecfg = executor_config(workers=workers, memory_mb=None, **executor)
    m = make_dataset(out, n_train, n_val, n_test, seed=seed, workers=workers, cfg=cfg, executor=ecfg)
    r = m["last_run"]
    click.echo(f"{out}: {sum(len(v) for v in m['splits'].values())} cases; generated {r['cases_generated']} in {r['seconds']} s")
    for scene, err in r["failed_scenes"].items():
        click.echo(f"error: scene {scene}: {err} (not written; run the same command again to retry)", err=True)
    if r["failed_scenes"]:
        raise SystemExit(1)


@bench.command("show")
@click.argument("case", nargs=-1, required=True, type=click.Path(exists=True, file_okay=False))
@click.option("--out", required=True, type=click.Path(dir_okay=False), help="PNG to write")
@click.option("--dpi", default=80, show_default=True, type=click.IntRange(20, 400))
def show_cmd(case, out, dpi):
    """Gallery of one or more cases: RGB with mask, depth, top-down plan, furniture views."""
    from ..bench.generator.gallery import gallery

    gallery(case, out, dpi=dpi)
    click.echo(f"wrote {out}")


@bench.command("compare")
@click.option("--data", type=click.Path(path_type=Path), required=True, help="Benchmark folder (from `gopi-geo bench make`).")
@click.option("--split", default="test", show_default=True, help="Split to run.")
@click.option("--methods", default="gt,trivial", show_default=True,
              help="Comma-separated method names ('gt' = the reference poses; see gopi_geo.methods) or module:function.")
@click.option("--out", type=click.Path(path_type=Path), required=True, help="Report folder, e.g. reports/NAME/.")
@click.option("--workers", default=2, show_default=True,
              help="Parallel worker processes (0 = in this process), or with --backend ray the CPUs of the Ray instance it starts.")
@click.option("--timeout", "timeout_s", default=120.0, show_default=True, help="Per-case limit on the method call, seconds.")
@click.option("--seed", default=0, show_default=True, type=click.IntRange(0), help="Seed passed to every method call.")
@click.option("--k", default=None, type=click.IntRange(1), help="Alternatives per placement (default: each method's).")
@click.option("--mask", default=None, type=click.Choice(MASK_MODES), help="How M is read (default: the placer's).")
@click.option("--weights", type=click.Path(dir_okay=False), envvar="GOPI_GEO_WEIGHTS",
              help="Trained ranker weights for the learned methods (env GOPI_GEO_WEIGHTS; default: the shipped ones).")
@click.option("--limit", default=None, type=int, help="Only the first N cases of the split.")
@click.option("--no-plots", is_flag=True, help="Skip the PNG curves.")
@click.option("--resume", is_flag=True,
              help="Reuse the whole placements already under OUT/placements/ (records rebuilt from them, marked resumed); "
                   "failed or torn pairs run again. Refused when OUT was run with other data, split, seed, k, weights or mask.")
@executor_options
def compare_cmd(data, split, methods, out, workers, timeout_s, seed, k, weights, mask, limit, no_plots, resume, **executor):
    """Run METHODS on every case of SPLIT under DATA; write placements/, results.json, table.md, plots.

    Ctrl-C: the pairs being placed finish, then exit 130 (run again with --resume to finish)."""
    from ..bench.compare import CompareConfig, CompareInterrupted, compare

    e = executor_config(workers=max(1, workers), **executor)  # the options' errors (ray missing) before any work
    names = [m.strip() for m in methods.split(",") if m.strip()]
    try:
        res = compare(data, split, names, out, CompareConfig(workers=workers, timeout_s=timeout_s, seed=seed, k=k, weights=weights, mask=mask,
                                                               limit=limit, backend=e.backend, ray_address=e.ray_address,
                                                               chunk_size=e.chunk_size, ship_inputs=e.ship_inputs),
                      plots=not no_plots, resume=resume)
    except CompareInterrupted as exc:
        click.echo(f"{exc}; placements kept under {Path(out) / 'placements'}: run the same command with --resume to finish", err=True)
        raise SystemExit(130) from None
    for m, s in res["summary"].items():
        r = s["rates"]["medium"]
        click.echo(f"{m:>12}: Overall {r['overall']:.1f}  Supp {r['support']:.1f}  Coll {r['collision']:.1f}  "
                   f"Frus {r['frustum']:.1f}  Trans {r['trans']:.1f}  Yaw {r['yaw']:.1f}  "
                   f"({s['error']} errors, {s['timeout']} timeouts of {s['n']}"
                   + (f"; {s['resumed']} resumed" if s.get("resumed") else "") + ")")
    click.echo(f"wrote {Path(out) / 'table.md'}")


@bench.command("merge")
@click.argument("reports", nargs=-1, required=True, type=click.Path(path_type=Path, exists=True))
@click.option("--out", type=click.Path(path_type=Path), required=True, help="Report folder to write.")
@click.option("--no-plots", is_flag=True, help="Skip the PNG curves.")
@click.option("--methods", default="", help="Comma-separated methods to keep (default: all of them).")
def merge_cmd(reports, out, no_plots, methods):
    """Merge REPORTS (compare runs of other methods on the same split) into one table and plots."""
    from ..bench.compare import merge

    keep = tuple(m.strip() for m in methods.split(",") if m.strip()) or None
    res = merge(reports, out, plots=not no_plots, methods=keep)
    click.echo(f"merged {', '.join(res['methods'])} -> {Path(out) / 'table.md'}")


@bench.command("truth")
@click.option("--data", type=click.Path(path_type=Path, exists=True, file_okay=False), required=True,
              help="Benchmark folder made by `gopi-geo bench make` (its manifest gives the seed and settings).")
@click.option("--split", default="val", show_default=True, help="Split whose cases get their image truth.")
@click.option("--limit", default=None, type=click.IntRange(1), help="Only the first N cases of the split.")
def truth_cmd(data, split, limit):
    """Write the benchmark-only image truth (reference_rgb.png, reference_object_mask.png) of a dataset
    made before the generator wrote it, by regenerating its scenes (the image metrics need it)."""
    from ..bench.generator.truth import write_dataset_truth

    n = write_dataset_truth(data, split, limit)
    click.echo(f"{data}/{split}: wrote the image truth of {n} cases")


@bench.command("scale")
@click.option("--data", type=click.Path(path_type=Path, exists=True, file_okay=False), required=True,
              help="Benchmark folder whose cases have the image truth (`gopi-geo bench truth`).")
@click.option("--split", default="val", show_default=True, help="Split to run.")
@click.option("--methods", default="gt,geo+scorer", show_default=True,
              help="Comma-separated registered method names ('gt' = the reference pose).")
@click.option("--scales", default="0.7,1.0,1.3,1.6", show_default=True, help="Comma-separated furniture scale factors.")
@click.option("--generate", "generator", default="composite", show_default=True,
              help="Generator name (composite, diffusion, or one registered with gopi_geo.generate.register_generator).")
@click.option("--diffusion-model", type=click.Path(path_type=Path, file_okay=False), envvar="GOPI_GEO_DIFFUSION_MODEL",
              help="diffusers inpainting pipeline folder for --generate diffusion (env GOPI_GEO_DIFFUSION_MODEL).")
@click.option("--out", type=click.Path(path_type=Path), required=True, help="Report folder, e.g. reports/NAME/.")
@click.option("--workers", default=2, show_default=True, type=click.IntRange(0), help="Worker processes (0 = this one).")
@click.option("--seed", default=0, show_default=True, type=click.IntRange(0))
@click.option("--weights", type=click.Path(dir_okay=False), envvar="GOPI_GEO_WEIGHTS",
              help="Trained weights for the learned methods (env GOPI_GEO_WEIGHTS; default: the shipped ones).")
@click.option("--limit", default=None, type=click.IntRange(1), help="Only the first N cases of the split.")
@click.option("--no-plots", is_flag=True, help="Skip scale.png.")
def scale_cmd(data, split, methods, scales, generator, diffusion_model, out, workers, seed, weights, limit, no_plots):
    """The image-stage metrics and the scale experiment: place every case with each method at each
    furniture scale, generate the picture, and measure Proj-Gen IoU, projection-vs-truth IoU and PSNR /
    SSIM inside M; writes results.json, table.md, scale.md and scale.png."""
    from ..bench.scale import ScaleConfig, scale_experiment
    from ..errors import GopiInputError

    names = [m.strip() for m in methods.split(",") if m.strip()]
    try:
        sc = tuple(float(x) for x in scales.split(",") if x.strip())
    except ValueError:
        raise GopiInputError("--scales", f"expected comma-separated numbers, got {scales!r}") from None
    if not sc or any(not (s > 0) for s in sc):
        raise GopiInputError("--scales", f"expected positive numbers, got {scales!r}")
    cfg = ScaleConfig(scales=sc, generator=generator, workers=workers, seed=seed, weights=weights, limit=limit,
                      diffusion_model=None if diffusion_model is None else str(diffusion_model))
    scale_experiment(data, split, names, out, cfg, plots=not no_plots)
    click.echo((Path(out) / "table.md").read_text())
    click.echo((Path(out) / "scale.md").read_text())
    click.echo(f"wrote {Path(out) / 'results.json'}, table.md, scale.md" + ("" if no_plots else ", scale.png"))


@bench.command("scale-merge")
@click.argument("reports", nargs=-1, required=True, type=click.Path(path_type=Path, exists=True))
@click.option("--out", type=click.Path(path_type=Path), required=True, help="Report folder to write.")
@click.option("--no-plots", is_flag=True, help="Skip scale.png.")
def scale_merge_cmd(reports, out, no_plots):
    """Merge `bench scale` REPORTS of the same cases (other methods or scales, e.g. a learned method run
    with its own --weights) into one table.md, scale.md and scale.png."""
    from ..bench.scale import merge

    res = merge(reports, out, plots=not no_plots)
    click.echo((Path(out) / "table.md").read_text())
    click.echo(f"merged {', '.join(res['methods'])} -> {Path(out) / 'table.md'}")
