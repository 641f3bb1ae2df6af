"""Text renderings of a feasibility graph and of a path (pure: strings and dicts out)."""

from __future__ import annotations

from typing import Any

from rstar_exec.feasibility_graph.graph import FeasibilityGraph
from rstar_exec.feasibility_graph.planner import GraphPath


def _dot_id(name: str) -> str:
    # Names are [A-Z][A-Z0-9_]* by the model, so quoting alone makes a safe DOT id.
    return f'"{name}"'


def to_dot(graph: FeasibilityGraph) -> str:
    """Return Graphviz DOT text: postures as nodes, primitives as labelled edges.

    The safe posture is a double octagon, mode postures are boxes named with their mode,
    mobility primitives are blue self-loops labelled with C̄ (seed 002 Fig. 4 draws the
    primitives blue), transitions black edges labelled with energy and duration.
    """
    lines = [
        f"digraph {_dot_id(graph.name)} {{",
        "  rankdir=LR;",
        '  node [fontname="Helvetica", fontsize=10];',
        '  edge [fontname="Helvetica", fontsize=9];',
    ]
    for p in graph.postures.values():
        if p.safe:
            attrs = 'shape=doubleoctagon, label="' + p.name + '\\n(safe)"'
        elif p.mode is not None:
            attrs = 'shape=box, label="' + p.name + "\\n[" + p.mode + ']"'
        else:
            attrs = "shape=ellipse"
        lines.append(f"  {_dot_id(p.name)} [{attrs}];")
    for prim in sorted(graph.primitives.values(), key=lambda q: q.name):
        if prim.kind == "mobility":
            label = f"{prim.name}\\n{prim.distance_m:g} m, C̄ {prim.lower_bound_j_per_m:g} J/m"
            style = "color=blue, fontcolor=blue"
        else:
            label = f"{prim.name}\\n{prim.energy_j:g} J, {prim.duration_s:g} s"
            style = "color=black"
        lines.append(
            f"  {_dot_id(prim.from_posture)} -> {_dot_id(prim.to_posture)} "
            f'[label="{label}", {style}];'
        )
    lines.append("}")
    return "\n".join(lines) + "\n"


def path_to_dict(path: GraphPath, weight: str) -> dict[str, Any]:
    """Return a JSON-ready description of a path."""
    return {
        "from": path.start,
        "to": path.end,
        "by": weight,
        "primitives": [
            {
                "name": p.name,
                "from": p.from_posture,
                "to": p.to_posture,
                "energy_j": p.energy_j,
                "duration_s": p.duration_s,
                "distance_m": p.distance_m,
            }
            for p in path.primitives
        ],
        "energy_j": path.energy_j,
        "duration_s": path.duration_s,
        "distance_m": path.distance_m,
    }


def path_to_text(path: GraphPath, weight: str) -> str:
    """Return a table of a path's primitives and its totals."""
    n = len(path.primitives)
    head = f"{path.start} -> {path.end} by {weight}: {n} primitive{'s' if n != 1 else ''}"
    if n == 0:
        head += " (already there)"
    rows = [
        (
            f"{i}. {p.name}",
            f"{p.from_posture} -> {p.to_posture}",
            f"{p.energy_j:.3f} J",
            f"{p.duration_s:.3f} s",
        )
        for i, p in enumerate(path.primitives, 1)
    ]
    rows.append(("total", "", f"{path.energy_j:.3f} J", f"{path.duration_s:.3f} s"))
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    w2 = max(len(r[2]) for r in rows)
    w3 = max(len(r[3]) for r in rows)
    body = [f"  {a:<{w0}}  {b:<{w1}}  {c:>{w2}}  {d:>{w3}}".rstrip() for a, b, c, d in rows]
    return "\n".join([head, *body])


def graph_to_dict(graph: FeasibilityGraph) -> dict[str, Any]:
    """Return a JSON-ready summary of the graph (what ``rstar graph show`` prints)."""
    return {
        "graph": graph.name,
        "version": graph.version,
        "sha256": graph.sha256,
        "safe_posture": graph.safe_posture,
        "modes": list(graph.modes),
        "mode_postures": {m: graph.mode_posture(m) for m in graph.modes},
        "lower_bounds_j_per_m": graph.lower_bounds(),
        "postures": [p.model_dump(mode="json") for p in graph.postures.values()],
        "primitives": [p.model_dump(mode="json") for p in graph.primitives.values()],
    }


def graph_to_text(graph: FeasibilityGraph) -> str:
    """Return a human summary: modes, postures, transitions."""
    out = [
        f"graph {graph.name} v{graph.version}  sha256 {graph.sha256[:16]}…",
        f"{len(graph.postures)} postures, {len(graph.primitives)} primitives; "
        f"safe posture {graph.safe_posture}",
        "",
        "modes:",
    ]
    for m in graph.modes:
        prim = graph.mobility_primitive(m)
        out.append(
            f"  {m:<9} posture {graph.mode_posture(m):<16} primitive {prim.name:<14} "
            f"{prim.distance_m:g} m  {prim.duration_s:g} s  {prim.energy_j:g} J  "
            f"C̄ {prim.lower_bound_j_per_m:g} J/m"
        )
    out += ["", "postures:"]
    for p in graph.postures.values():
        tag = "safe" if p.safe else (p.mode or "")
        out.append(f"  {p.name:<16} {tag:<9} {p.description}".rstrip())
    out += ["", "transitions:"]
    for prim in sorted(graph.primitives.values(), key=lambda q: q.name):
        if prim.kind == "transition":
            out.append(
                f"  {prim.name:<18} {prim.from_posture + ' -> ' + prim.to_posture:<34} "
                f"{prim.energy_j:>7g} J {prim.duration_s:>6g} s"
            )
    return "\n".join(out)
