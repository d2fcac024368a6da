"""The scale experiment and the image-stage metrics table: ``gopi-geo bench scale``.

Each case's furniture is scaled by each factor of ``scales`` (about its origin, the bottom centre:
points, mesh and views), placed by each method (any registered method name, or ``gt`` = the reference
pose), and the picture generated (``composite`` by default). Per (method, case, scale): Proj-Gen IoU
(the generator's own mask and the default segmenter's, against the projection), projection-vs-truth
IoU (the projection at the predicted pose against the true object's visible mask, which is the
object at scale 1: the truth does not scale), PSNR / SSIM of the picture and of the fill alone
against the unmasked original inside M. The cases need the benchmark's image truth
(``bench/generator/truth.py``).

Outputs in ``out/``: ``results.json`` (config, records, summary), ``table.md`` (the metrics at scale
1 per method, with the masked input as the floor), ``scale.md`` (mIoU per scale and method) and
``scale.png`` (the plot, as in the paper).
"""
from __future__ import annotations

import json
import math
import multiprocessing as mp
import time
import traceback
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from gopi_geo.errors import GopiInputError
from gopi_geo.viz import save_figure
from gopi_geo.io.cases import list_cases
from gopi_geo.types import Camera, FurniturePrior, FurnitureView, Placement

GT = "gt"
SCALES = (0.7, 1.0, 1.3, 1.6)  # the paper's furniture scale factors
IOU_KEYS = ("proj_gen_iou", "proj_gen_iou_seg", "proj_truth_iou")
IMAGE_KEYS = ("psnr", "ssim", "psnr_fill", "ssim_fill")


@dataclass(frozen=True)
class ScaleConfig:
    """scales: furniture size factors; generator: the generator's name; workers: processes (0 = this
    one); seed, k, weights: passed to every method call (weights: a learned method's trained file, None =
    the shipped one); limit: at most this many cases; diffusion_model: the model folder for the
    ``diffusion`` generator; timeout_s: per (method, case) limit, seconds."""

    scales: tuple = SCALES
    generator: str = "composite"
    workers: int = 2
    seed: int = 0
    k: int | None = None
    weights: str | None = None
    limit: int | None = None
    diffusion_model: str | None = None
    timeout_s: float = 600.0


def scale_furniture(furniture: FurniturePrior, s: float) -> FurniturePrior:
    """``furniture`` scaled by ``s`` about its origin (the bottom centre): points, mesh, and views (their
    depth and camera positions, so that they back-project to the scaled object)."""
    if not (math.isfinite(s) and s > 0):
        raise GopiInputError("scale", f"must be a positive number, got {s!r}")
    if s == 1.0:
        return furniture
    views = []
    for v in furniture.views:
        T = v.camera.T_world_from_camera.copy()
        T[:3, 3] *= s
        views.append(FurnitureView(v.rgb, v.depth * np.float32(s), v.mask, Camera(v.camera.K, T, v.camera.width, v.camera.height)))
    mesh = None
    if furniture.mesh is not None:
        mesh = furniture.mesh.copy()
        mesh.apply_scale(s)
    return FurniturePrior(furniture.points * s, furniture.colors, furniture.category, furniture.support, tuple(views), mesh,
                          furniture.name)


def _gen_config(cfg: ScaleConfig):
    if cfg.generator == "diffusion":
        from gopi_geo.generate.diffusion import DiffusionConfig

        return DiffusionConfig(model_dir=cfg.diffusion_model)
    return None


def run_case(method: str, case_dir, key: str, cfg: ScaleConfig) -> list[dict]:
    """Place and generate one case at every scale; never raises (errors go into the records)."""
    from gopi_geo.bench.generator.truth import read_truth
    from gopi_geo.generate import generate
    from gopi_geo.io import load_case, load_reference
    from gopi_geo.methods import run_method

    from .image_metrics import masked_input_scores, measure_image

    out = []
    try:
        case = load_case(case_dir)
    except Exception as exc:  # noqa: BLE001  (a broken case is that case's record)
        return [{"method": method, "case": key, "scale": s, "status": "error", "error": f"{type(exc).__name__}: {exc}",
                 "measured": None} for s in cfg.scales]
    for s in cfg.scales:
        rec = {"method": method, "case": key, "scale": float(s), "status": "ok", "error": None, "measured": None,
               "category": case.furniture.category, "support": case.furniture.support}
        try:
            fur = scale_furniture(case.furniture, float(s))
            t0 = time.perf_counter()
            if method == GT:
                pl = Placement(load_reference(case_dir).pose, 1.0, GT)
            else:
                pl = run_method(method, case.scene, fur, seed=cfg.seed, k=cfg.k, weights=cfg.weights)
            rec["place_s"] = time.perf_counter() - t0
            t0 = time.perf_counter()
            g = generate(case.scene, pl, fur, cfg.generator, seed=cfg.seed, config=_gen_config(cfg))
            rec["generate_s"] = time.perf_counter() - t0
            truth_rgb, truth_mask = read_truth(case_dir)  # the truth is read only after placing and generating
            m = measure_image(g, case.scene.mask, truth_rgb, truth_mask)
            if s == 1.0:
                m.update({f"{k}_masked": v for k, v in masked_input_scores(case.scene, truth_rgb).items()})
            rec["measured"] = m
            rec["pose"] = pl.pose.to_json()
        except Exception as exc:  # noqa: BLE001  (a failing method or generator scores a failure here)
            rec.update(status="error", error=f"{type(exc).__name__}: {exc}", traceback=traceback.format_exc(limit=3))
        out.append(rec)
    return out


