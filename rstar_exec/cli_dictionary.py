"""`rstar dictionary show|schema`: print the command dictionary, export JSON Schemas."""

from __future__ import annotations

import json
from pathlib import Path

import click

from rstar_exec.atomicfile import write_atomic
from rstar_exec.cli_fprime import dictionary_export_command
from rstar_exec.cli_options import DICTIONARY_OPTION


@click.group("dictionary")
def dictionary_group() -> None:
    """Inspect the command dictionary."""


@dictionary_group.command("show")
@DICTIONARY_OPTION
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["text", "json"]),
    default="text",
    show_default=True,
    help="A readable listing, or the canonical JSON form.",
)
def show_command(dictionary_path: str | None, fmt: str) -> int:
    """Print the dictionary: commands and their arguments, events, telemetry, constants."""
    from rstar_exec.dictionary import load_dictionary
    from rstar_exec.dictionary.listing import render_text

    dictionary = load_dictionary(dictionary_path)
    if fmt == "json":
        body = {"sha256": dictionary.sha256, **dictionary.model_dump(mode="json")}
        click.echo(json.dumps(body, indent=2, sort_keys=False))
    else:
        click.echo(render_text(dictionary))
    return 0


@dictionary_group.command("schema")
@DICTIONARY_OPTION
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False),
    default=None,
    help="Write dictionary.schema.json, dictionary-listing.schema.json and "
    "sequence.schema.json here (default: print all three as one JSON object).",
)
def schema_command(dictionary_path: str | None, out_dir: str | None) -> int:
    """Export JSON Schemas (draft 2020-12) of the dictionary and sequence formats.

    dictionary.schema.json checks a dictionary file; dictionary-listing.schema.json the
    output of `rstar dictionary show --format json`; sequence.schema.json a sequence
    written against this dictionary (types, ranges, enums, hazards, the pin).
    """
    from rstar_exec.dictionary import load_dictionary
    from rstar_exec.dictionary.schema import dictionary_schema, sequence_schema

    dictionary = load_dictionary(dictionary_path)
    schemas = {
        "dictionary.schema.json": dictionary_schema(),
        "dictionary-listing.schema.json": dictionary_schema(listing=True),
        "sequence.schema.json": sequence_schema(dictionary),
    }
    if out_dir is None:
        click.echo(
            json.dumps(
                {name.removesuffix(".schema.json"): schema for name, schema in schemas.items()},
                indent=2,
            )
        )
        return 0
    target = Path(out_dir)
    try:
        target.mkdir(parents=True, exist_ok=True)
        for name, schema in schemas.items():
            write_atomic(target / name, json.dumps(schema, indent=2) + "\n")
    except OSError as exc:
        raise click.ClickException(
            f"cannot write schemas to {target}: {exc.strerror or exc}"
        ) from None
    for name in schemas:
        click.echo(str(target / name))
    return 0


# `rstar dictionary export` (F Prime JSON) lives with the other F Prime verbs.
dictionary_group.add_command(dictionary_export_command)

COMMANDS: list[click.Command] = [dictionary_group]
