"""Pydantic models of the command dictionary (F Prime / COSMOS style).

A dictionary is the closed list of what ground may command and what the executive may
say: commands with typed, bounded arguments, event records (EVRs) and telemetry
channels, plus the constants the executive and the checker share. Every model is frozen,
forbids unknown fields and is strict (no ``"3"`` for 3, no ``true`` for 1).
"""

from __future__ import annotations

import string
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator
from pydantic_core import PydanticCustomError

Name = Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Z][A-Z0-9_]*$")]
ArgName = Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[a-z][a-z0-9_]*$")]
ChannelName = Annotated[
    str, Field(min_length=1, max_length=64, pattern=r"^[a-z][a-z0-9_]*(_[A-Z][A-Z0-9_]*)?$")
]
Text = Annotated[str, Field(max_length=500)]
Bound = Annotated[float, Field(ge=-1e12, le=1e12, allow_inf_nan=False)]
Units = Annotated[str, Field(max_length=16)]

ArgType = Literal["int", "float", "bool", "enum", "string"]
Category = Literal["mobility", "posture", "rstar", "system", "manual"]
Severity = Literal[
    "DIAGNOSTIC", "ACTIVITY_LO", "ACTIVITY_HI", "WARNING_LO", "WARNING_HI", "COMMAND", "FATAL"
]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


def _inject_names(entries: Any) -> Any:
    """Copy each mapping key into its entry's ``name`` so models know their own name."""
    if not isinstance(entries, dict):
        return entries
    out: dict[Any, Any] = {}
    for key, value in entries.items():
        if isinstance(value, dict) and "name" not in value:
            value = {"name": key, **value}
        out[key] = value
    return out


class ArgDef(_Strict):
    """One typed argument of a command; numbers always carry both bounds (COSMOS rule)."""

    name: ArgName
    type: ArgType
    description: Text = ""
    required: bool = True
    default: int | float | bool | str | None = None
    min: Bound | None = None
    max: Bound | None = None
    units: Units = ""
    values: tuple[Name, ...] = Field(default=(), strict=False)  # YAML gives lists
    max_length: Annotated[int, Field(ge=1, le=4096)] | None = None

    @model_validator(mode="before")
    @classmethod
    def _float_default(cls, data: Any) -> Any:
        # "default: 5" for a float argument: the plan must carry 5.0, a typed value
        if (
            isinstance(data, dict)
            and data.get("type") == "float"
            and type(data.get("default")) is int
        ):
            data = {**data, "default": float(data["default"])}
        return data

    @model_validator(mode="after")
    def _consistent(self) -> ArgDef:
        numeric = self.type in ("int", "float")
        if numeric:
            if self.min is None or self.max is None:
                raise ValueError(f"numeric argument '{self.name}' needs both min and max")
            if self.min > self.max:
                raise ValueError(f"argument '{self.name}': min {self.min} > max {self.max}")
            if self.type == "int" and (self.min != int(self.min) or self.max != int(self.max)):
                raise ValueError(f"int argument '{self.name}' needs whole-number bounds")
        elif self.min is not None or self.max is not None:
            raise ValueError(f"{self.type} argument '{self.name}' cannot have min/max")
        if self.type == "enum":
            if not self.values:
                raise ValueError(f"enum argument '{self.name}' needs values")
            if len(set(self.values)) != len(self.values):
                raise ValueError(f"enum argument '{self.name}' repeats a value")
        elif self.values:
            raise ValueError(f"{self.type} argument '{self.name}' cannot have values")
        if self.type == "string" and self.max_length is None:
            raise ValueError(f"string argument '{self.name}' needs max_length")
        if self.type != "string" and self.max_length is not None:
            raise ValueError(f"{self.type} argument '{self.name}' cannot have max_length")
        if self.required and self.default is not None:
            raise ValueError(f"argument '{self.name}' is required and has a default")
        if self.default is not None and not self.accepts(self.default):
            raise ValueError(
                f"argument '{self.name}': default {self.default!r} is not a valid {self.type}"
            )
        return self

    def accepts(self, value: Any) -> bool:
        """Return whether ``value`` is a valid value of this argument (same rule as a sequence)."""
        if self.type == "bool":
            return isinstance(value, bool)
        if self.type == "int":
            # The model validator refuses a numeric argument without both bounds.
            assert self.min is not None and self.max is not None
            return (
                isinstance(value, int)
                and not isinstance(value, bool)
                and self.min <= value <= self.max
            )
        if self.type == "float":
            assert self.min is not None and self.max is not None
            return (
                isinstance(value, int | float)
                and not isinstance(value, bool)
                and self.min <= value <= self.max
            )
        if self.type == "enum":
            return isinstance(value, str) and value in self.values
        return isinstance(value, str) and len(value) <= (self.max_length or 0)

    def describe(self) -> str:
        """Return a one-line human description of the accepted values."""
        if self.type in ("int", "float"):
            units = f" {self.units}" if self.units else ""
            return f"{self.type} in [{_num(self.min)}, {_num(self.max)}]{units}"
        if self.type == "enum":
            return "one of " + ", ".join(self.values)
        if self.type == "string":
            return f"string of at most {self.max_length} characters"
        return "bool (true/false)"


