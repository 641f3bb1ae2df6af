"""Click options that several ``rstar`` verbs share, defined once."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import click

DICTIONARY_OPTION = click.option(
    "--dictionary",
    "dictionary_path",
    type=click.Path(),
    default=None,
    help="Dictionary YAML (default: the shipped robosimian one).",
)

GRAPH_OPTION = click.option(
    "--graph",
    "graph_path",
    type=click.Path(),
    default=None,
    help="Feasibility graph YAML (default: the shipped robosimian one).",
)


def _scheduler_address(ctx: click.Context, param: click.Parameter, value: str | None) -> str | None:
    if value is None:
        return None
    from vv.runner import check_scheduler_address  # numpy-free, but keep --help light

    try:
        return check_scheduler_address(value)
    except ValueError as exc:
        raise click.BadParameter(str(exc), ctx=ctx, param=param) from None


SCHEDULER_OPTION = click.option(
    "--scheduler",
    metavar="ADDRESS",
    default=None,
    callback=_scheduler_address,
    help="Run on the Dask cluster whose scheduler is at ADDRESS (tcp://host:port).",
)

WAIT_WORKERS_OPTION = click.option(
    "--wait-workers",
    "wait_workers",
    type=click.FloatRange(0.1, 3600.0),
    default=30.0,
    show_default=True,
    metavar="SECONDS",
    help="With --scheduler: how long to wait for a first worker before giving up.",
)


CONNECT_TIMEOUT_OPTION = click.option(
    "--connect-timeout",
    "connect_timeout",
    type=click.FloatRange(0.1, 600.0),
    default=10.0,
    show_default=True,
    metavar="SECONDS",
    help="With --scheduler: how long to try to reach the scheduler before giving up.",
)


def check_cluster_options(scheduler: str | None, workers: int | None) -> None:
    """Refuse ``--workers`` with ``--scheduler``, and the cluster options without it (usage)."""
    if scheduler is not None and workers is not None:
        raise click.UsageError("--workers applies to local processes; not with --scheduler")
    ctx = click.get_current_context()
    for name, flag in (
        ("wait_workers", "--wait-workers"),
        ("connect_timeout", "--connect-timeout"),
    ):
        given = ctx.get_parameter_source(name)
        if scheduler is None and given == click.core.ParameterSource.COMMANDLINE:
            raise click.UsageError(f"{flag} applies to --scheduler only")


@contextmanager
def scheduler_errors(scheduler: str | None) -> Iterator[None]:
    """Turn an unreachable Dask scheduler (an ``OSError`` with ``--scheduler``) into exit 1."""
    try:
        yield
    except OSError as exc:
        if scheduler is not None:
            raise click.ClickException(
                f"cannot reach the Dask scheduler {scheduler}: {exc}"
            ) from exc
        raise


PRODUCTS_OPTION = click.option(
    "--products",
    "products_dir",
    type=click.Path(file_okay=False, exists=True),
    default=None,
    help="Folder of the model products SELECTOR_SET names (default: the sequence's folder).",
)
"""``--products DIR``: where uplinked model products are (``rstar validate`` and ``uplink``)."""
