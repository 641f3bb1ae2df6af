"""`rstar graph show|path|dot|check`: inspect the feasibility graph."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import click

from rstar_exec.atomicfile import default_file_mode, write_atomic
from rstar_exec.errors import InputError

_GRAPH_OPTION = click.option(
    "--graph",
    "graph_path",
    type=click.Path(),
    default=None,
    help="Graph YAML (default: the shipped robosimian one).",
)
_FORMAT_OPTION = click.option(
    "--format", "fmt", type=click.Choice(["text", "json"]), default="text", show_default=True
)


@click.group("graph")
def graph_group() -> None:
    """Inspect the feasibility graph of postures and primitives (seed 002, Fig. 4)."""


@graph_group.command("show")
@_GRAPH_OPTION
@_FORMAT_OPTION
def show_command(graph_path: str | None, fmt: str) -> int:
    """Print the graph: modes with their posture and primitive, postures, transitions."""
    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.feasibility_graph.render import graph_to_dict, graph_to_text

    graph = load_graph(graph_path)
    if fmt == "json":
        click.echo(json.dumps(graph_to_dict(graph), indent=2))
    else:
        click.echo(graph_to_text(graph))
    return 0


@graph_group.command("path")
@click.argument("start")
@click.argument("end")
@click.option(
    "--by",
    "weight",
    type=click.Choice(["energy", "duration"]),
    default="energy",
    show_default=True,
    help="Cheapest by nominal energy or by duration.",
)
@_GRAPH_OPTION
@_FORMAT_OPTION
def path_command(start: str, end: str, weight: str, graph_path: str | None, fmt: str) -> int:
    """Print the cheapest chain of transitions from posture START to posture END.

    A mode name (DRIVE, WALK, ...) stands for the posture its primitive starts in.
    Exit 1 with a message for an unknown posture or an unreachable one.
    """
    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.feasibility_graph.render import path_to_dict, path_to_text

    graph = load_graph(graph_path)

    def resolve(name: str) -> str:
        return graph.mode_posture(name) if name in graph.modes else name

    path = graph.shortest_path(resolve(start), resolve(end), weight)
    if fmt == "json":
        click.echo(json.dumps(path_to_dict(path, weight), indent=2))
    else:
        click.echo(path_to_text(path, weight))
    return 0


_IMAGE_SUFFIXES = frozenset({".png", ".svg", ".pdf", ".jpg", ".jpeg", ".gif"})


@graph_group.command("dot")
@_GRAPH_OPTION
@click.option(
    "--out",
    "out_path",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write the DOT text to this file (default: print it), e.g. g.dot; with "
    "Graphviz's `dot` on PATH, also render a PNG beside it (same name, .png). "
    "An image name (g.png) is refused: it would be the DOT text.",
)
@click.option(
    "--png/--no-png",
    default=True,
    show_default=True,
    help="Render the PNG when --out is given and `dot` is installed.",
)
def dot_command(graph_path: str | None, out_path: str | None, png: bool) -> int:
    """Export the graph as Graphviz DOT text (and a PNG if Graphviz is installed)."""
    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.feasibility_graph.render import to_dot

    if out_path is not None and Path(out_path).suffix.lower() in _IMAGE_SUFFIXES:
        stem = Path(out_path).with_suffix(".dot")
        raise click.UsageError(
            f"--out names the DOT text file, and {out_path} is an image name; write "
            f"--out {stem} (the PNG is rendered beside it, as "
            f"{stem.with_suffix('.png')}, when Graphviz is installed)"
        )
    text = to_dot(load_graph(graph_path))
    if out_path is None:
        click.echo(text, nl=False)
        return 0
    target = Path(out_path)
    write_atomic(target, text)
    click.echo(f"wrote {target}")
    if not png:
        return 0
    dot = shutil.which("dot")
    if dot is None:
        click.echo("Graphviz `dot` is not installed: no PNG rendered", err=True)
        return 0
    image = target.with_suffix(".png")
    fd, tmp = tempfile.mkstemp(prefix=f".{image.name}.", dir=image.parent or Path("."))
    os.fchmod(fd, default_file_mode())
    os.close(fd)
    try:
        done = subprocess.run(
            [dot, "-Tpng", "-o", tmp, str(target)],
            capture_output=True,
            text=True,
            timeout=120,
            check=False,
        )
        if done.returncode != 0:
            click.echo(f"rstar: error: dot failed: {done.stderr.strip()}", err=True)
            return 1
        os.replace(tmp, image)
    except subprocess.TimeoutExpired:
        click.echo("rstar: error: dot did not finish within 120 s", err=True)
        return 1
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    click.echo(f"wrote {image}")
    return 0


@graph_group.command("check")
@click.argument("files", nargs=-1, required=True, type=click.Path())
@click.option(
    "--dictionary",
    "dictionary_path",
    type=click.Path(),
    default=None,
    help="Also check each valid graph against this dictionary YAML.",
)
@_FORMAT_OPTION
def check_command(files: tuple[str, ...], dictionary_path: str | None, fmt: str) -> int:
    """Validate graph files; print every located diagnostic. Exit 0 valid, 1 invalid."""
    from rstar_exec.cli import emit_diagnostics
    from rstar_exec.feasibility_graph import check_against_dictionary, parse_document
    from rstar_exec.yamlio import load_file

    dictionary = None
    if dictionary_path is not None:
        from rstar_exec.dictionary import load_dictionary

        dictionary = load_dictionary(dictionary_path)
    found = []
    for name in files:
        try:
            graph, problems = parse_document(load_file(name))
        except InputError as exc:
            graph, problems = None, list(exc.diagnostics)
        found.extend(problems)
        if graph is not None and dictionary is not None:
            found.extend(check_against_dictionary(graph, dictionary))
    emit_diagnostics(found, fmt)
    return 1 if any(d.severity == "error" for d in found) else 0


COMMANDS: list[click.Command] = [graph_group]
