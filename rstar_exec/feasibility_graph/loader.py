"""Read a feasibility-graph file (through ``yamlio``), validate it, build the graph.

File shape (``data/robosimian.yaml`` is the shipped one)::

    graph: robosimian          # lower-case name
    version: 1
    modes: [DRIVE, INCHWORM, SCULL, WALK]
    postures:                  # a list, so a repeated name is a located diagnostic
      - {name: STOWED, safe: true, joints: [32 numbers], description: ...}
    primitives:
      - {name: DRIVE_STEP, kind: mobility, mode: DRIVE, from_posture: DRIVE_STANCE,
         to_posture: DRIVE_STANCE, distance_m: 0.1, duration_s: 2.083, energy_j: 1.2,
         lower_bound_j_per_m: 12.0}

Every posture and primitive is validated on its own (strict JSON semantics: a list is
a tuple, an int is a float, a bool is not a number), so one bad entry does not hide the
others; then the structural rules of :mod:`validation` run on the valid ones.
"""

from __future__ import annotations

import json
from collections.abc import Hashable, Iterable, Sequence
from importlib import resources
from pathlib import Path as FilePath
from typing import Any

from pydantic import BaseModel, ValidationError

from rstar_exec.diagnostics import Diagnostic
from rstar_exec.errors import InputError
from rstar_exec.feasibility_graph.graph import FeasibilityGraph
from rstar_exec.feasibility_graph.model import GraphHeader, Posture, Primitive
from rstar_exec.feasibility_graph.validation import check_parts
from rstar_exec.schema_errors import ErrorDict, located
from rstar_exec.yamlio import Document, load_file

SHIPPED = "robosimian"
_FIGURES = {"distance_m", "duration_s", "energy_j", "lower_bound_j_per_m", "joints"}


def shipped_path(name: str = SHIPPED) -> FilePath:
    """Return the path of a graph shipped as package data."""
    return FilePath(str(resources.files("rstar_exec.feasibility_graph") / "data" / f"{name}.yaml"))


def _rule(err: ErrorDict) -> str:
    if err["type"] == "extra_forbidden":
        return "graph-unknown-field"
    fields = {seg for seg in err["loc"] if isinstance(seg, str)}
    if fields & _FIGURES and err["type"] in {
        "greater_than",
        "greater_than_equal",
        "less_than",
        "less_than_equal",
        "finite_number",
    }:
        return "graph-bad-figure"
    return "graph-schema"


def _schema_diagnostics(
    doc: Document, prefix: tuple[Hashable, ...], exc: ValidationError, model: type[BaseModel]
) -> list[Diagnostic]:
    return located(doc, exc, _rule, model=model, prefix=prefix)


def _validate_items(
    doc: Document, section: str, model: type[BaseModel], items: Any
) -> tuple[list[tuple[int, Any]], list[Diagnostic]]:
    good: list[tuple[int, Any]] = []
    problems: list[Diagnostic] = []
    if not isinstance(items, list):
        return good, problems  # the header check reports it
    for i, item in enumerate(items):
        try:
            # JSON mode: strict, yet a YAML list is a valid tuple; yamlio's data is JSON-safe.
            good.append((i, model.model_validate_json(json.dumps(item))))
        except ValidationError as exc:
            problems.extend(_schema_diagnostics(doc, (section, i), exc, model))
    return good, problems


def parse_document(doc: Document) -> tuple[FeasibilityGraph | None, list[Diagnostic]]:
    """Validate a read graph document and build the graph if nothing is wrong.

    Returns:
        (graph or ``None``, every diagnostic found: errors and warnings).
    """
    data = doc.data if isinstance(doc.data, dict) else {}
    problems: list[Diagnostic] = []
    header: GraphHeader | None = None
    try:
        header = GraphHeader.model_validate_json(json.dumps(data))
    except ValidationError as exc:
        problems.extend(_schema_diagnostics(doc, (), exc, GraphHeader))
    postures, bad = _validate_items(doc, "postures", Posture, data.get("postures"))
    problems.extend(bad)
    primitives, bad = _validate_items(doc, "primitives", Primitive, data.get("primitives"))
    problems.extend(bad)
    modes = header.modes if header is not None else _modes_or_none(data.get("modes"))
    complete = not problems
    if isinstance(data.get("postures"), list) and isinstance(data.get("primitives"), list):
        # Without both lists every cross-check would only echo the header's error.
        problems.extend(check_parts(doc, modes, postures, primitives, complete=complete))
    if any(d.severity == "error" for d in problems) or header is None:
        return None, problems
    locations: dict[tuple[str, ...], tuple[int, int]] = {("modes",): doc.locate_key(("modes",))}
    for section, items in (("postures", postures), ("primitives", primitives)):
        for i, item in items:
            locations[(section, item.name)] = doc.locate((section, i, "name"))
    graph = FeasibilityGraph(
        header.graph,
        header.version,
        header.modes,
        (p for _, p in postures),
        (p for _, p in primitives),
        source=doc.path,
        locations=locations,
    )
    return graph, problems


def _modes_or_none(value: Any) -> tuple[str, ...] | None:
    if isinstance(value, list) and all(isinstance(v, str) for v in value):
        return tuple(value)
    return None


def check_graph_file(path: str | FilePath) -> list[Diagnostic]:
    """Return every diagnostic of a graph file (empty when it is valid); never raises."""
    try:
        doc = load_file(path)
    except InputError as exc:
        return list(exc.diagnostics)
    return parse_document(doc)[1]


def load_graph(path: str | FilePath | None = None) -> FeasibilityGraph:
    """Load and validate a feasibility graph.

    Args:
        path: a graph YAML file; ``None`` loads the shipped RoboSimian graph.

    Returns:
        The validated graph.

    Raises:
        InputError: with every located diagnostic, if the file is refused.
    """
    doc = load_file(shipped_path() if path is None else path)
    graph, problems = parse_document(doc)
    if graph is None:
        raise InputError([d for d in problems if d.severity == "error"] or problems)
    return graph


def build_graph(
    name: str,
    version: int,
    modes: Sequence[str],
    postures: Iterable[Posture],
    primitives: Iterable[Primitive],
) -> FeasibilityGraph:
    """Validate in-memory parts with the file's rules and build the graph.

    Raises:
        InputError: with every diagnostic (located at ``<graph>:1:1``), if refused.
    """
    posture_list = list(enumerate(postures))
    primitive_list = list(enumerate(primitives))
    doc = Document(path="<graph>", data=None)
    problems = [
        d
        for d in check_parts(doc, tuple(modes), posture_list, primitive_list)
        if d.severity == "error"
    ]
    if problems:
        raise InputError(problems)
    return FeasibilityGraph(
        name, version, modes, (p for _, p in posture_list), (p for _, p in primitive_list)
    )
