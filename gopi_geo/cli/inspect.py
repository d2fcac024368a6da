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

    from ..errors import GopiInputError
    from ..io.atomic import atomic_write

    if out.suffix.lower() != ".png":
        raise GopiInputError("--out", f"{out}: the picture is a PNG: give a path ending in .png")
    blocked = next((p for p in out.parents if p.exists() and not p.is_dir()), None)
    if blocked is not None:
        raise GopiInputError("--out", f"cannot write {out}: {blocked} is a file, not a folder")
    case = load_case(case_dir)
    f = case.furniture
    click.echo(f"{case.name}: scene {case.scene.camera.width}x{case.scene.camera.height}, "
               f"M {case.scene.mask_rect} ({'open' if case.scene.open_mask else 'closed'}); "
               f"furniture {f.category} ({f.support}), {len(f.points)} points, size {np.round(f.size, 3).tolist()} m")
    try:  # atomically: a failed write leaves no torn PNG
        atomic_write(out, lambda tmp: plot_case(case, tmp))
    except OSError as exc:
        raise GopiInputError("--out", f"cannot write {out}: {exc.strerror or exc}") from None
    click.echo(f"wrote {out}")