def _num(x: float | None) -> str:
    return f"{x:g}" if x is not None else "?"


class Precondition(_Strict):
    """A posture a command needs; the executive moves there through the graph first."""

    posture: Name
    description: Text = ""


class Command(_Strict):
    """One command ground may send: mnemonic, opcode, category and typed arguments."""

    name: Name
    opcode: Annotated[int, Field(ge=1, le=0xFFFF)]  # 0 is no command (F Prime reserves it)
    category: Category
    description: Text = ""
    args: dict[ArgName, ArgDef] = Field(default_factory=dict, max_length=32)
    hazardous: bool = False
    hazard_reason: Text = ""
    # At most one: the robot is in one posture when the command runs (executive and
    # checker both move there through the graph first).
    preconditions: tuple[Precondition, ...] = Field(default=(), strict=False, max_length=1)

    @model_validator(mode="before")
    @classmethod
    def _names(cls, data: Any) -> Any:
        if isinstance(data, dict) and "args" in data:
            data = {**data, "args": _inject_names(data["args"])}
        return data

    @model_validator(mode="after")
    def _consistent(self) -> Command:
        for key, arg in self.args.items():
            if key != arg.name:
                raise ValueError(f"argument key '{key}' and its name '{arg.name}' differ")
        if self.hazardous and not self.hazard_reason:
            raise ValueError(f"hazardous command {self.name} needs a hazard_reason")
        if not self.hazardous and self.hazard_reason:
            raise ValueError(f"command {self.name} has a hazard_reason but is not hazardous")
        return self


class EventDef(_Strict):
    """One event record (EVR) the executive may emit: stable id, severity, format."""

    name: Name
    id: Annotated[int, Field(ge=1, le=0xFFFF)]
    severity: Severity
    format: Annotated[str, Field(min_length=1, max_length=300)]

    @field_validator("format")
    @classmethod
    def _plain_fields(cls, text: str) -> str:
        # Only bare {name} fields: no attribute or index access in a format from a file.
        try:
            parts = list(string.Formatter().parse(text))
        except ValueError as exc:
            raise ValueError(f"not a valid format string: {exc}") from None
        for _, field, spec, conv in parts:
            if field is None:
                continue
            if not field.isidentifier():
                raise ValueError(f"format field '{{{field}}}' must be a plain name")
            if conv is not None or (spec and not _SAFE_SPEC.issuperset(spec)):
                raise ValueError(f"format field '{{{field}}}' may only use a simple numeric spec")
        return text

    @property
    def fields(self) -> tuple[str, ...]:
        """Return the names the format string needs, in order of first use."""
        seen: dict[str, None] = {}
        for _, field, _, _ in string.Formatter().parse(self.format):
            if field:
                seen.setdefault(field, None)
        return tuple(seen)

    def render(self, **values: Any) -> str:
        """Return the event's text with ``values`` filled in (missing fields raise KeyError)."""
        return self.format.format_map({k: values[k] for k in self.fields})


_SAFE_SPEC = frozenset("0123456789.,+-eEfgd%")


class TelemetryChannel(_Strict):
    """One telemetry channel: type, units and limits (values may be NaN when unknown)."""

    name: ChannelName
    type: Literal["int", "float", "enum", "string"]
    units: Units = ""
    description: Text = ""
    min: Bound | None = None
    max: Bound | None = None
    values: tuple[Name, ...] = Field(default=(), strict=False)

    @model_validator(mode="after")
    def _consistent(self) -> TelemetryChannel:
        if self.min is not None and self.max is not None and self.min > self.max:
            raise ValueError(f"channel {self.name}: min > max")
        if self.type == "enum" and not self.values:
            raise ValueError(f"enum channel {self.name} needs values")
        return self


