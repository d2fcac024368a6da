"""The `gopi-geo` command line: a thin layer over the library, one module per command group
(place, inspect, bench, train). The only part of gopi_geo/ that imports gopi_geo.bench and
gopi_geo.scorer (it sits above them)."""
from __future__ import annotations

import sys

import click

from ..errors import GopiInputError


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


from .bench import bench  # noqa: E402
from .imports import import_cmd  # noqa: E402
from .inspect import inspect_cmd  # noqa: E402
from .place import place_cmd  # noqa: E402
from .train import train  # noqa: E402

main.add_command(place_cmd)
main.add_command(inspect_cmd)
main.add_command(bench)
main.add_command(train)
main.add_command(import_cmd)

if __name__ == "__main__":
    main()
