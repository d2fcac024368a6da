"""`gopi-geo bench compare`: run methods on a benchmark split and write the report (a thin click layer
over ``gopi_geo.bench.compare``)."""
from __future__ import annotations

from pathlib import Path

import click


@click.command("compare")
@click.option("--data", type=click.Path(path_type=Path), required=True, help="Benchmark folder (from `gopi-geo bench make`).")
@click.option("--split", default="test", show_default=True, help="Split to run.")
@click.option("--methods", default="gt,trivial", show_default=True,
              help="Comma-separated method names ('gt' = the reference poses; see gopi_geo.methods) or module:function.")
@click.option("--out", type=click.Path(path_type=Path), required=True, help="Report folder, e.g. reports/NAME/.")
@click.option("--workers", default=2, show_default=True, help="Parallel worker processes (0 = in this process).")
@click.option("--timeout", "timeout_s", default=120.0, show_default=True, help="Per-case limit on the method call, seconds.")
@click.option("--seed", default=0, show_default=True, help="Seed passed to every method call.")
@click.option("--limit", default=None, type=int, help="Only the first N cases of the split.")
@click.option("--no-plots", is_flag=True, help="Skip the PNG curves.")
def compare_cmd(data, split, methods, out, workers, timeout_s, seed, limit, no_plots):
    """Run METHODS on every case of SPLIT under DATA; write placements/, results.json, table.md, plots."""
    from .compare import CompareConfig, compare

    names = [m.strip() for m in methods.split(",") if m.strip()]
    res = compare(data, split, names, out, CompareConfig(workers=workers, timeout_s=timeout_s, seed=seed, limit=limit),
                  plots=not no_plots)
    for m, s in res["summary"].items():
        r = s["rates"]["medium"]
        click.echo(f"{m:>12}: Overall {r['overall']:.1f}  Supp {r['support']:.1f}  Coll {r['collision']:.1f}  "
                   f"Frus {r['frustum']:.1f}  Trans {r['trans']:.1f}  Yaw {r['yaw']:.1f}  "
                   f"({s['error']} errors, {s['timeout']} timeouts of {s['n']})")
    click.echo(f"wrote {Path(out) / 'table.md'}")


@click.command("merge")
@click.argument("reports", nargs=-1, required=True, type=click.Path(path_type=Path, exists=True))
@click.option("--out", type=click.Path(path_type=Path), required=True, help="Report folder to write.")
@click.option("--no-plots", is_flag=True, help="Skip the PNG curves.")
@click.option("--methods", default="", help="Comma-separated methods to keep (default: all of them).")
def merge_cmd(reports, out, no_plots, methods):
    """Merge REPORTS (compare runs of other methods on the same split) into one table and plots."""
    from .compare import merge

    keep = tuple(m.strip() for m in methods.split(",") if m.strip()) or None
    res = merge(reports, out, plots=not no_plots, methods=keep)
    click.echo(f"merged {', '.join(res['methods'])} -> {Path(out) / 'table.md'}")