PositiveFloat = Annotated[float, Field(gt=0.0, le=1e9, allow_inf_nan=False)]


class Constants(_Strict):
    """Constants shared by the executive and the checker (symbols: docs/algorithms.md)."""

    # Physical minima: a tenth of a millimetre of progress is below what odometry can
    # tell, and a no-progress window under a second is shorter than any primitive.
    xi_min_m: Annotated[float, Field(ge=1e-4, le=1.0, allow_inf_nan=False)]
    no_progress_distance_m: Annotated[float, Field(ge=1e-4, le=10.0, allow_inf_nan=False)]
    no_progress_time_s: Annotated[float, Field(ge=1.0, le=1e9, allow_inf_nan=False)]
    sol_energy_budget_j: PositiveFloat
    sol_duration_budget_s: PositiveFloat
    alpha: Annotated[float, Field(gt=0.0, le=1.0, allow_inf_nan=False)]
    delta: PositiveFloat
    lam: PositiveFloat
    rho: Annotated[float, Field(gt=0.0, lt=1.0, allow_inf_nan=False)]
    max_sequence_commands: Annotated[int, Field(ge=1, le=1_000_000)] = 100_000
    # Output bounds of one sol (sequence.flight): nominal unit steps; worst-case bytes of
    # telemetry.csv + events.jsonl with every TRAVERSE at the executive's step cap.
    max_sol_unit_steps: Annotated[int, Field(ge=1, le=100_000_000)] = 200_000
    max_sol_output_bytes: Annotated[int, Field(ge=1_000_000, le=100_000_000_000)] = 1_000_000_000


class Dictionary(_Strict):
    """A whole command dictionary: its id (name, version), commands, events, telemetry."""

    name: Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[a-z][a-z0-9_-]*$")]
    version: Annotated[int, Field(ge=1, le=1_000_000)]
    description: Text = ""
    constants: Constants
    commands: dict[Name, Command] = Field(min_length=1, max_length=4096)
    events: dict[Name, EventDef] = Field(default_factory=dict, max_length=4096)
    telemetry: dict[ChannelName, TelemetryChannel] = Field(default_factory=dict, max_length=4096)

    @model_validator(mode="before")
    @classmethod
    def _names(cls, data: Any) -> Any:
        if isinstance(data, dict):
            data = dict(data)
            for section in ("commands", "events", "telemetry"):
                if section in data:
                    data[section] = _inject_names(data[section])
        return data

    @model_validator(mode="after")
    def _unique(self) -> Dictionary:
        for section in ("commands", "events", "telemetry"):
            for key, item in getattr(self, section).items():
                if key != item.name:
                    raise ValueError(f"{section} key '{key}' and its name '{item.name}' differ")
        _no_repeats("opcode", "commands", {n: c.opcode for n, c in self.commands.items()})
        _no_repeats("id", "events", {n: e.id for n, e in self.events.items()})
        return self

    @property
    def sha256(self) -> str:
        """Return the hex sha256 of the canonical JSON form (recomputed: copies stay true)."""
        from rstar_exec.dictionary.canonical import sha256_of

        return sha256_of(self)

    def command(self, name: str) -> Command:
        """Return the command called ``name`` (KeyError if the dictionary has none)."""
        return self.commands[name]

    @property
    def modes(self) -> tuple[str, ...]:
        """Return the mobility modes TRAVERSE accepts, in dictionary order (R*'s A)."""
        traverse = self.commands.get("TRAVERSE")
        if traverse is None or "mode" not in traverse.args:
            return ()
        return traverse.args["mode"].values

    @property
    def postures(self) -> tuple[str, ...]:
        """Return the postures GOTO_POSTURE accepts, in dictionary order."""
        goto = self.commands.get("GOTO_POSTURE")
        if goto is None or "posture" not in goto.args:
            return ()
        return goto.args["posture"].values


def _no_repeats(what: str, section: str, values: dict[str, int]) -> None:
    # F Prime's loader silently overwrites a repeated opcode; refuse it, pointing at it.
    seen: dict[int, str] = {}
    for name, value in values.items():
        if value in seen:
            raise PydanticCustomError(
                "dictionary_duplicate",
                "{what} {value} used by both {first} and {second}",
                {
                    "what": what,
                    "value": f"{value:#06x}",
                    "first": seen[value],
                    "second": name,
                    "where": (section, name, what),
                },
            )
        seen[value] = name
