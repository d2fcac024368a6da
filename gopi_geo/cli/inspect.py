"""`gopi-geo inspect`: a picture of a case's inputs."""
from __future__ import annotations

from pathlib import Path

import click

EXAMPLE_CASE = Path(__file__).resolve().parent.parent / "data" / "example_case"


@click.command("inspect")
@click.argument("case_dir", type=click.Path(path_type=Path), default=EXAMPLE_CASE)
@click.option("--out", type=click.Path(path_type=Path, dir_okay=False), default=Path("runs/inspect.png"),
              show_default=True, help="PNG to write.")
def inspect_cmd(case_dir, out):
    """Load CASE_DIR (default: the bundled example) and write a picture of it."""
    import numpy as np

    from ..io import load_case
    from ..viz import plot_case

    case = load_case(case_dir)
    f = case.furniture
    click.echo(f"{case.name}: scene {case.scene.camera.width}x{case.scene.camera.height}, "
               f"M {case.scene.mask_rect} ({'open' if case.scene.open_mask else 'closed'}); "
               f"furniture {f.category} ({f.support}), {len(f.points)} points, size {np.round(f.size, 3).tolist()} m")
    click.echo(f"wrote {plot_case(case, out)}")
