"""The sequence format and the validated :class:`Plan` the executive runs.

A sequence file names itself, its sol, the dictionary it was written against, and an
ordered list of commands::

    sequence: sol-0001-drive
    sol: 1
    dictionary: {name: robosimian, version: 1}    # optional sha256: <64 hex>
    start_posture: STOWED                         # optional: the graph's safe posture
    budgets: {energy_j: 5000, duration_s: 3600}   # optional: the dictionary's defaults
    commands:
      - cmd: TRAVERSE
        args: {distance_m: 3.0, mode: DRIVE}
      - cmd: RSTAR_RESET_BOUNDS                   # a hazardous command
        ack_hazard: "bounds learned on sol 12 were on ice; start afresh"
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field

from rstar_exec.yamlio import Document

SequenceName = Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[a-z0-9][a-z0-9._-]*$")]
PostureName = Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Z][A-Z0-9_]*$")]
Budget = Annotated[float, Field(gt=0.0, le=1e9, allow_inf_nan=False)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class DictionaryPin(_Strict):
    """The dictionary a sequence was written against: name, version, optional content hash."""

    name: Annotated[str, Field(min_length=1, max_length=64)]
    version: Annotated[int, Field(ge=1, le=1_000_000)]
    sha256: Annotated[str, Field(pattern=r"^[0-9a-f]{64}$")] | None = None


class Budgets(_Strict):
    """The sol's resource budgets; a missing one falls back to the dictionary's default."""

    energy_j: Budget | None = None
    duration_s: Budget | None = None


class SequenceHeader(_Strict):
    """Every top-level field of a sequence file; the commands are checked per entry."""

    sequence: SequenceName
    sol: Annotated[int, Field(ge=0, le=100_000)]
    dictionary: DictionaryPin
    description: Annotated[str, Field(max_length=2000)] = ""
    start_posture: PostureName | None = None
    budgets: Budgets = Field(default_factory=Budgets)
    commands: list[Any] = Field(min_length=1)


@dataclass(frozen=True, slots=True)
class SequenceCommand:
    """One command entry that passed the dictionary's type checks."""

    index: int
    line: int
    column: int
    name: str
    args: Mapping[str, Any]
    ack_hazard: str | None = None


@dataclass(frozen=True, slots=True)
class Sequence:
    """A sequence read from a file and checked against a dictionary's types.

    ``complete`` is False when some entries failed the type checks (they are missing
    from ``commands``, and the checks that need the whole sequence are skipped).
    """

    path: str
    name: str
    sol: int
    pin: DictionaryPin
    description: str
    start_posture: str | None
    budgets: Budgets
    commands: tuple[SequenceCommand, ...]
    complete: bool
    document: Document = field(repr=False, compare=False)


@dataclass(frozen=True, slots=True)
class PlanCommand:
    """One command of a validated plan: typed values and where it came from.

    Attributes:
        index: 0-based position in the sequence.
        line: 1-based source line of the entry (the ``- cmd:`` line).
        name: the dictionary mnemonic (the executive dispatches on it).
        opcode: the dictionary opcode.
        category: the dictionary category (mobility, posture, rstar, system, manual).
        args: every argument by its dictionary name, defaults filled in, read-only.
        ack_hazard: the operator's acknowledgement text for a hazardous command.
    """

    index: int
    line: int
    name: str
    opcode: int
    category: str
    args: Mapping[str, Any]
    ack_hazard: str | None = None


@dataclass(frozen=True, slots=True)
class Plan:
    """A sequence that passed every static check: what the executive runs.

    Attributes:
        sequence: the sequence's name; ``sol`` its sol; ``source`` the file it came from.
        dictionary_name, dictionary_version, dictionary_sha256: the dictionary it was
            checked against (the executive refuses state of another dictionary).
        start_posture: where the checker assumed the robot starts.
        energy_budget_j, duration_budget_s: the sol's budgets (stated or default).
        estimated_energy_j, estimated_duration_s: the checker's nominal estimate
            (mobility at the graph's per-metre figures plus transitions plus waits).
        commands: the commands, in order.
        end_posture: where the checker expects the robot to be at the end (nominally).
    """

    sequence: str
    sol: int
    source: str
    dictionary_name: str
    dictionary_version: int
    dictionary_sha256: str
    start_posture: str
    energy_budget_j: float
    duration_budget_s: float
    estimated_energy_j: float
    estimated_duration_s: float
    commands: tuple[PlanCommand, ...]
    end_posture: str = ""

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-ready summary (commands as name, line and args)."""
        return {
            "sequence": self.sequence,
            "sol": self.sol,
            "source": self.source,
            "dictionary": {
                "name": self.dictionary_name,
                "version": self.dictionary_version,
                "sha256": self.dictionary_sha256,
            },
            "start_posture": self.start_posture,
            "end_posture": self.end_posture,
            "budgets": {"energy_j": self.energy_budget_j, "duration_s": self.duration_budget_s},
            "estimate": {
                "energy_j": self.estimated_energy_j,
                "duration_s": self.estimated_duration_s,
            },
            "commands": [
                {"index": c.index, "line": c.line, "cmd": c.name, "args": dict(c.args)}
                for c in self.commands
            ],
        }
