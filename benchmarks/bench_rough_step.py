"""Run one mode's unit steps toward a single terrain feature on the PyBullet plant.

Builds a one-feature scenario (firm ground, friction 0.8) in a temporary directory, starts
the robot in the mode's stance at x = 0 and prints, per unit step, the body's x and z,
the distance, energy, joint error, tilt, how many footholds the crawl felt, and the fault.
The figures of docs/robot.md's "On uneven ground" come from it, e.g.

    python benchmarks/bench_rough_step.py WALK "{kind: step, at_m: 0.85, height_m: 0.12}" 12
    python benchmarks/bench_rough_step.py DRIVE "{kind: step, at_m: 0.85, height_m: 0.05}" 8

A fourth argument ``climbing`` runs the driven wheels' PI speed loop
(``motor.CLIMBING_MOTOR``; docs/robot.md, Driven wheels).

Usage: python benchmarks/bench_rough_step.py MODE FEATURE STEPS [climbing]
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.pybullet.motor import CLIMBING_MOTOR
from rstar_exec.sim.pybullet.plant import PybulletPlant
from rstar_exec.sim.scenario import MODES, load_scenario

SURFACES = "".join(f"      {m}: {{cost_factor: 1.0, speed_factor: 1.0}}\n" for m in MODES)


def main(argv: list[str]) -> int:
    climbing = argv[3:] == ["climbing"]
    if len(argv) - climbing != 3 or argv[0] not in MODES or not argv[2].isdigit():
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    mode, feature, n = argv[0], argv[1], int(argv[2])
    graph = load_graph()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "one.yaml"
        path.write_text(
            "scenario: one\nlength_m: 5.0\nsurfaces:\n  firm:\n    friction: 0.8\n"
            f"    modes:\n{SURFACES}segments:\n  - {{from_m: 0.0, surface: firm}}\n"
            f"terrain:\n  x_max_m: 6.0\n  features:\n    - {feature}\n"
        )
        scenario = load_scenario(path)
    motor = CLIMBING_MOTOR if climbing else None
    plant = PybulletPlant(scenario, graph, 0, posture=graph.mode_posture(mode), motor=motor)
    step = graph.mobility_primitive(mode)
    t0 = time.perf_counter()
    for i in range(n):
        out = plant.execute(step)
        pos = plant.world.base_pose()[0]
        tel = out.telemetry
        print(
            f"{i:2d} x={pos[0]:.3f} z={pos[2]:.3f} d={tel.get('true_distance_m', 0.0):+.3f} "
            f"E={out.energy_j:7.1f} err={tel.get('joint_error_rad', 0.0):.3f} "
            f"tilt={tel.get('tilt_rad', 0.0):.3f} felt={tel.get('footholds_probed', '-')} "
            f"fault={out.fault}",
            flush=True,
        )
        if out.fault:
            break
    print(f"wall {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
