"""The ``rstar`` command line: parses, calls the layers, prints, sets the exit code.

Exit codes are part of the contract (docs/architecture.md): 0 success, 1 invalid input or a
violated bound, 2 usage error, 3 a sol that ended in a fault / safe stop, 4 an internal
error (a bug; the message says so, never a traceback), 5 a sol halted in place for an
operator decision (the terrain model's gate permitted no mode). Sub-commands live in the
``cli_*`` modules beside this one, one per verb; they keep heavy imports (matplotlib,
dask, pybullet) inside the command functions so ``rstar --help`` stays fast.
"""

from __future__ import annotations

import errno
import sys
from collections.abc import Sequence

import click

from rstar_exec import __version__
from rstar_exec.diagnostics import Diagnostic, format_json, format_text, sort_key
from rstar_exec.errors import InputError, RstarError

EXIT_OK = 0
EXIT_INVALID = 1
EXIT_USAGE = 2
EXIT_FAULT = 3
EXIT_INTERNAL = 4
EXIT_HALTED = 5


def emit_diagnostics(
    diagnostics: Sequence[Diagnostic], fmt: str = "text", *, err: bool = False
) -> None:
    """Print diagnostics in ``text`` or ``json`` form, sorted by location."""
    ordered = sorted(diagnostics, key=sort_key)
    if fmt == "json":
        click.echo(format_json(ordered), err=err)
    elif ordered:
        click.echo(format_text(ordered), err=err)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="rstar")
def cli() -> None:
    """rstar-exec: validate, uplink and verify per-sol rover sequences with R*."""


def _register() -> None:
    # Closed list of verbs; each module defines exactly one click command or group.
    from rstar_exec import (
        cli_dictionary,
        cli_fprime,
        cli_graph,
        cli_learn,
        cli_uplink,
        cli_validate,
        cli_vv,
    )

    modules = (cli_validate, cli_dictionary, cli_graph, cli_uplink, cli_vv, cli_fprime, cli_learn)
    for module in modules:
        for command in module.COMMANDS:
            cli.add_command(command)


_register()


def main(argv: Sequence[str] | None = None) -> None:
    """Run the CLI and turn every outcome, error or bug into a message and an exit code."""
    try:
        rv = cli.main(
            args=list(argv) if argv is not None else None, prog_name="rstar", standalone_mode=False
        )
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    except click.ClickException as exc:
        exc.show()
        sys.exit(exc.exit_code)
    except click.exceptions.Abort:
        click.echo("rstar: aborted", err=True)
        sys.exit(130)
    except InputError as exc:
        emit_diagnostics(exc.diagnostics, err=True)
        sys.exit(EXIT_INVALID)
    except RstarError as exc:
        click.echo(f"rstar: error: {exc}", err=True)
        sys.exit(EXIT_INVALID)
    except KeyboardInterrupt:
        click.echo("rstar: interrupted", err=True)
        sys.exit(130)
    except BrokenPipeError:
        sys.stderr.close()
        sys.exit(EXIT_OK)
    except OSError as exc:
        if exc.errno == errno.EPIPE:
            sys.exit(EXIT_OK)
        click.echo(f"rstar: error: {exc}", err=True)
        sys.exit(EXIT_INVALID)
    except Exception as exc:  # noqa: BLE001 - the last line of defence: no traceback
        click.echo(
            f"rstar: internal error ({type(exc).__name__}: {exc}); this is a bug, please report it",
            err=True,
        )
        sys.exit(EXIT_INTERNAL)
    sys.exit(rv if isinstance(rv, int) else EXIT_OK)