def _task(args):
    return run_case(*args)


def _case_key(case_dir: Path, data: Path) -> str:
    try:
        return "__".join(case_dir.relative_to(data).parts)
    except ValueError:
        return case_dir.name


def run_scale(data, split: str, methods, cfg: ScaleConfig = ScaleConfig(), progress: bool = True) -> list[dict]:
    """Records of every (method, case, scale) of ``split`` under ``data`` (ordered by method, case, scale)."""
    from gopi_geo.generate import get_generator
    from gopi_geo.methods import get_method

    data = Path(data)
    methods = list(methods)
    if not methods:
        raise GopiInputError("methods", "give at least one method")
    for m in methods:  # fail fast, in the parent
        if m != GT:
            get_method(m)
    get_generator(cfg.generator)
    if cfg.generator == "diffusion":
        from gopi_geo.generate.diffusion import DiffusionConfig, _check

        _check(DiffusionConfig(model_dir=cfg.diffusion_model))
    cases = list_cases(data, split)[: cfg.limit] if cfg.limit is not None else list_cases(data, split)
    if not cases:
        raise GopiInputError("split", f"no cases in {data}/{split}")
    from gopi_geo.bench.generator.truth import has_truth

    missing = [c for c in cases if not has_truth(c)]
    if missing:
        raise GopiInputError(str(missing[0]), f"has no image truth ({len(missing)} of {len(cases)} cases lack it); write it "
                                              f"with `gopi-geo bench truth --data {data} --split {split}`")
    jobs = [(m, c, _case_key(c, data), cfg) for m in methods for c in cases]
    from tqdm import tqdm

    bar = tqdm(total=len(jobs), unit="case", disable=not progress)
    recs: list = []
    if cfg.workers <= 0:
        for j in jobs:
            recs.extend(_task(j))
            bar.update(1)
    else:
        with mp.get_context("fork").Pool(cfg.workers, maxtasksperchild=None) as pool:
            for r in pool.imap(_task, jobs, chunksize=1):
                recs.extend(r)
                bar.update(1)
    bar.close()
    return recs


def _mean(vals) -> float | None:
    v = [x for x in vals if x is not None and math.isfinite(x)]
    return float(np.mean(v)) if v else None


def summarize(records: list[dict]) -> dict:
    """{method: {scale: {n, errors, mean of each metric}}}; a failed (method, case, scale) counts as
    IoU 0 (no picture), and is left out of the PSNR / SSIM means (reported as ``errors``)."""
    out: dict = {}
    for r in records:
        d = out.setdefault(r["method"], {}).setdefault(f"{r['scale']:g}", {"n": 0, "errors": 0, "_": []})
        d["n"] += 1
        d["errors"] += r["status"] != "ok"
        d["_"].append(r.get("measured"))
    for m, by in out.items():
        for s, d in by.items():
            ms = d.pop("_")
            for k in IOU_KEYS:
                d[k] = _mean([0.0 if x is None else x.get(k) for x in ms])
            for k in IMAGE_KEYS + ("psnr_masked", "ssim_masked"):
                d[k] = _mean([None if x is None else x.get(k) for x in ms])
    return out


def _f(x, nd=3):
    return "—" if x is None else f"{x:.{nd}f}"


def table_md(summary: dict, title: str = "") -> str:
    """The metrics at scale 1 per method (with the masked input's PSNR / SSIM as the floor)."""
    lines = [f"# {title}".rstrip(), "", "| method | n | Proj-Gen IoU | Proj-Gen IoU (segmented) | projection-vs-truth IoU | "
             "PSNR in M (dB) | SSIM in M | fill only: PSNR / SSIM |", "|---|---|---|---|---|---|---|---|"]
    floor = None
    for m, by in summary.items():
        d = by.get("1")
        if d is None:
            continue
        n = f"{d['n']} ({d['errors']} errors)" if d["errors"] else f"{d['n']}"
        lines.append(f"| {m} | {n} | "
                     f"{_f(d['proj_gen_iou'])} | {_f(d['proj_gen_iou_seg'])} | {_f(d['proj_truth_iou'])} | {_f(d['psnr'], 2)} | "
                     f"{_f(d['ssim'])} | {_f(d['psnr_fill'], 2)} / {_f(d['ssim_fill'])} |")
        floor = floor or (d["psnr_masked"], d["ssim_masked"])
    if floor:
        lines.append(f"| masked input (black in M) | | | | | {_f(floor[0], 2)} | {_f(floor[1])} | |")
    return "\n".join(lines) + "\n"


