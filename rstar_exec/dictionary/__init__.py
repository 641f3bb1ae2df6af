"""The command dictionary: what ground may command and what the executive may report.

``load_dictionary()`` gives the shipped RoboSimian dictionary; ``Dictionary.sha256`` is
the hash of its canonical JSON form, which a sequence may pin.
"""

from rstar_exec.dictionary.canonical import canonical_json, sha256_of
from rstar_exec.dictionary.loader import (
    DEFAULT_DICTIONARY_PATH,
    dictionary_from_document,
    load_dictionary,
    load_dictionary_text,
)
from rstar_exec.dictionary.model import (
    ArgDef,
    Command,
    Constants,
    Dictionary,
    EventDef,
    Precondition,
    TelemetryChannel,
)

__all__ = [
    "DEFAULT_DICTIONARY_PATH",
    "ArgDef",
    "Command",
    "Constants",
    "Dictionary",
    "EventDef",
    "Precondition",
    "TelemetryChannel",
    "canonical_json",
    "dictionary_from_document",
    "load_dictionary",
    "load_dictionary_text",
    "sha256_of",
]
