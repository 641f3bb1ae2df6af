"""The closed set of plants, by name: ``make_plant("surrogate", scenario, graph, seed)``.

A dict literal, never a name looked up with getattr. Each entry imports its plant inside
the builder, so naming the surrogate never imports pybullet.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from rstar_exec.errors import PlantError

if TYPE_CHECKING:
    from rstar_exec.feasibility_graph import FeasibilityGraph
    from rstar_exec.sim.plant import Plant
    from rstar_exec.sim.scenario import Scenario

Seed = int | np.random.SeedSequence


def _surrogate(scenario: Scenario, graph: FeasibilityGraph, seed: Seed, **opts: Any) -> Plant:
    from rstar_exec.sim.surrogate import SurrogatePlant

    return SurrogatePlant(scenario, graph, np.random.default_rng(seed), **opts)


def _pybullet(scenario: Scenario, graph: FeasibilityGraph, seed: Seed, **opts: Any) -> Plant:
    from rstar_exec.sim.pybullet.plant import PybulletPlant

    return PybulletPlant(scenario, graph, seed, **opts)


PLANTS: dict[str, Callable[..., Plant]] = {
    "surrogate": _surrogate,
    "pybullet": _pybullet,
}


def plant_names() -> tuple[str, ...]:
    """Return the names ``make_plant`` accepts."""
    return tuple(PLANTS)


def make_plant(
    name: str, scenario: Scenario, graph: FeasibilityGraph, seed: Seed, **opts: Any
) -> Plant:
    """Build the plant called ``name`` on ``scenario`` and ``graph``, seeded with ``seed``.

    Args:
        name: one of :func:`plant_names` (``surrogate``; ``pybullet`` once registered).
        scenario: the loaded scenario.
        graph: the loaded feasibility graph.
        seed: an int or a ``numpy.random.SeedSequence``.
        **opts: plant-specific options (surrogate: ``posture``, ``position_m``).

    Raises:
        PlantError: an unknown plant name or options the plant does not take.
    """
    builder = PLANTS.get(name)
    if builder is None:
        raise PlantError(f"unknown plant {name!r}; one of {', '.join(PLANTS)}")
    try:
        return builder(scenario, graph, seed, **opts)
    except TypeError as exc:
        raise PlantError(f"plant {name}: {exc}") from None
