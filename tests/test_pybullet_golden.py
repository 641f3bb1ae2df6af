"""The stepping loop's results pinned: energies, telemetry and end states of short runs.

``tests/data/pybullet_golden.json`` holds the figures of the stepping loop as it was
before it was vectorised (recorded on main, 2026-12-15, with ``python
tests/test_pybullet_golden.py --record``): every later change to how the loop computes
must give the same physics. The runs cover every wheel law (driven with the speed ramp,
held, free, mixed), a transition, the crawl, a rope pull and a seized wheel, and the
10 Hz proprioception. On the machine that recorded them the runs are bit-identical; on
another x86 CPU numpy's vector kernels (transcendentals, pairwise sums) round differently
in the last bit, and a contact-rich run carries that to 1e-7 relative (8.3e-7 at most,
measured on an AMD EPYC against figures recorded on another machine, 2026-12-22).
Tolerance 1e-5 relative: above that spread, and still far below what a change to the
physics (a gain, a wheel law, a force) would move.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from test_pybullet_terrain import SURF  # the one firm-ground block of these tests

from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.pybullet.plant import PybulletPlant
from rstar_exec.sim.scenario import load_scenario

GOLDEN = Path(__file__).parent / "data" / "pybullet_golden.json"
GRAPH = load_graph()
# an inch-worm step under a 200 N pull with its front-right wheel seized from the start
PULLED = (
    "scenario: golden-pulled\nlength_m: 5.0\n"
    + SURF
    + """slips:
  - kind: pull
    at_m: 0.0
    force_n: 200.0
    duration_s: 2.0
    progress: {DRIVE: 0.0, INCHWORM: 0.5, SCULL: 0.0, WALK: 0.0}
    energy_factor: {DRIVE: 1.0, INCHWORM: 1.0, SCULL: 1.0, WALK: 1.0}
faults:
  - {kind: locked-wheel, at_m: 0.0, count: 1, modes: [INCHWORM]}
"""
)
CASES = {
    "drive": ("flat", "DRIVE_STANCE", ("DRIVE_STEP", "DRIVE_STEP", "DRIVE_TO_SCULL")),
    "walk": ("flat", "WALK_STANCE", ("WALK_STEP",)),
    "pulled": ("pulled", "INCHWORM_STANCE", ("INCHWORM_STEP",)),
}


def _figures(case: str, tmp: Path) -> dict[str, list[float]]:
    """Run one case; return its figures by name (one list per executed primitive + end)."""
    scenario_name, posture, steps = CASES[case]
    if scenario_name == "pulled":
        path = tmp / "golden-pulled.yaml"
        path.write_text(PULLED)
        scenario = load_scenario(path)
    else:
        scenario = load_scenario(scenario_name)
    plant = PybulletPlant(scenario, GRAPH, 0, posture=posture)
    out: dict[str, list[float]] = {}
    for k, name in enumerate(steps):
        res = plant.execute(GRAPH.primitives[name])
        tel = {key: float(v) for key, v in res.telemetry.items()}
        out[f"{k}:{name}:keys"] = sorted(tel)  # type: ignore[assignment]
        out[f"{k}:{name}"] = [float(res.energy_j), float(res.duration_s)] + [
            tel[key] for key in sorted(tel)
        ]
        out[f"{k}:{name}:fault"] = [] if res.fault is None else [res.fault]  # type: ignore[list-item]
        obs = res.observation
        assert obs is not None
        out[f"{k}:{name}:trace"] = obs.trace.ravel().tolist()
    state = plant.world.full_state()
    out["end"] = [*state["base"], *state["q"], *state["qd"], *state["integral"]]
    return out


@pytest.mark.parametrize("case", sorted(CASES))
def test_short_runs_give_the_recorded_physics(case: str, tmp_path: Path) -> None:
    want = json.loads(GOLDEN.read_text())[case]
    got = _figures(case, tmp_path)
    assert sorted(got) == sorted(want)
    for key, values in want.items():
        if key.endswith((":keys", ":fault")):
            assert got[key] == values, key
        else:
            a, b = np.array(got[key], float), np.array(values, float)
            assert a.shape == b.shape, key
            np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-9, err_msg=key)


if __name__ == "__main__" and sys.argv[1:] == ["--record"]:
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        figures = {case: _figures(case, Path(d)) for case in sorted(CASES)}
    GOLDEN.write_text(json.dumps(figures, indent=1) + "\n")
    print(f"wrote {GOLDEN}")
