"""JSON Schemas (draft 2020-12) of the dictionary format and of a dictionary's sequences.

Three schemas, for editors (VS Code's YAML extension, say) and for any validator:

* ``dictionary``: a dictionary file as written (commands, events and channels keyed by
  name, so an entry's own ``name`` is optional; the file carries no ``sha256``).
* ``dictionary-listing``: what ``rstar dictionary show --format json`` prints: the same
  content with every field filled in (defaults, ``name`` in every entry) plus the
  ``sha256`` the loader computes. It is the dictionary schema with one more required key.
* ``sequence``: a sequence written against one dictionary, pinned to its name and version.
  Each command entry is checked against its own command's definition by ``if``/``then``
  on the ``cmd`` constant, so a validator names the real problem (a value above its
  maximum, a missing argument) instead of reporting that some other command was expected.

The constraints come from the same places the checker's come from: the dictionary
models' pydantic schemas (patterns, bounds) and the dictionary's own arguments. What a
schema cannot say -- the feasibility walk, the budgets, YAML-level rules, a key equal to
its entry's ``name``, min <= max -- stays with ``rstar validate`` and the loader.
"""

from __future__ import annotations

import copy
from typing import Any

from rstar_exec.dictionary.model import ArgDef, Command, Dictionary

SCHEMA_DRAFT = "https://json-schema.org/draft/2020-12/schema"
FORMAT_VERSION = 1  # of these schemas' layout; a dictionary's own version is its content's
ACK_MIN_CHARS = 8  # the checker's rule: "ok" is not a reason (rstar_exec/sequence/commands.py)
ACK_MAX_CHARS = 500

# One sentence per field of the dictionary format; a test holds that none is missing.
_FIELD_TEXT: dict[str, dict[str, str]] = {
    "Dictionary": {
        "name": "Dictionary id that sequences pin (lower case).",
        "version": "Version of this dictionary's content; sequences pin it.",
        "description": "What the dictionary is for.",
        "constants": "Constants the executive and the checker share.",
        "commands": "Commands ground may send, keyed by mnemonic.",
        "events": "Event records (EVRs) the executive may emit, keyed by name.",
        "telemetry": "Telemetry channels the executive writes, keyed by channel name.",
        "sha256": "Hex sha256 of the canonical JSON content (computed by the loader).",
    },
    "Constants": {
        "xi_min_m": "Smallest distance increment a cost is divided by: C = E / max(xi, xi_min).",
        "no_progress_distance_m": "Fault when less than this is gained in no_progress_time_s.",
        "no_progress_time_s": "Window of the no-progress fault rule.",
        "sol_energy_budget_j": "Energy budget of a sol whose sequence states none.",
        "sol_duration_budget_s": "Duration budget of a sol whose sequence states none.",
        "alpha": "R* step size (eq. 11) at cold start.",
        "delta": "R* dead-band of the delta-tolerance function (eq. 10), J/m.",
        "lam": "R* latching strength lambda (eq. 15), J/m.",
        "rho": "R* lower-bound learning rate (eq. 19).",
        "max_sequence_commands": "Most commands one sequence may hold.",
        "max_sol_unit_steps": "Most unit primitives a sol may be planned to run (nominal).",
        "max_sol_output_bytes": "Most bytes of events and telemetry a sol may be projected "
        "to write (worst case).",
    },
    "Command": {
        "name": "The mnemonic (optional in a file: the key is the name).",
        "opcode": "Numeric opcode, unique in the dictionary.",
        "category": "Which layer runs it: mobility, posture, rstar, system or manual.",
        "description": "What the command does.",
        "args": "Typed arguments, keyed by name.",
        "hazardous": "Whether a sequence must acknowledge it (ack_hazard).",
        "hazard_reason": "Why it is hazardous; required exactly when hazardous is true.",
        "preconditions": "At most one posture the executive moves to before running it.",
    },
    "ArgDef": {
        "name": "The argument's name (optional in a file: the key is the name).",
        "type": "Value type: int, float, bool, enum or string.",
        "description": "What the argument means.",
        "required": "Whether a sequence must give it (default true).",
        "default": "Value used when an optional argument is omitted; null: none.",
        "min": "Smallest accepted value (numbers only, required for them).",
        "max": "Largest accepted value (numbers only, required for them).",
        "units": "Units of the value, e.g. m, s, J/m.",
        "values": "Accepted names of an enum argument.",
        "max_length": "Longest accepted string (string arguments only, required for them).",
    },
    "Precondition": {
        "posture": "The posture the command needs.",
        "description": "Why it needs it.",
    },
    "EventDef": {
        "name": "The event's name (optional in a file: the key is the name).",
        "id": "Stable numeric event id, unique in the dictionary.",
        "severity": "F Prime style severity.",
        "format": "Message text with plain {name} fields filled from the event's arguments.",
    },
    "TelemetryChannel": {
        "name": "The channel's name (optional in a file: the key is the name).",
        "type": "Value type: int, float, enum or string.",
        "units": "Units of the value.",
        "description": "What the channel carries.",
        "min": "Smallest expected value, if bounded.",
        "max": "Largest expected value, if bounded.",
        "values": "Names an enum channel takes.",
    },
}
_KEYED = ("Command", "ArgDef", "EventDef", "TelemetryChannel")  # entries keyed by name

