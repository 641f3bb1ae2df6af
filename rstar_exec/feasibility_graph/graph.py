"""The feasibility graph as an immutable value with its queries (seed 002, §4, Fig. 4).

Build one with :func:`rstar_exec.feasibility_graph.load_graph` (from a file) or
:func:`rstar_exec.feasibility_graph.build_graph` (from models); both validate first,
so a :class:`FeasibilityGraph` always holds a graph that passed every rule.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable, Mapping, Sequence
from functools import cached_property
from types import MappingProxyType

from rstar_exec.errors import GraphError
from rstar_exec.feasibility_graph.model import Posture, Primitive
from rstar_exec.feasibility_graph.planner import (
    WEIGHTS,
    GraphPath,
    Weighted,
    make_path,
    reachable_from,
    search,
    unwind,
    weigh,
    weight_of,
)


class FeasibilityGraph:
    """Verified postures (nodes) and primitives (edges), with path queries.

    Attributes:
        name: the graph's name (``robosimian``).
        version: its version number.
        modes: the mobility modes, in the order of the file (the dictionary's order).
        postures: posture name -> :class:`Posture` (read-only).
        primitives: primitive name -> :class:`Primitive` (read-only).
        safe_posture: the one posture marked ``safe``.
    """

    def __init__(
        self,
        name: str,
        version: int,
        modes: Sequence[str],
        postures: Iterable[Posture],
        primitives: Iterable[Primitive],
        *,
        source: str = "<graph>",
        locations: Mapping[tuple[str, ...], tuple[int, int]] | None = None,
    ) -> None:
        """Index already-validated parts; use ``load_graph``/``build_graph`` instead.

        Args:
            name: the graph's name.
            version: its version.
            modes: the modes, in dictionary order.
            postures: the postures.
            primitives: the primitives.
            source: the file it came from (diagnostics carry it).
            locations: ``("modes",)``, ``("postures", NAME)`` or ``("primitives", NAME)``
                -> (line, column) in ``source``, for later located diagnostics.
        """
        self.source = source
        self._locations = dict(locations or {})
        self.name = name
        self.version = version
        self.modes: tuple[str, ...] = tuple(modes)
        self.postures: Mapping[str, Posture] = MappingProxyType({p.name: p for p in postures})
        self.primitives: Mapping[str, Primitive] = MappingProxyType({p.name: p for p in primitives})
        safe = [p.name for p in self.postures.values() if p.safe]
        self.safe_posture: str = safe[0] if safe else ""
        out: dict[str, list[Primitive]] = {name: [] for name in self.postures}
        callable_from: dict[str, list[Primitive]] = {name: [] for name in self.postures}
        inbound: dict[str, list[Primitive]] = {name: [] for name in self.postures}
        self._mobility: dict[str, Primitive] = {}
        for prim in sorted(self.primitives.values(), key=lambda p: p.name):
            callable_from.setdefault(prim.from_posture, []).append(prim)
            if prim.kind == "transition":
                out.setdefault(prim.from_posture, []).append(prim)
                inbound.setdefault(prim.to_posture, []).append(prim)
            elif prim.mode is not None:
                self._mobility.setdefault(prim.mode, prim)
        # Out-edges sorted by name so every search visits them in one fixed order.
        self._out = {k: tuple(v) for k, v in out.items()}
        # One weighted adjacency per weight: the search then reads plain floats.
        self._by_weight = {w: weigh(self._out, w) for w in WEIGHTS}
        self._in = {k: tuple(v) for k, v in inbound.items()}
        self._callable = {k: tuple(v) for k, v in callable_from.items()}
        self._mode_posture = {p.mode: p.name for p in self.postures.values() if p.mode is not None}

    def __repr__(self) -> str:
        return (
            f"FeasibilityGraph({self.name!r} v{self.version}: {len(self.postures)} "
            f"postures, {len(self.primitives)} primitives)"
        )

    @cached_property
    def sha256(self) -> str:
        """Hash of the graph's canonical JSON (sorted keys), to pin it in state files."""
        body = {
            "graph": self.name,
            "version": self.version,
            "modes": list(self.modes),
            "postures": [p.model_dump(mode="json") for p in self.postures.values()],
            "primitives": [p.model_dump(mode="json") for p in self.primitives.values()],
        }
        text = json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=False)
        return hashlib.sha256(text.encode("utf-8")).hexdigest()

    def locate(self, *key: str) -> tuple[int, int]:
        """Return the (line, column) of ``("modes",)`` or ``(section, name)`` in the source."""
        return self._locations.get(tuple(key), (1, 1))

    # -- lookups ---------------------------------------------------------------------

    def posture(self, name: str) -> Posture:
        """Return the posture ``name``.

        Raises:
            GraphError: if there is none.
        """
        try:
            return self.postures[name]
        except (KeyError, TypeError):
            raise GraphError(
                f"unknown posture {name!r}; known: {', '.join(sorted(self.postures))}"
            ) from None

    def _check_mode(self, mode: str) -> None:
        if mode not in self._mobility:
            raise GraphError(f"unknown mode {mode!r}; known: {', '.join(self.modes)}")

    def mobility_primitive(self, mode: str) -> Primitive:
        """Return the unit mobility primitive of ``mode``.

        Raises:
            GraphError: if the mode is unknown.
        """
        self._check_mode(mode)
        return self._mobility[mode]

    def mode_posture(self, mode: str) -> str:
        """Return the posture ``mode``'s mobility primitive starts and ends in.

        Raises:
            GraphError: if the mode is unknown.
        """
        self._check_mode(mode)
        return self._mode_posture[mode]

    def lower_bounds(self) -> dict[str, float]:
        """Return mode -> C̄ (J/m) of its mobility primitive, the prior that seeds R*."""
        return {m: float(self._mobility[m].lower_bound_j_per_m or 0.0) for m in self.modes}

    def neighbours(self, posture: str) -> tuple[str, ...]:
        """Return the postures one transition away from ``posture``, sorted, no repeats.

        Raises:
            GraphError: if the posture is unknown.
        """
        self.posture(posture)
        return tuple(sorted({p.to_posture for p in self._out[posture]}))

    def transitions_from(self, posture: str) -> tuple[Primitive, ...]:
        """Return the transition primitives leaving ``posture``, sorted by name."""
        self.posture(posture)
        return self._out[posture]

    def transitions_into(self, posture: str) -> tuple[Primitive, ...]:
        """Return the transition primitives arriving at ``posture``, sorted by name."""
        self.posture(posture)
        return self._in[posture]

    def callable_from(self, posture: str) -> tuple[Primitive, ...]:
        """Return every primitive (mobility or transition) that starts in ``posture``."""
        self.posture(posture)
        return self._callable[posture]

    def _weighted(self, weight: str) -> Mapping[str, Weighted]:
        weight_of(weight)
        return self._by_weight[weight]

    # -- paths -------------------------------------------------------------------------

    def shortest_path(self, a: str, b: str, weight: str = "energy") -> GraphPath:
        """Return the cheapest chain of transitions from ``a`` to ``b``.

        Args:
            a: start posture.
            b: end posture.
            weight: ``energy`` (J) or ``duration`` (s). Ties: fewer primitives, then
                the lexicographically smallest sequence of names (``planner``).

        Returns:
            The path; empty (zero totals) when ``a == b``.

        Raises:
            GraphError: if a posture is unknown, ``b`` is unreachable or the weight unknown.
        """
        self.posture(a)
        self.posture(b)
        weight_of(weight)
        if a == b:
            return make_path(a, ())
        return unwind(search(self._weighted(weight), a, b), a, b)

    def path_to_mode(self, posture: str, mode: str, weight: str = "energy") -> GraphPath:
        """Return the cheapest path from ``posture`` to where ``mode``'s primitive starts."""
        return self.shortest_path(posture, self.mode_posture(mode), weight)

    def reachable(self, a: str, b: str) -> bool:
        """Tell whether some chain of transitions leads from ``a`` to ``b``.

        Raises:
            GraphError: if a posture is unknown.
        """
        self.posture(a)
        self.posture(b)
        return b in reachable_from(self._out, a)

    def reachable_set(self, a: str) -> frozenset[str]:
        """Return every posture reachable from ``a`` (``a`` included)."""
        self.posture(a)
        return frozenset(reachable_from(self._out, a))

    def transition_matrix(
        self, modes: Sequence[str] | None = None, weight: str = "energy"
    ) -> dict[tuple[str, str], GraphPath]:
        """Return, per (from_mode, to_mode), the cheapest path between their postures.

        One Dijkstra per source mode. The diagonal holds empty paths.

        Args:
            modes: the modes to include (default: all, in graph order).
            weight: ``energy`` or ``duration``.

        Raises:
            GraphError: if a mode is unknown or a pair is unreachable.
        """
        chosen = self.modes if modes is None else tuple(modes)
        for mode in chosen:
            self._check_mode(mode)
        weight_of(weight)
        matrix: dict[tuple[str, str], GraphPath] = {}
        for src in chosen:
            start = self._mode_posture[src]
            settled = search(self._weighted(weight), start)
            for dst in chosen:
                end = self._mode_posture[dst]
                matrix[(src, dst)] = (
                    make_path(start, ()) if start == end else unwind(settled, start, end)
                )
        return matrix
