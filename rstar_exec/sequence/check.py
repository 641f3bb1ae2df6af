"""The whole static check of one sequence, from file to verdict and :class:`Plan`.

Order (docs/architecture.md): YAML door, dictionary types, pin and hazards, then the
feasibility walk and the resource flight rules. Every problem found is reported; the
checks that need every command typed (the walk, the budgets) are skipped when some
entry already failed, since their figures would be wrong.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from rstar_exec.diagnostics import Diagnostic, sort_key
from rstar_exec.dictionary.model import Dictionary
from rstar_exec.errors import InputError
from rstar_exec.feasibility_graph import FeasibilityGraph
from rstar_exec.sequence.flight import Estimate, track
from rstar_exec.sequence.model import Plan, PlanCommand, Sequence
from rstar_exec.sequence.parse import parse_sequence
from rstar_exec.sequence.products import check_products, products_folder
from rstar_exec.sequence.rules import check_after_stop, check_hazards, check_pin
from rstar_exec.yamlio import Document, load_file


@dataclass(frozen=True, slots=True)
class CheckResult:
    """The verdict on one sequence: its diagnostics, and the plan when there are no errors."""

    path: str
    diagnostics: tuple[Diagnostic, ...]
    plan: Plan | None
    estimate: Estimate | None = None  # the nominal walk, when the walk could run

    @property
    def ok(self) -> bool:
        """Return whether the sequence passed (no error-severity diagnostic)."""
        return not any(d.severity == "error" for d in self.diagnostics)


def load_sequence(path: str | Path, dictionary: Dictionary) -> Sequence:
    """Read a sequence file and check it against the dictionary's types.

    Raises:
        InputError: with every located problem (YAML door and type rules).
    """
    sequence, diags = parse_sequence(load_file(path), dictionary)
    if diags or sequence is None:
        raise InputError(sorted(diags, key=sort_key))
    return sequence


def budgets_of(sequence: Sequence, dictionary: Dictionary) -> tuple[float, float]:
    """Return the sol's (energy J, duration s) budgets: stated, else the dictionary's."""
    c = dictionary.constants
    energy = (
        sequence.budgets.energy_j
        if sequence.budgets.energy_j is not None
        else c.sol_energy_budget_j
    )
    duration = (
        sequence.budgets.duration_s
        if sequence.budgets.duration_s is not None
        else c.sol_duration_budget_s
    )
    return energy, duration


def validate(
    sequence: Sequence,
    dictionary: Dictionary,
    graph: FeasibilityGraph | None = None,
    products: str | Path | None = None,
) -> list[Diagnostic]:
    """Return every semantic problem of a typed sequence (pin, hazards, graph, budgets).

    ``products`` is the folder of the model products ``SELECTOR_SET`` names (default: the
    sequence's folder); they are checked when a graph is given.
    """
    diags, _ = _semantic(sequence, dictionary, graph, products)
    return diags


def _semantic(
    sequence: Sequence,
    dictionary: Dictionary,
    graph: FeasibilityGraph | None,
    products: str | Path | None = None,
) -> tuple[list[Diagnostic], Estimate | None]:
    diags = [
        *check_pin(sequence, dictionary),
        *check_hazards(sequence, dictionary),
        *check_after_stop(sequence),
    ]
    estimate = None
    if graph is not None and sequence.complete:
        walk_diags, estimate = track(sequence, dictionary, graph, *budgets_of(sequence, dictionary))
        diags.extend(walk_diags)
        folder = products_folder(sequence.document.path, products)
        diags.extend(check_products(sequence, dictionary, graph, folder))
    return sorted(diags, key=sort_key), estimate


def make_plan(
    sequence: Sequence,
    dictionary: Dictionary,
    graph: FeasibilityGraph,
    products: str | Path | None = None,
) -> Plan:
    """Validate ``sequence`` and return the plan the executive runs.

    Raises:
        InputError: with every problem, if any check fails.
    """
    diags, estimate = _semantic(sequence, dictionary, graph, products)
    if any(d.severity == "error" for d in diags) or estimate is None:
        raise InputError(
            diags
            or [sequence.document.diagnostic((), "sequence-incomplete", "some commands failed")]
        )
    return _plan(sequence, dictionary, estimate)


def _plan(sequence: Sequence, dictionary: Dictionary, estimate: Estimate) -> Plan:
    energy, duration = budgets_of(sequence, dictionary)
    defs = dictionary.commands
    # c.args is already a read-only view of a dict nobody else holds: share it
    commands = tuple(
        PlanCommand(
            index=c.index,
            line=c.line,
            name=c.name,
            opcode=defs[c.name].opcode,
            category=defs[c.name].category,
            args=c.args,
            ack_hazard=c.ack_hazard,
        )
        for c in sequence.commands
    )
    return Plan(
        sequence=sequence.name,
        sol=sequence.sol,
        source=sequence.path,
        dictionary_name=dictionary.name,
        dictionary_version=dictionary.version,
        dictionary_sha256=dictionary.sha256,
        start_posture=estimate.start_posture,
        energy_budget_j=energy,
        duration_budget_s=duration,
        estimated_energy_j=estimate.energy_j,
        estimated_duration_s=estimate.duration_s,
        commands=commands,
        end_posture=estimate.end_posture,
    )


def check_document(
    doc: Document,
    dictionary: Dictionary,
    graph: FeasibilityGraph,
    products: str | Path | None = None,
) -> CheckResult:
    """Run every check on a read document (the pure core of ``rstar validate``)."""
    sequence, diags = parse_sequence(doc, dictionary)
    estimate = None
    if sequence is not None:
        more, estimate = _semantic(sequence, dictionary, graph, products)
        diags = [*diags, *more]
    diags = sorted(diags, key=sort_key)
    plan = None
    if (
        sequence is not None
        and estimate is not None
        and not any(d.severity == "error" for d in diags)
    ):
        plan = _plan(sequence, dictionary, estimate)
    return CheckResult(doc.path, tuple(diags), plan, estimate)


def check_file(
    path: str | Path,
    dictionary: Dictionary,
    graph: FeasibilityGraph,
    products: str | Path | None = None,
) -> CheckResult:
    """Read and check one sequence file; a file the YAML door refuses gives its diagnostic."""
    try:
        doc = load_file(path)
    except InputError as exc:
        return CheckResult(str(path), exc.diagnostics, None)
    return check_document(doc, dictionary, graph, products)
