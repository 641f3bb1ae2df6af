"""Rules a feasibility graph must pass, each reported with its location (every one found).

Rule ids (kebab-case), beyond the schema's ``graph-schema`` / ``graph-unknown-field`` /
``graph-bad-figure`` (a figure out of its bounds):

- ``graph-duplicate-name``: two modes, postures or primitives share a name.
- ``graph-no-safe`` / ``graph-multiple-safe``: not exactly one ``safe: true`` posture.
- ``graph-unknown-mode``: a posture or primitive names a mode the graph does not list.
- ``graph-no-mode-posture``: a mode no posture belongs to.
- ``graph-unknown-posture``: a primitive starts or ends in a posture that does not exist.
- ``graph-no-mobility`` / ``graph-duplicate-mobility``: a mode without exactly one
  mobility primitive.
- ``graph-mobility-endpoints``: a mobility primitive that does not start and end in its
  mode's posture.
- ``graph-mode-mismatch``: two postures claim a mode, a mobility primitive sits on
  another mode's posture, or a transition names a mode.
- ``graph-bad-figure``: a mobility primitive with no distance or no lower bound, a
  transition with a distance or a lower bound.
- ``graph-inconsistent-figure``: a lower bound C̄ above the primitive's own nominal
  cost energy_j / distance_m (a bound that is not a bound).
- ``graph-transition-loop``: a transition that starts and ends in the same posture.
- ``graph-unreachable`` / ``graph-no-return``: a posture the safe posture cannot reach,
  or one that cannot get back to it.
- ``graph-zero-cost-cycle``: a cycle of transitions whose summed energy or duration is
  below :data:`ZERO_COST` — free to loop on, and it makes cheapest paths arbitrary.
"""

from __future__ import annotations

from collections.abc import Sequence

from rstar_exec.diagnostics import Diagnostic
from rstar_exec.feasibility_graph.model import Posture, Primitive
from rstar_exec.feasibility_graph.planner import WEIGHTS, search, unwind, weigh
from rstar_exec.yamlio import Document

ZERO_COST = 1e-3  # J or s: below what a ground test can tell from nothing
MIN_UNIT_DISTANCE_M = 1e-3  # a unit step shorter than a millimetre is below odometry
REL_TOL = 1e-9  # float slack when comparing C̄·distance with energy_j
SEARCH_BUDGET = 200_000  # postures settled, over all zero-cost-cycle searches

Indexed = Sequence[tuple[int, Posture]]
IndexedPrim = Sequence[tuple[int, Primitive]]
ByName = dict[str, tuple[int, Posture]]  # posture name -> (index, first posture of that name)


def _duplicates(
    doc: Document,
    section: str,
    names: Sequence[tuple[int, str]],
    out: list[Diagnostic],
    *,
    field: str | None = "name",
) -> None:
    first: dict[str, int] = {}
    for i, name in names:
        loc = (section, i, field) if field else (section, i)
        if name in first:
            line, _ = doc.locate((section, first[name], field) if field else (section, first[name]))
            out.append(
                doc.diagnostic(
                    loc,
                    "graph-duplicate-name",
                    f"{section[:-1]} name {name} is used twice (first at line {line})",
                )
            )
        else:
            first[name] = i