def scale_md(summary: dict, title: str = "") -> str:
    """Proj-Gen mIoU (segmented) and projection-vs-truth mIoU per scale and method."""
    scales = sorted({float(s) for by in summary.values() for s in by})
    head = " | ".join(f"×{s:g}" for s in scales)
    lines = [f"# {title}".rstrip(), ""]
    for key, name in (("proj_gen_iou_seg", "Proj-Gen mIoU (segmented mask)"), ("proj_gen_iou", "Proj-Gen mIoU (generator's mask)"),
                      ("proj_truth_iou", "projection-vs-truth mIoU")):
        lines += [f"**{name}**", "", f"| method | {head} | spread (pp) |", "|---|" + "---|" * (len(scales) + 1)]
        for m, by in summary.items():
            v = [by.get(f"{s:g}", {}).get(key) for s in scales]
            ok = [x for x in v if x is not None]
            spread = f"{100 * (max(ok) - min(ok)):.2f}" if ok else "—"
            lines.append(f"| {m} | " + " | ".join(_f(x) for x in v) + f" | {spread} |")
        lines.append("")
    return "\n".join(lines)


def plot_scale(summary: dict, out, dpi: int = 80) -> Path:
    """scale.png: Proj-Gen mIoU (segmented) and projection-vs-truth mIoU against the scale, a line per method."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    for ax, key, name in ((axes[0], "proj_gen_iou_seg", "Proj-Gen mIoU (segmented)"),
                          (axes[1], "proj_truth_iou", "projection-vs-truth mIoU")):
        lo = 1.0
        for m, by in summary.items():
            sc = sorted(float(s) for s in by)
            y = [by[f"{s:g}"][key] if by[f"{s:g}"][key] is not None else np.nan for s in sc]
            lo = min([lo] + [v for v in y if np.isfinite(v)])
            ax.plot(sc, y, marker="o", label=m)
        ax.set_xlabel("furniture scale")
        ax.set_ylabel(name)
        ax.set_ylim(0 if key == "proj_truth_iou" else max(0.0, lo - 0.05), 1)  # Proj-Gen: zoomed on its range
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    return save_figure(fig, out, dpi)


def scale_experiment(data, split: str, methods, out, cfg: ScaleConfig = ScaleConfig(), progress: bool = True,
                     plots: bool = True) -> dict:
    """Run ``run_scale`` and write results.json, table.md, scale.md and scale.png into ``out``."""
    t0 = time.time()
    recs = run_scale(data, split, methods, cfg, progress)
    summary = summarize(recs)
    out = Path(out)
    res = {"data": str(data), "split": split, "methods": list(methods), "config": asdict(cfg), "seconds": round(time.time() - t0, 1),
           "summary": summary, "records": recs}
    return _write_report(out, res, plots)


def _write_report(out: Path, res: dict, plots: bool) -> dict:
    """Write results.json, table.md, scale.md (and scale.png) of a report ``res`` into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    title = f"{Path(res['data']).name}/{res['split']}, {res['config']['generator']}"
    (out / "results.json").write_text(json.dumps(res, indent=1, default=float))
    (out / "table.md").write_text(table_md(res["summary"], f"Image metrics at scale 1: {title}"))
    (out / "scale.md").write_text(scale_md(res["summary"], f"Scale experiment: {title}"))
    if plots:
        plot_scale(res["summary"], out / "scale.png")
    return res


def merge(reports, out, plots: bool = True) -> dict:
    """Merge the results.json of scale runs on the same cases (other methods, other scales) into one
    report in ``out`` (results.json, table.md, scale.md, scale.png); a (method, case, scale) in several
    reports is taken from the last."""
    recs: dict = {}
    data = split = gen = None
    for r in reports:
        p = Path(r) / "results.json" if Path(r).is_dir() else Path(r)
        if not p.is_file():
            raise GopiInputError(str(p), "missing: not a `gopi-geo bench scale` report")
        res = json.loads(p.read_text())
        g = res["config"]["generator"]
        if gen is not None and (res["data"], res["split"], g) != (data, split, gen):
            raise GopiInputError(str(p), f"is {res['data']}/{res['split']} with {g}, not {data}/{split} with {gen}")
        data, split, gen = res["data"], res["split"], g
        for x in res["records"]:
            recs[(x["method"], x["case"], x["scale"])] = x
    records = sorted(recs.values(), key=lambda x: (x["method"], x["case"], x["scale"]))
    summary = summarize(records)
    res = {"data": data, "split": split, "methods": sorted(summary), "config": {"generator": gen},
           "merged": [str(r) for r in reports], "summary": summary, "records": records}
    return _write_report(Path(out), res, plots)


__all__ = ["GT", "SCALES", "ScaleConfig", "scale_furniture", "run_case", "run_scale", "summarize", "table_md", "scale_md",
           "plot_scale", "scale_experiment", "merge"]
