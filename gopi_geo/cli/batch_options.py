"""The executor's options, shared by `place`, `bench make`, `bench compare` and `train scorer`:
``--backend local|ray``, ``--ray-address``, ``--chunk-size`` (each command keeps its ``--workers``)."""
from __future__ import annotations

from dataclasses import replace

import click

from ..config import EXECUTOR_BACKENDS, ExecutorConfig


def executor_options(f):
    """Adds --backend, --ray-address and --chunk-size to a click command (keyword arguments
    ``backend``, ``ray_address``, ``chunk_size``; pass them to ``executor_config``)."""
    f = click.option("--chunk-size", default=ExecutorConfig().chunk_size, show_default=True, type=click.IntRange(1),
                     help="tasks per Ray task (fewer when there are too few tasks to keep every worker busy)")(f)
    f = click.option("--ray-address", default=None, metavar="auto|HOST:PORT",
                     help="with --backend ray: join a running Ray cluster (default: start a local instance)")(f)
    f = click.option("--backend", default=ExecutorConfig().backend, show_default=True, type=click.Choice(EXECUTOR_BACKENDS),
                     help="local: processes on this machine; ray: Ray tasks (pip install 'gopi-geo[ray]'); docs/scaling.md")(f)
    return f


def executor_config(backend: str, ray_address, chunk_size: int, **fields) -> ExecutorConfig:
    """The ExecutorConfig of a command's options (GopiInputError when ray is asked for and missing)."""
    from ..executor import check_config

    cfg = replace(ExecutorConfig(), backend=backend, ray_address=ray_address, chunk_size=chunk_size, **fields)
    check_config(cfg)
    return cfg