def check_parts(
    doc: Document,
    modes: Sequence[str] | None,
    postures: Indexed,
    primitives: IndexedPrim,
    *,
    complete: bool = True,
) -> list[Diagnostic]:
    """Check modes, postures and primitives against every structural rule.

    Args:
        doc: the source document (positions for the diagnostics; may be position-less).
        modes: the graph's modes, or ``None`` if the header itself was invalid.
        postures: (index in the file's ``postures`` list, posture) of each valid posture.
        primitives: (index in ``primitives``, primitive) of each valid primitive.
        complete: False when some entry failed its schema: the graph-wide rules
            (reachability, zero-cost cycles) are then skipped, since a missing edge
            would only echo the schema error as a false "unreachable".

    Returns:
        Every problem found, in file order within each rule.
    """
    out: list[Diagnostic] = []
    mode_list = list(modes or ())
    _duplicates(doc, "modes", list(enumerate(mode_list)), out, field=None)
    _duplicates(doc, "postures", [(i, p.name) for i, p in postures], out)
    _duplicates(doc, "primitives", [(i, p.name) for i, p in primitives], out)
    known_modes = set(mode_list)
    by_name: ByName = {}
    for i, p in postures:
        by_name.setdefault(p.name, (i, p))

    safe = [(i, p) for i, p in postures if p.safe]
    if not safe and postures:
        out.append(
            doc.diagnostic(
                ("postures",),
                "graph-no-safe",
                "no posture is marked safe: true (the stowed posture)",
                key=True,
            )
        )
    for i, p in safe[1:]:
        out.append(
            doc.diagnostic(
                ("postures", i, "safe"),
                "graph-multiple-safe",
                f"posture {p.name} is a second safe posture (first: {safe[0][1].name})",
            )
        )

    mode_posture: dict[str, str] = {}
    for i, p in postures:
        if p.mode is None:
            continue
        if modes is not None and p.mode not in known_modes:
            out.append(
                doc.diagnostic(
                    ("postures", i, "mode"),
                    "graph-unknown-mode",
                    f"posture {p.name} names mode {p.mode}, which the "
                    f"graph does not list ({', '.join(mode_list)})",
                )
            )
        elif p.mode in mode_posture and mode_posture[p.mode] != p.name:
            out.append(
                doc.diagnostic(
                    ("postures", i, "mode"),
                    "graph-mode-mismatch",
                    f"mode {p.mode} already has posture "
                    f"{mode_posture[p.mode]}; posture {p.name} cannot "
                    f"claim it too",
                )
            )
        else:
            mode_posture.setdefault(p.mode, p.name)
    for i, m in enumerate(mode_list):
        if m not in mode_posture:
            out.append(
                doc.diagnostic(
                    ("modes", i),
                    "graph-no-mode-posture",
                    f"mode {m} has no posture (set mode: {m} on one)",
                )
            )

    mobility: dict[str, str] = {}
    for i, prim in primitives:
        _check_primitive(
            doc,
            i,
            prim,
            by_name,
            known_modes if modes is not None else None,
            mode_posture,
            mobility,
            out,
        )
    for i, m in enumerate(mode_list):
        if m not in mobility:
            out.append(
                doc.diagnostic(
                    ("modes", i), "graph-no-mobility", f"mode {m} has no mobility primitive"
                )
            )

    if complete:
        out.extend(_check_reachability(doc, postures, primitives, by_name, safe))
        out.extend(_check_zero_cost_cycles(doc, primitives, by_name))
    return out


def _check_primitive(
    doc: Document,
    i: int,
    prim: Primitive,
    by_name: ByName,
    known_modes: set[str] | None,
    mode_posture: dict[str, str],
    mobility: dict[str, str],
    out: list[Diagnostic],
) -> None:
    def report(field: str, rule: str, message: str) -> None:
        out.append(
            doc.diagnostic(("primitives", i, field), rule, f"primitive {prim.name}: {message}")
        )

    for field, posture in (("from_posture", prim.from_posture), ("to_posture", prim.to_posture)):
        if posture not in by_name:
            report(field, "graph-unknown-posture", f"unknown posture {posture}")
    if prim.kind == "transition":
        if prim.mode is not None:
            report(
                "mode",
                "graph-mode-mismatch",
                f"a transition belongs to no mode, but names {prim.mode}",
            )
        if prim.distance_m != 0.0:
            report(
                "distance_m",
                "graph-bad-figure",
                f"a transition moves no distance, but has distance_m {prim.distance_m}",
            )
        if prim.lower_bound_j_per_m is not None:
            report(
                "lower_bound_j_per_m",
                "graph-bad-figure",
                "a transition has no per-metre lower bound",
            )
        if prim.from_posture == prim.to_posture:
            report(
                "to_posture",
                "graph-transition-loop",
                f"a transition from {prim.from_posture} to itself does nothing",
            )
        return
    # mobility
    if prim.distance_m < MIN_UNIT_DISTANCE_M:
        report(
            "distance_m",
            "graph-bad-figure",
            f"a mobility primitive must cover a unit distance of at least "
            f"{MIN_UNIT_DISTANCE_M * 1000:g} mm, not {prim.distance_m:g} m",
        )
    if prim.lower_bound_j_per_m is None:
        report(
            "kind",
            "graph-bad-figure",
            "a mobility primitive needs lower_bound_j_per_m (C̄, which seeds R*)",
        )
    elif prim.distance_m > 0.0 and prim.lower_bound_j_per_m * prim.distance_m > prim.energy_j * (
        1 + REL_TOL
    ):
        report(
            "lower_bound_j_per_m",
            "graph-inconsistent-figure",
            f"lower bound {prim.lower_bound_j_per_m} J/m exceeds its own nominal cost "
            f"{prim.energy_j / prim.distance_m:.6g} J/m (energy_j / distance_m)",
        )
    if prim.mode is None:
        report("kind", "graph-schema", "a mobility primitive needs a mode")
        return
    if known_modes is not None and prim.mode not in known_modes:
        report("mode", "graph-unknown-mode", f"unknown mode {prim.mode}")
        return
    if prim.mode in mobility:
        report(
            "mode",
            "graph-duplicate-mobility",
            f"mode {prim.mode} already has mobility primitive {mobility[prim.mode]}",
        )
    else:
        mobility[prim.mode] = prim.name
    home = mode_posture.get(prim.mode)
    if prim.from_posture != prim.to_posture:
        report(
            "to_posture",
            "graph-mobility-endpoints",
            f"a mobility primitive starts and ends in one posture, not "
            f"{prim.from_posture} -> {prim.to_posture}",
        )
    elif home is not None and prim.from_posture != home and prim.from_posture in by_name:
        other = by_name[prim.from_posture][1].mode
        rule = "graph-mode-mismatch" if other is not None else "graph-mobility-endpoints"
        report(
            "from_posture",
            rule,
            f"mode {prim.mode} starts in {home}, not {prim.from_posture}"
            + (f" (a posture of mode {other})" if other is not None else ""),
        )


