"""`rstar validate`: static checks of sequences (dictionary, feasibility, flight rules)."""

from __future__ import annotations

import click


@click.command("validate")
@click.argument("sequences", nargs=-1, required=True,
                type=click.Path(dir_okay=True, allow_dash=False))
@click.option("--dictionary", "dictionary_path", type=click.Path(), default=None,
              help="Dictionary YAML (default: the shipped robosimian one).")
@click.option("--graph", "graph_path", type=click.Path(), default=None,
              help="Feasibility graph YAML (default: the shipped robosimian one).")
@click.option("--format", "fmt", type=click.Choice(["text", "json"]), default="text",
              show_default=True, help="Diagnostics as text lines or a JSON list.")
def validate_command(sequences: tuple[str, ...], dictionary_path: str | None,
                     graph_path: str | None, fmt: str) -> int:
    """Check SEQUENCES statically; exit 0 if every one is valid, 1 if any is not.

    Every problem of every file is reported as path:line:col: error[RULE]: message
    (or a JSON list with --format json). Nothing is executed.
    """
    from rstar_exec.cli import EXIT_INVALID, EXIT_OK, emit_diagnostics
    from rstar_exec.dictionary import load_dictionary
    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.sequence import check_file

    # A dictionary or graph that fails to load raises InputError: cli.main prints it, exit 1.
    dictionary = load_dictionary(dictionary_path)
    graph = load_graph(graph_path)
    diagnostics = []
    for path in sequences:
        diagnostics.extend(check_file(path, dictionary, graph).diagnostics)
    errors = sum(d.severity == "error" for d in diagnostics)
    if fmt == "json":
        emit_diagnostics(diagnostics, "json")
    else:
        emit_diagnostics(diagnostics, "text")
        verdict = "valid" if not errors else f"{errors} error{'s' * (errors != 1)}"
        click.echo(f"{len(sequences)} sequence{'s' * (len(sequences) != 1)} checked: "
                   f"{verdict}", err=True)
    return EXIT_INVALID if errors else EXIT_OK


COMMANDS: list[click.Command] = [validate_command]
