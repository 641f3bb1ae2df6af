"""Canonical JSON form of a dictionary and its sha256: the content pin sequences carry.

The hash is of content, not of formatting: keys sorted, no whitespace, UTF-8, floats in
Python's shortest round-trip form, so re-indenting or re-ordering the YAML file keeps the
hash while changing any bound, opcode, event or constant changes it.
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

from pydantic import BaseModel


def canonical_json(model: BaseModel | dict[str, Any]) -> str:
    """Return the canonical JSON text of a model (its JSON-mode dump) or of plain data."""
    data = model.model_dump(mode="json") if isinstance(model, BaseModel) else model
    return json.dumps(
        data, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False
    )


def sha256_of(model: BaseModel | dict[str, Any]) -> str:
    """Return the hex sha256 of :func:`canonical_json` of ``model``."""
    return hashlib.sha256(canonical_json(model).encode("utf-8")).hexdigest()
