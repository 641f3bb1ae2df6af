"""Click options that several ``rstar`` verbs share, defined once."""

from __future__ import annotations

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
