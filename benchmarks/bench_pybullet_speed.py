"""PyBullet plant speed: drives and walks, flat and on terrain, against bare stepSimulation.

Prints, per case: simulated time, wall time, real-time factor, physics steps per wall
second, and the ratio of the plant's wall time to the time spent inside
``stepSimulation`` for the same steps (the same trajectory: timed around each call during
the run; a separate bare loop would not be the same motion, since a robot without its PD
falls and touches the ground more). Every case runs the senses as an uplink does: the
10 Hz proprioception always, and on the terrain scenarios the scanner too (its scans and
DEMs are in the plant's wall time). Ratios only; absolute times depend on the machine.
Each line ends with the ratio this script measured with the code before the guards were
sampled by the loop and the inverse kinematics stacked (commit 85b9aef, on this machine,
2026-12-22), for comparison.

    python benchmarks/bench_pybullet_speed.py [--quick]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

# (label, scenario, mode, distance in metres, plant / bare stepSimulation measured before)
CASES = (
    ("drive 3 m", "flat", "DRIVE", 3.0, 1.43),
    ("walk 1 m", "flat", "WALK", 1.0, 1.48),
    ("drive 3 m", "train-pallet", "DRIVE", 3.0, 1.26),
    ("walk 1 m", "test-rock-field", "WALK", 1.0, 2.53),
)


def _case(name: str, scenario: str, mode: str, distance_m: float, before: float) -> None:
    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.sim.pybullet.plant import PybulletPlant
    from rstar_exec.sim.scenario import load_scenario

    graph = load_graph()
    prim = graph.mobility_primitive(mode)
    plant = PybulletPlant(load_scenario(scenario), graph, 0, posture=prim.from_posture)
    n = max(int(round(distance_m / prim.distance_m)), 1)
    plant._motion(prim)  # warm the gait cache (the crawl's footholds: inverse kinematics)
    plant.world.physics_wall_s = 0.0
    t0 = time.perf_counter()
    energy = dist = 0.0
    for _ in range(n):
        out = plant.execute(prim)
        energy += out.energy_j
        dist += out.telemetry["true_distance_m"]
    wall = time.perf_counter() - t0
    inside = plant.world.physics_wall_s
    print(
        f"{name:9s} {scenario:15s} {n:3d} steps of {prim.name}: {dist:6.3f} m, "
        f"{energy:9.1f} J, sim {plant.time_s:6.1f} s, wall {wall:6.2f} s, "
        f"RTF {plant.time_s / wall:5.1f}, {plant.steps / wall:6.0f} steps/s; "
        f"plant / bare stepSimulation = {wall / inside:4.2f} (before: {before:4.2f})"
    )


def main() -> None:
    """Run the cases (``--quick``: a tenth of the distance)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a tenth of the distance")
    scale = 0.1 if ap.parse_args().quick else 1.0
    np.seterr(all="raise")
    for name, scenario, mode, distance_m, before in CASES:
        _case(name, scenario, mode, distance_m * scale, before)


if __name__ == "__main__":
    main()
