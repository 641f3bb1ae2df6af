"""The two plants agree on the shipped obstacles: over, stuck or faulted, mode by mode.

Each mode's unit primitive runs from its stance until the body is past the scenario's last
obstacle (``TraverseRule``), on the PyBullet robot and on the surrogate with the shipped
capability table; the outcome class must be the same. The quick default cases are two
short DRIVE runs; the full set (every mode on every train-* and test-* scenario) is slow.
"""

from __future__ import annotations

import pytest

from rstar_exec.executive.traverse import traverse
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.capability import TRAVERSE_RULE, footprint, obstacles
from rstar_exec.sim.plants import make_plant
from rstar_exec.sim.scenario import MODES, load_scenario, shipped_scenarios

GRAPH = load_graph()
SHIPPED = [n for n in shipped_scenarios() if n.startswith(("train-", "test-"))]


def _outcomes(name: str, mode: str) -> tuple[tuple[str, str | None], tuple[str, str | None]]:
    sc = load_scenario(name)
    prim = GRAPH.mobility_primitive(mode)
    goal = TRAVERSE_RULE.goal_m(max(o.far_m for o in obstacles(sc.terrain)), footprint(GRAPH, mode))
    got = []
    for plant_name in ("pybullet", "surrogate"):
        plant = make_plant(plant_name, sc, GRAPH, 0, posture=prim.from_posture)
        res = traverse(plant, prim, goal)
        got.append((res.outcome, res.code))
    return got[0], got[1]


@pytest.mark.parametrize(
    ("name", "mode"), [("test-parallel-logs", "DRIVE"), ("test-ditch", "DRIVE")]
)
def test_the_plants_agree_on_two_obstacles(name, mode):
    physics, surrogate = _outcomes(name, mode)
    assert physics[0] == surrogate[0], (physics, surrogate)


# Where the table, recalibrated 2026-12-22 after the borne-square footholds
# (benchmarks/bench_mode_capability.py --write-table), still cannot say what the physics
# does: its cells are one obstacle kind and size each, and these shipped obstacles differ
# from their cell in shape.
DISAGREE = {
    ("train-pallet", "SCULL"): "the pallet is the 0.144 m track-box cell, which faulted "
    "(implausible-motion at 2.74 m, coming off it); the pallet's sculling gets over",
    ("train-shoal", "SCULL"): "the shoal's 10° ramps are 0.57 m long (0.1 m high), the "
    "ramp cell's 1.2 m (0.21 m high): sculling stalls on the long one only",
    ("train-pallet-stairs", "WALK"): "the walk gets up the first 0.144 m layer and sticks "
    "against the second at 1.74 m; the table's 0.08 m step cell sticks, so its 0.144 m "
    "steps take the next failing cell's outcome (joint-tracking, 0.3 m), not a stuck",
}


@pytest.mark.slow
@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("name", SHIPPED)
def test_the_plants_agree_on_every_shipped_obstacle(name, mode, request):
    if (name, mode) in DISAGREE:
        request.applymarker(pytest.mark.xfail(reason=DISAGREE[name, mode], strict=True))
    physics, surrogate = _outcomes(name, mode)
    assert physics[0] == surrogate[0], (physics, surrogate)
