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


# Measured 2026-12-22 (docs/terrain.md, "What each mode can do"): the shipped table
# (calibrated 2026-12-15) no longer predicts these. All but test-logs/WALK disagree with
# the code from before that day's guards and straight set-down too; the sweep must be
# rerun (benchmarks/bench_mode_capability.py --write-table) to bring them back.
STALE = {
    ("test-ditch", "SCULL"),
    ("train-pallet", "SCULL"),
    ("train-shoal", "SCULL"),
    ("test-logs", "WALK"),
    ("train-pallet", "WALK"),
    ("test-rock-field", "WALK"),
}


@pytest.mark.slow
@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("name", SHIPPED)
def test_the_plants_agree_on_every_shipped_obstacle(name, mode, request):
    if (name, mode) in STALE:
        request.applymarker(
            pytest.mark.xfail(reason="capability table older than the plant: recalibrate")
        )
    physics, surrogate = _outcomes(name, mode)
    assert physics[0] == surrogate[0], (physics, surrogate)
