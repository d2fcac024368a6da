"""The `gopi-geo` command line: a thin layer over the library."""
from __future__ import annotations

import sys
from pathlib import Path

import click

from .errors import GopiInputError

EXAMPLE_CASE = Path(__file__).parent / "data" / "example_case"


class _Group(click.Group):
    """Turns GopiInputError into a one-line message and exit code 2 instead of a traceback."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except GopiInputError as exc:
            click.echo(f"error: {exc}", err=True)
            sys.exit(2)


@click.group(cls=_Group)
@click.version_option(package_name="gopi-geo")
def main():
    """gopi-geo: where, in 3D, does this piece of furniture go in this photo?"""


@main.group()
def bench():
    """The synthetic benchmark: generate, show, compare, performance."""


from .bench.cli_compare import compare_cmd as _bench_compare, merge_cmd as _bench_merge  # noqa: E402
bench.add_command(_bench_compare)
bench.add_command(_bench_merge)


from .bench.generator.cli import make_cmd as _bench_make, show_cmd as _bench_show  # noqa: E402
bench.add_command(_bench_make); bench.add_command(_bench_show)  # noqa: E702


from .placer.cli import place_cmd as _place  # noqa: E402
main.add_command(_place)


@main.group()
def train():
    """Train the learned models (the candidate scorer)."""


from .scorer.cli import train_blend_cmd as _train_blend  # noqa: E402
from .scorer.cli import train_ensemble_cmd as _train_ensemble  # noqa: E402
from .scorer.cli import train_scorer_cmd as _train_scorer  # noqa: E402
from .scorer.cli import train_select_cmd as _train_select  # noqa: E402
train.add_command(_train_scorer)
train.add_command(_train_blend)
train.add_command(_train_select)
train.add_command(_train_ensemble)


@main.command()
@click.argument("case_dir", type=click.Path(path_type=Path), default=EXAMPLE_CASE)
@click.option("--out", type=click.Path(path_type=Path), default=Path("runs/inspect.png"), show_default=True,
              help="PNG to write.")
def inspect(case_dir, out):
    """Load CASE_DIR (default: the bundled example) and write a picture of it."""
    import numpy as np

    from .io import load_case
    from .viz import plot_case

    case = load_case(case_dir)
    f = case.furniture
    click.echo(f"{case.name}: scene {case.scene.camera.width}x{case.scene.camera.height}, "
               f"M {case.scene.mask_rect} ({'open' if case.scene.open_mask else 'closed'}); "
               f"furniture {f.category} ({f.support}), {len(f.points)} points, size {np.round(f.size, 3).tolist()} m")
    click.echo(f"wrote {plot_case(case, out)}")


if __name__ == "__main__":
    main()
