"""`rstar validate`: static checks of sequences (dictionary, feasibility, flight rules)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import click

from rstar_exec.cli_options import DICTIONARY_OPTION, GRAPH_OPTION, PRODUCTS_OPTION

if TYPE_CHECKING:
    from rstar_exec.diagnostics import Diagnostic
    from rstar_exec.sequence import CheckResult


@click.command("validate")
@click.argument(
    "sequences", nargs=-1, required=True, type=click.Path(dir_okay=True, allow_dash=False)
)
@DICTIONARY_OPTION
@GRAPH_OPTION
@PRODUCTS_OPTION
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["text", "json"]),
    default="text",
    show_default=True,
    help="Diagnostics as text lines or a JSON list.",
)
def validate_command(
    sequences: tuple[str, ...],
    dictionary_path: str | None,
    graph_path: str | None,
    products_dir: str | None,
    fmt: str,
) -> int:
    """Check SEQUENCES statically; exit 0 if every one is valid, 1 if any is not.

    A SEQUENCE is YAML, or an F Prime binary F.bin (read with its companion F.bin.yaml).
    Every problem of every file is reported as path:line:col: error[RULE]: message
    (or a JSON list with --format json). Nothing is executed.
    """
    from rstar_exec.cli import EXIT_INVALID, EXIT_OK, emit_diagnostics
    from rstar_exec.dictionary import load_dictionary
    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.interop.fprime_check import check_path

    # A dictionary or graph that fails to load raises InputError: cli.main prints it, exit 1.
    dictionary = load_dictionary(dictionary_path)
    graph = load_graph(graph_path)
    diagnostics: list[Diagnostic] = []
    verdicts = []
    for path in sequences:
        result = check_path(path, dictionary, graph, products_dir)  # YAML, or F Prime .bin
        diagnostics.extend(result.diagnostics)
        verdicts.append(_verdict(path, result))
    errors = sum(d.severity == "error" for d in diagnostics)
    if fmt == "json":
        emit_diagnostics(diagnostics, "json")
    else:
        emit_diagnostics(diagnostics, "text")
        for line in verdicts:  # stderr: stdout carries diagnostics only
            click.echo(line, err=True)
        verdict = "valid" if not errors else f"{errors} error{'s' * (errors != 1)}"
        click.echo(
            f"{len(sequences)} sequence{'s' * (len(sequences) != 1)} checked: {verdict}", err=True
        )
    return EXIT_INVALID if errors else EXIT_OK


def _verdict(path: str, result: CheckResult) -> str:
    """One line per file: valid with the nominal estimate against the budgets, or not."""
    plan = result.plan
    if plan is None:
        n = len(result.diagnostics)
        return f"{path}: invalid ({n} problem{'s' * (n != 1)})"
    output = ""
    est = result.estimate
    if est is not None:
        output = (
            f"{est.unit_steps:,} unit steps, {est.telemetry_rows:,} telemetry rows, "
            f"~{_size(est.output_bytes)} of output (at most {_size(est.worst_output_bytes)}); "
        )
    return (
        f"{path}: valid ({len(plan.commands)} commands; estimate "
        f"{plan.estimated_energy_j:,.0f} of {plan.energy_budget_j:,.0f} J, "
        f"{plan.estimated_duration_s:,.0f} of {plan.duration_budget_s:,.0f} s; "
        f"{output}ends in {plan.end_posture})"
    )


def _size(n: int) -> str:
    for scale, unit in ((1e9, "GB"), (1e6, "MB"), (1e3, "kB")):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n} B"


COMMANDS: list[click.Command] = [validate_command]
