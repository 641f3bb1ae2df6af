"""Load a command dictionary from YAML (the shipped ``robosimian`` one by default)."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from pydantic import ValidationError

from rstar_exec.dictionary.model import Dictionary
from rstar_exec.errors import InputError
from rstar_exec.schema_errors import ErrorDict, located
from rstar_exec.yamlio import Document, load_file, load_text

DATA_DIR = Path(__file__).resolve().parent / "data"
DEFAULT_DICTIONARY_PATH = DATA_DIR / "robosimian.yaml"


def _rule(err: ErrorDict) -> str:
    return "dictionary-duplicate" if err["type"] == "dictionary_duplicate" else "dictionary-schema"


def dictionary_from_document(doc: Document) -> Dictionary:
    """Build a :class:`Dictionary` from read YAML.

    Raises:
        InputError: with every located problem pydantic found.
    """
    if isinstance(doc.data, dict) and "sha256" in doc.data:
        raise InputError(
            [
                doc.diagnostic(
                    ("sha256",),
                    "dictionary-schema",
                    "sha256 is computed from the content, not written",
                    key=True,
                )
            ]
        )
    try:
        model = Dictionary.model_validate(doc.data)
    except ValidationError as exc:
        raise InputError(located(doc, exc, _rule, model=Dictionary)) from None
    return model


def load_dictionary(path: str | Path | None = None) -> Dictionary:
    """Load and check a dictionary file; ``None`` gives the shipped ``robosimian`` one.

    Raises:
        InputError: the file is not a valid dictionary (every problem, located).
    """
    if path is None:
        return _shipped()
    return dictionary_from_document(load_file(path))


def load_dictionary_text(text: str, path: str = "<string>") -> Dictionary:
    """Load a dictionary from YAML text (tests and tools)."""
    return dictionary_from_document(load_text(text, path))


@lru_cache(maxsize=1)
def _shipped() -> Dictionary:
    # The shipped file is package data; read it once per process (it is frozen).
    return dictionary_from_document(load_file(DEFAULT_DICTIONARY_PATH))
