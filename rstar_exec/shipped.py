"""Resolve a shipped name (``slip-rope``) or a path to the YAML file it stands for.

Scenarios and campaigns are named either way on the command line. A name that is neither
a shipped one nor a file is refused with a diagnostic that has no place in a file (line
0: ``rstar: error[RULE]: ...``), lists what is shipped and suggests the nearest.
"""

from __future__ import annotations

import os
from pathlib import Path

from rstar_exec.diagnostics import Diagnostic
from rstar_exec.errors import InputError
from rstar_exec.schema_errors import did_you_mean


def shipped_names(directory: Path) -> tuple[str, ...]:
    """Return the names of the YAML files shipped in ``directory``, sorted."""
    return tuple(sorted(p.stem for p in directory.glob("*.yaml")))


def resolve(name_or_path: str | Path, directory: Path, kind: str, rule: str) -> Path:
    """Return the file a shipped name or a path stands for.

    A bare name (no ``/``, no ``.yaml``) is a shipped one when ``directory`` has it, else
    a file of that name; anything else is a path. A path that exists (whatever it is) is
    returned for the YAML door to judge.

    Raises:
        InputError: ``rule``, when the name is neither shipped nor an existing file.
    """
    text = str(name_or_path)
    names = shipped_names(directory)
    is_name = "/" not in text and not text.endswith((".yaml", ".yml"))
    if isinstance(name_or_path, str) and is_name and text in names:
        return directory / f"{text}.yaml"
    if os.path.lexists(text):
        return Path(name_or_path)
    stem = Path(text).name.removesuffix(".yaml").removesuffix(".yml")
    raise InputError(
        [
            Diagnostic(
                "rstar",
                0,
                0,
                rule,
                f"no {kind} '{text}': it is neither a file nor a shipped {kind} "
                f"(shipped: {', '.join(names)}){did_you_mean(stem, names)}",
            )
        ]
    )
