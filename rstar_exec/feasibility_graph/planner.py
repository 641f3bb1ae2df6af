"""Cheapest transition paths over the feasibility graph (Dijkstra), pure functions.

Seed 002 §4: when R* picks a new mode, the executive issues "actions/mode transitions
according to a feasibility graph" — a chain of verified transition primitives from the
posture the robot is in to the posture the new mode's primitive starts in. Mobility
primitives are self-loops on a mode posture and never help a transition path, so the
search runs over transition primitives only.

Ties are broken deterministically: among paths of equal cost (exact float equality of
the summed weight) the one with fewer primitives wins, then the one whose sequence of
primitive names is lexicographically smallest. The label ``(cost, hops, names)`` only
grows along a path and keeps its order when the same edge is appended to two paths, so
Dijkstra with this label returns exactly that path; :func:`search` keeps only
``(cost, hops)`` in its heap and compares names lazily, on exact ties.
"""

from __future__ import annotations

import heapq
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from rstar_exec.errors import GraphError
from rstar_exec.feasibility_graph.model import Primitive

# Closed dispatch: the two weights a path can be cheapest by.
WEIGHTS: dict[str, Callable[[Primitive], float]] = {
    "energy": lambda p: p.energy_j,
    "duration": lambda p: p.duration_s,
}

OutEdges = Mapping[str, Sequence[Primitive]]
Weighted = tuple[tuple[str, float, Primitive], ...]


@dataclass(frozen=True, slots=True)
class GraphPath:
    """A chain of primitives from ``start`` to ``end`` with its totals.

    Attributes:
        start: the posture the path starts in.
        end: the posture it ends in (``start`` when the path is empty).
        primitives: the primitives in execution order (empty when start == end).
        energy_j: summed nominal energy.
        duration_s: summed nominal duration.
        distance_m: summed unit distance (0 for a path of transitions).
    """

    start: str
    end: str
    primitives: tuple[Primitive, ...] = ()
    energy_j: float = 0.0
    duration_s: float = 0.0
    distance_m: float = 0.0

    @property
    def names(self) -> tuple[str, ...]:
        """The primitives' names, in order."""
        return tuple(p.name for p in self.primitives)

    @property
    def postures(self) -> tuple[str, ...]:
        """Every posture visited, ``start`` first and ``end`` last."""
        return (self.start, *(p.to_posture for p in self.primitives))


def weight_of(weight: str) -> Callable[[Primitive], float]:
    """Return the edge-weight function named ``weight``.

    Raises:
        GraphError: if ``weight`` is not ``energy`` or ``duration``.
    """
    try:
        return WEIGHTS[weight]
    except (KeyError, TypeError):
        raise GraphError(
            f"unknown path weight {weight!r}; use one of {', '.join(sorted(WEIGHTS))}"
        ) from None


def make_path(start: str, primitives: Sequence[Primitive]) -> GraphPath:
    """Build a :class:`GraphPath` from a chain of primitives, summing its figures."""
    chain = tuple(primitives)
    end = chain[-1].to_posture if chain else start
    return GraphPath(
        start=start,
        end=end,
        primitives=chain,
        energy_j=sum((p.energy_j for p in chain), 0.0),
        duration_s=sum((p.duration_s for p in chain), 0.0),
        distance_m=sum((p.distance_m for p in chain), 0.0),
    )


def weigh(out_edges: OutEdges, weight: str) -> dict[str, Weighted]:
    """Return posture -> ((next posture, edge weight, primitive), ...), order kept.

    Raises:
        GraphError: if ``weight`` is unknown.
    """
    cost_of = weight_of(weight)
    return {
        node: tuple((e.to_posture, cost_of(e), e) for e in edges)
        for node, edges in out_edges.items()
    }


def search(
    adjacency: Mapping[str, Weighted],
    source: str,
    target: str | None = None,
    limit: float | None = None,
) -> dict[str, Primitive | None]:
    """Run Dijkstra from ``source`` and return the predecessor edge of each posture reached.

    Args:
        adjacency: from :func:`weigh` (every weight > 0).
        source: the start posture (maps to ``None`` in the result).
        target: stop as soon as this posture is settled.
        limit: ignore paths costing ``limit`` or more (a radius-bounded search).

    Returns:
        posture -> the last primitive of its cheapest path (``None`` for ``source``),
        for every posture settled.
    """
    # The heap orders by (cost, hops) only: appending an edge always raises hops, so two
    # labels equal in (cost, hops) never improve each other and their pop order is moot.
    # Name sequences are compared only on an exact (cost, hops) tie, by walking the
    # (already final) predecessor chains — rare with real figures, so nearly free.
    best: dict[str, tuple[float, int]] = {source: (0.0, 0)}
    pred: dict[str, Primitive | None] = {source: None}
    settled: dict[str, Primitive | None] = {}
    heap: list[tuple[float, int, str]] = [(0.0, 0, source)]
    pop, push = heapq.heappop, heapq.heappush
    while heap:
        cost, hops, node = pop(heap)
        if node in settled:
            continue  # a stale entry: the posture was settled by a better label
        settled[node] = pred[node]
        if node == target:
            break
        hops += 1
        for nxt, w, edge in adjacency.get(node, ()):
            if nxt in settled:
                continue
            label = (cost + w, hops)
            if limit is not None and label[0] >= limit:
                continue
            old = best.get(nxt)
            if old is None or label < old:
                best[nxt] = label
                pred[nxt] = edge
                push(heap, (cost + w, hops, nxt))
            elif label == old and (
                _names(settled, node) + (edge.name,) < _names(settled, nxt, pred[nxt])
            ):
                pred[nxt] = edge
    return settled


def _names(
    settled: Mapping[str, Primitive | None], node: str, last: Primitive | None = None
) -> tuple[str, ...]:
    """Return the primitive names of the settled chain to ``node`` (then ``last``)."""
    chain: list[str] = [last.name] if last is not None else []
    if last is not None:
        node = last.from_posture
    while (edge := settled[node]) is not None:
        chain.append(edge.name)
        node = edge.from_posture
    chain.reverse()
    return tuple(chain)


def unwind(settled: Mapping[str, Primitive | None], source: str, target: str) -> GraphPath:
    """Rebuild the path to ``target`` from a :func:`search` result.

    Raises:
        GraphError: if ``target`` was not reached.
    """
    if target not in settled:
        raise GraphError(f"no transition path from {source} to {target}")
    chain: list[Primitive] = []
    node = target
    while (edge := settled[node]) is not None:
        chain.append(edge)
        node = edge.from_posture
    chain.reverse()
    return make_path(source, chain)


def shortest_path(
    out_edges: OutEdges, source: str, target: str, weight: str = "energy"
) -> GraphPath:
    """Return the cheapest chain of transitions from ``source`` to ``target``.

    Raises:
        GraphError: if ``target`` cannot be reached or ``weight`` is unknown.
    """
    return unwind(search(weigh(out_edges, weight), source, target), source, target)


def reachable_from(out_edges: OutEdges, source: str) -> set[str]:
    """Return every posture reachable from ``source`` (itself included), by BFS."""
    seen = {source}
    frontier = [source]
    while frontier:
        node = frontier.pop()
        for edge in out_edges.get(node, ()):
            if edge.to_posture not in seen:
                seen.add(edge.to_posture)
                frontier.append(edge.to_posture)
    return seen