# Cross-field rules of ArgDef and Command (model.py's validators) that JSON Schema can say.
_NUMERIC = {"properties": {"type": {"enum": ["int", "float"]}}, "required": ["type"]}
_ARG_RULES = [
    {
        "if": _NUMERIC,
        "then": {
            "required": ["min", "max"],
            "properties": {"min": {"type": "number"}, "max": {"type": "number"}},
        },
        "else": {"properties": {"min": {"type": "null"}, "max": {"type": "null"}}},
    },
    {
        "if": {"properties": {"type": {"const": "enum"}}, "required": ["type"]},
        "then": {
            "required": ["values"],
            "properties": {"values": {"minItems": 1, "uniqueItems": True}},
        },
        "else": {"properties": {"values": {"maxItems": 0}}},
    },
    {
        "if": {"properties": {"type": {"const": "string"}}, "required": ["type"]},
        "then": {"required": ["max_length"], "properties": {"max_length": {"type": "integer"}}},
        "else": {"properties": {"max_length": {"type": "null"}}},
    },
    {  # a required argument has no default
        "if": {"properties": {"required": {"const": False}}, "required": ["required"]},
        "else": {"properties": {"default": {"type": "null"}}},
    },
]
_COMMAND_RULES = [
    {
        "if": {"properties": {"hazardous": {"const": True}}, "required": ["hazardous"]},
        "then": {"required": ["hazard_reason"], "properties": {"hazard_reason": {"minLength": 1}}},
        "else": {"properties": {"hazard_reason": {"maxLength": 0}}},
    }
]


def _tidy(node: dict[str, Any], texts: dict[str, str]) -> None:
    """Describe every property, drop pydantic's titles and ``default: null``, key maps."""
    node.pop("title", None)
    for name, prop in node.get("properties", {}).items():
        prop.pop("title", None)
        if prop.get("default", 0) is None:
            prop.pop("default")  # "no default" is said by not being required
        prop["description"] = texts[name]
        patterns = prop.pop("patternProperties", None)
        if patterns:  # a map keyed by name: every key must match, every value is an entry
            ((pattern, entry),) = patterns.items()
            prop["propertyNames"] = {**prop.get("propertyNames", {}), "pattern": pattern}
            prop["additionalProperties"] = entry


def dictionary_schema(*, listing: bool = False) -> dict[str, Any]:
    """Return the JSON Schema of a dictionary file, or of ``show --format json``'s output.

    Args:
        listing: describe ``rstar dictionary show --format json`` (adds the required
            ``sha256``) instead of a dictionary file.
    """
    schema = copy.deepcopy(Dictionary.model_json_schema(mode="validation"))
    defs = schema.pop("$defs")
    for name, node in defs.items():
        _tidy(node, _FIELD_TEXT[name])
        if name in _KEYED:
            node["required"] = [r for r in node["required"] if r != "name"]
    defs["ArgDef"]["allOf"] = _ARG_RULES
    defs["Command"]["allOf"] = _COMMAND_RULES
    _tidy(schema, _FIELD_TEXT["Dictionary"])
    kind = "dictionary-listing" if listing else "dictionary"
    if listing:
        schema["properties"]["sha256"] = {
            "type": "string",
            "pattern": "^[0-9a-f]{64}$",
            "description": _FIELD_TEXT["Dictionary"]["sha256"],
        }
        schema["required"] = ["sha256", *schema["required"]]
        schema["description"] = (
            "Output of `rstar dictionary show --format json`: a dictionary with every "
            "field filled in, plus its content hash."
        )
    else:
        schema["description"] = (
            "An rstar-exec command dictionary file (YAML or JSON). Commands, events and "
            "telemetry channels are keyed by name; the loader computes the sha256."
        )
    return {
        "$schema": SCHEMA_DRAFT,
        "$id": f"urn:rstar-exec:schema:{kind}:{FORMAT_VERSION}",
        "title": f"rstar-exec {kind}",
        **schema,
        "$defs": defs,
    }


def _arg_schema(arg: ArgDef) -> dict[str, Any]:
    """Return the schema of one argument value, described by the dictionary's own text."""
    units = f" [{arg.units}]" if arg.units else ""
    text = (arg.description or arg.describe()) + units
    out: dict[str, Any]
    if arg.type == "float":
        out = {"type": "number", "minimum": arg.min, "maximum": arg.max}
    elif arg.type == "int":
        out = {"type": "integer", "minimum": int(arg.min or 0), "maximum": int(arg.max or 0)}
    elif arg.type == "bool":
        out = {"type": "boolean"}
    elif arg.type == "enum":
        out = {"type": "string", "enum": list(arg.values)}
    else:
        out = {"type": "string", "maxLength": arg.max_length}
    if not arg.required:
        text += "; optional, " + (
            f"default {arg.default!r}" if arg.default is not None else "omitted: unchanged"
        )
        if arg.default is not None:
            out["default"] = arg.default
    return {"description": text, **out}


