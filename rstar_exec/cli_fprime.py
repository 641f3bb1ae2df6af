"""F Prime verbs: `rstar dictionary export`, `rstar sequence export`, `rstar events export`.

The formats are written by :mod:`rstar_exec.interop` without F Prime's packages; the
optional ``[fprime]`` extra only brings F Prime's own tools to read them.
"""

from __future__ import annotations

import json
from pathlib import Path

import click

from rstar_exec.atomicfile import write_atomic
from rstar_exec.cli_options import DICTIONARY_OPTION


def _write(out: str | None, text: str) -> None:
    """Print ``text``, or write it atomically to ``out`` (a folder that must exist)."""
    if out is None:
        click.echo(text, nl=False)
        return
    target = Path(out)
    if not target.parent.resolve().is_dir():
        raise click.ClickException(f"the folder of --out {target} does not exist")
    try:
        write_atomic(target, text)
    except OSError as exc:
        raise click.ClickException(f"cannot write {target}: {exc.strerror or exc}") from None
    click.echo(str(target), err=True)


@click.command("export")
@DICTIONARY_OPTION
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["fprime-json"]),
    required=True,
    help="fprime-json: F Prime's JSON flight dictionary (what fprime-gds and fprime-seqgen read).",
)
@click.option(
    "--out", type=click.Path(dir_okay=False), default=None, help="File (default: stdout)."
)
def dictionary_export_command(dictionary_path: str | None, fmt: str, out: str | None) -> int:
    """Export the command dictionary in another ground system's format."""
    from rstar_exec.dictionary import load_dictionary
    from rstar_exec.interop.fprime_json import export_dictionary
    from rstar_exec.interop.fprime_types import Unexpressible

    dictionary = load_dictionary(dictionary_path)
    try:
        body = export_dictionary(dictionary)
    except Unexpressible as exc:
        raise click.ClickException(f"cannot export to {fmt}: {exc}") from None
    _write(out, json.dumps(body, indent=2) + "\n")
    return 0


@click.group("sequence")
def sequence_group() -> None:
    """Convert sequences to other ground systems' formats."""


@sequence_group.command("export")
@click.argument("sequence", type=click.Path(dir_okay=False))
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["fprime-seq"]),
    required=True,
    help="fprime-seq: F Prime's text sequence, compiled by fprime-seqgen to a .bin.",
)
@click.option(
    "--out",
    type=click.Path(dir_okay=False),
    default=None,
    help="F.seq to write (default: stdout); its companion F.bin.yaml is written beside it.",
)
@click.option(
    "--companion/--no-companion",
    default=True,
    show_default=True,
    help="With --out: also write F.bin.yaml (name, sol, budgets, hazard acknowledgements).",
)
def sequence_export_command(sequence: str, fmt: str, out: str | None, companion: bool) -> int:
    """Export SEQUENCE (validated first) as an F Prime text sequence.

    `fprime-seqgen --dictionary DICT.json F.seq F.bin` compiles it, with DICT.json from
    `rstar dictionary export --format fprime-json`; `rstar uplink F.bin` runs the result,
    reading F.bin.yaml for what the binary cannot hold. Exit 1 when SEQUENCE is invalid
    or holds a value the .seq grammar cannot write; nothing is written then.
    """
    import yaml

    from rstar_exec.cli import EXIT_INVALID, emit_diagnostics
    from rstar_exec.dictionary import load_dictionary
    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.interop.fprime_check import companion_path
    from rstar_exec.interop.fprime_seq import companion as companion_of
    from rstar_exec.interop.fprime_seq import to_seq
    from rstar_exec.sequence import check_file

    dictionary = load_dictionary()
    result = check_file(sequence, dictionary, load_graph())
    if result.plan is None:
        emit_diagnostics(result.diagnostics, err=True)
        click.echo(f"rstar sequence export: {sequence} is invalid; nothing written", err=True)
        return EXIT_INVALID
    text = to_seq(result.plan, dictionary)  # InputError: located, exit 1, nothing written
    _write(out, text)
    if out is not None and companion:
        side = companion_path(Path(out).with_suffix(".bin"))
        header = (
            "# rstar-exec companion of an F Prime binary sequence: what the .bin cannot hold.\n"
        )
        body = yaml.safe_dump(companion_of(result.plan), sort_keys=False, allow_unicode=True)
        _write(str(side), header + body)
    elif any(c.ack_hazard for c in result.plan.commands):
        click.echo(
            "rstar sequence export: hazardous commands: give --out so the companion "
            "F.bin.yaml with their acknowledgements is written",
            err=True,
        )
    return 0


@click.group("events")
def events_group() -> None:
    """Convert a sol's event log to other ground systems' formats."""


@events_group.command("export")
@click.argument("events", type=click.Path(dir_okay=False))
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["fprime", "fprime-csv"]),
    required=True,
    help="fprime: the lines of F Prime GDS's event.log; fprime-csv: its verbose CSV form.",
)
@click.option(
    "--out", type=click.Path(dir_okay=False), default=None, help="File (default: stdout)."
)
def events_export_command(events: str, fmt: str, out: str | None) -> int:
    """Export EVENTS (an uplink's events.jsonl) as F Prime's GDS logs events."""
    from rstar_exec.dictionary import load_dictionary
    from rstar_exec.interop.fprime_events import to_fprime_log

    _write(out, to_fprime_log(events, load_dictionary(), fmt))
    return 0


COMMANDS: list[click.Command] = [sequence_group, events_group]