def _out_edges(primitives: IndexedPrim, by_name: ByName) -> dict[str, list[Primitive]]:
    out: dict[str, list[Primitive]] = {}
    for _, prim in sorted(primitives, key=lambda ip: ip[1].name):
        if (
            prim.kind == "transition"
            and prim.from_posture in by_name
            and prim.to_posture in by_name
            and prim.from_posture != prim.to_posture
        ):
            out.setdefault(prim.from_posture, []).append(prim)
    return out


def _check_reachability(
    doc: Document, postures: Indexed, primitives: IndexedPrim, by_name: ByName, safe: Indexed
) -> list[Diagnostic]:
    if len(safe) != 1:
        return []  # reported above; reachability from "the" safe posture is undefined
    home = safe[0][1].name
    forward: dict[str, set[str]] = {}
    backward: dict[str, set[str]] = {}
    for edges in _out_edges(primitives, by_name).values():
        for prim in edges:
            forward.setdefault(prim.from_posture, set()).add(prim.to_posture)
            backward.setdefault(prim.to_posture, set()).add(prim.from_posture)
    there = _closure(forward, home)
    back = _closure(backward, home)
    out: list[Diagnostic] = []
    seen: set[str] = set()
    for i, p in postures:
        if p.name in seen:
            continue
        seen.add(p.name)
        if p.name not in there:
            out.append(
                doc.diagnostic(
                    ("postures", i, "name"),
                    "graph-unreachable",
                    f"posture {p.name} cannot be reached from the safe posture {home}",
                )
            )
        if p.name not in back:
            out.append(
                doc.diagnostic(
                    ("postures", i, "name"),
                    "graph-no-return",
                    f"posture {p.name} has no way back to the safe posture {home}",
                )
            )
    return out


def _closure(adjacent: dict[str, set[str]], start: str) -> set[str]:
    seen = {start}
    frontier = [start]
    while frontier:
        for nxt in adjacent.get(frontier.pop(), ()):
            if nxt not in seen:
                seen.add(nxt)
                frontier.append(nxt)
    return seen


def _check_zero_cost_cycles(
    doc: Document, primitives: IndexedPrim, by_name: ByName
) -> list[Diagnostic]:
    # Per near-free edge u -> v, a search v -> u over near-free edges only, cut at the
    # remaining budget ZERO_COST - w: cheap on real graphs. A hostile file full of
    # near-free edges is capped by SEARCH_BUDGET settled postures, then told so.
    index = {prim.name: i for i, prim in primitives}
    out: list[Diagnostic] = []
    reported: set[frozenset[str]] = set()
    spent = 0
    for weight, cost_of in WEIGHTS.items():
        cheap = [(i, p) for i, p in primitives if cost_of(p) < ZERO_COST]
        edges = _out_edges(cheap, by_name)
        adjacency = weigh(edges, weight)
        for prim in sorted((p for es in edges.values() for p in es), key=lambda p: p.name):
            if spent > SEARCH_BUDGET:
                out.append(
                    doc.diagnostic(
                        ("primitives", index[prim.name], "name"),
                        "graph-zero-cost-cycle",
                        f"too many near-free transitions to check for "
                        f"cycles (from {prim.name} on); give each a "
                        f"real figure",
                        severity="warning",
                    )
                )
                return out
            back = search(
                adjacency, prim.to_posture, prim.from_posture, limit=ZERO_COST - cost_of(prim)
            )
            spent += len(back)
            if prim.from_posture not in back:
                continue
            path = unwind(back, prim.to_posture, prim.from_posture)
            total = cost_of(prim) + sum(cost_of(p) for p in path.primitives)
            cycle = frozenset((prim.name, *path.names))
            if total >= ZERO_COST or cycle in reported:
                continue
            reported.add(cycle)
            unit = "J" if weight == "energy" else "s"
            names = " -> ".join((prim.name, *path.names))
            out.append(
                doc.diagnostic(
                    ("primitives", index[prim.name], "name"),
                    "graph-zero-cost-cycle",
                    f"the cycle {names} costs {total:.3g} {unit} in "
                    f"{weight} (below {ZERO_COST} {unit}): free to loop on",
                )
            )
    return out