def _command_schemas(name: str, cmd: Command) -> dict[str, dict[str, Any]]:
    """Return the ``$defs`` entries of one command: the entry and its arguments."""
    args = {
        "type": "object",
        "description": f"Arguments of {name}.",
        "additionalProperties": False,
        "properties": {a: _arg_schema(d) for a, d in cmd.args.items()},
        "required": [a for a, d in cmd.args.items() if d.required],
    }
    properties: dict[str, Any] = {
        "cmd": {"const": name, "description": cmd.description or name},
        "args": {"$ref": f"#/$defs/{name}_Args", "description": f"Arguments of {name}."},
    }
    required = ["cmd"] + (["args"] if args["required"] else [])
    if cmd.hazardous:
        properties["ack_hazard"] = {
            "type": "string",
            "minLength": ACK_MIN_CHARS,
            "maxLength": ACK_MAX_CHARS,
            "description": f"Required: why this hazardous command is safe on this sol "
            f"(hazard: {cmd.hazard_reason}).",
        }
        required.append("ack_hazard")
    entry = {
        "type": "object",
        "description": cmd.description or name,
        "additionalProperties": False,
        "properties": properties,
        "required": required,
    }
    return {name: entry, f"{name}_Args": args}


def sequence_schema(dictionary: Dictionary) -> dict[str, Any]:
    """Return the JSON Schema of a sequence file written against ``dictionary``."""
    # Imported here: the sequence layer depends on the dictionary, not the reverse.
    from rstar_exec.sequence.model import SequenceHeader

    header = copy.deepcopy(SequenceHeader.model_json_schema(mode="validation"))
    hdefs = header.pop("$defs")
    _tidy(hdefs["Budgets"], _HEADER_TEXT["Budgets"])
    pin = hdefs["DictionaryPin"]
    _tidy(pin, _HEADER_TEXT["DictionaryPin"])
    pin["properties"]["name"] = {"const": dictionary.name, "description": "Dictionary name."}
    pin["properties"]["version"] = {
        "const": dictionary.version,
        "description": "Dictionary version.",
    }
    _tidy(header, _HEADER_TEXT["SequenceHeader"])
    props = header["properties"]
    props["dictionary"] = {**pin, "description": _HEADER_TEXT["SequenceHeader"]["dictionary"]}
    props["budgets"] = {
        **hdefs["Budgets"],
        "description": _HEADER_TEXT["SequenceHeader"]["budgets"],
    }
    names = list(dictionary.commands)
    props["commands"] = {
        "type": "array",
        "description": _HEADER_TEXT["SequenceHeader"]["commands"],
        "minItems": 1,
        "maxItems": dictionary.constants.max_sequence_commands,
        "items": {"$ref": "#/$defs/command"},
    }
    defs: dict[str, Any] = {
        "command": {
            "type": "object",
            "description": "One command: its mnemonic in cmd, then that command's fields.",
            "required": ["cmd"],
            "properties": {"cmd": {"enum": names, "description": "The command's mnemonic."}},
            # Branch on the cmd constant: only the named command's definition applies.
            "allOf": [
                {
                    "if": {"properties": {"cmd": {"const": n}}, "required": ["cmd"]},
                    "then": {"$ref": f"#/$defs/{n}"},
                }
                for n in names
            ],
        }
    }
    for name, cmd in dictionary.commands.items():
        defs.update(_command_schemas(name, cmd))
    return {
        "$schema": SCHEMA_DRAFT,
        "$id": f"urn:rstar-exec:schema:sequence:{dictionary.name}:{dictionary.version}",
        "title": f"rstar-exec sequence for dictionary {dictionary.name} v{dictionary.version}",
        "description": "A per-sol sequence. The schema checks types, ranges, enums, hazard "
        "acknowledgements and the dictionary pin; `rstar validate` also checks "
        "the feasibility graph and the budgets.",
        **header,
        "$defs": defs,
    }


_HEADER_TEXT: dict[str, dict[str, str]] = {
    "SequenceHeader": {
        "sequence": "The sequence's name (lower case, digits, . _ -).",
        "sol": "The sol this sequence is for.",
        "dictionary": "The dictionary the sequence was written against.",
        "description": "What the sol is for.",
        "start_posture": "Posture the robot starts in (omitted: the graph's safe posture).",
        "budgets": "The sol's resource budgets (omitted: the dictionary's defaults).",
        "commands": "The commands, run in order.",
    },
    "DictionaryPin": {
        "name": "Dictionary name.",
        "version": "Dictionary version.",
        "sha256": "Optional pin of the dictionary's content hash (rstar dictionary show).",
    },
    "Budgets": {
        "energy_j": "Energy budget of the sol in J (omitted or null: the dictionary's).",
        "duration_s": "Duration budget of the sol in s (omitted or null: the dictionary's).",
    },
}
