"""The executor's options, shared by `place`, `bench make`, `bench compare` and `train scorer`: ``--backend
local|ray``, ``--ray-address``, ``--chunk-size``, ``--shared-fs`` (each command keeps its ``--workers``)."""
from __future__ import annotations

from dataclasses import replace

import click

from ..config import EXECUTOR_BACKENDS, ExecutorConfig


def executor_options(f):
    """Adds --backend, --ray-address, --chunk-size and --shared-fs to a click command (keyword
    arguments ``backend``, ``ray_address``, ``chunk_size``, ``shared_fs``; pass them to ``executor_config``)."""
    f = click.option("--shared-fs", is_flag=True,
                     help="with --backend ray: the workers read the inputs at their paths (a file system shared with "
                          "this machine) instead of receiving them through Ray")(f)
    f = click.option("--chunk-size", default=ExecutorConfig().chunk_size, show_default=True, type=click.IntRange(1),
                     help="tasks per Ray task (fewer when there are too few tasks to keep every worker busy)")(f)
    f = click.option("--ray-address", default=None, metavar="auto|HOST:PORT",
                     help="with --backend ray: join a running Ray cluster (default: start a local instance)")(f)
    f = click.option("--backend", default=ExecutorConfig().backend, show_default=True, type=click.Choice(EXECUTOR_BACKENDS),
                     help="local: processes on this machine; ray: Ray tasks (pip install 'gopi-geo[ray]'); docs/scaling.md")(f)
    return f


def executor_config(backend: str, ray_address, chunk_size: int, shared_fs: bool = False, **fields) -> ExecutorConfig:
    """The ExecutorConfig of a command's options (GopiInputError when ray is asked for and missing)."""
    from ..executor import check_config

    cfg = replace(ExecutorConfig(), backend=backend, ray_address=ray_address, chunk_size=chunk_size,
                  ship_inputs=not shared_fs, **fields)
    check_config(cfg)
    return cfg
