"""Walk toward one step on the PyBullet plant and print each stride (a short probe).

Builds a one-step scenario (firm ground, friction 0.8, the step's edge at ``AT`` m, its
height ``H`` m) in a temporary directory, starts the robot in WALK_STANCE at x = 0 and
runs WALK_STEP until the body is over the step (``TraverseRule``'s goal: the edge + the
rear-wheel offset + 0.05 m), a stride faults (the executive's rules, ``step_fault``) or
``N`` strides have run. Per stride: the body's x and z, the distance measured, energy,
tilt, the largest jump between two ticks, how many footholds the crawl felt, the wheel
loads at the end (N, FR RR RL FL), the fewest wheels bearing >= 20 N in any 10 Hz sample
of the stride (a crawl lifts one at a time, and the foot diagonal to it bears little
at the sway's end: 2 is its normal on level ground), each leg's planned step (m, FR RR
RL FL; ``choose_step`` keeps the wheels off edges), where each wheel stands at the end
(x from the edge / z of its bottom, m) and the fault. docs/robot.md's straight set-down
figures come from it, e.g.

    python benchmarks/probe_walk_step.py 0.95 0.2 20

Usage: python benchmarks/probe_walk_step.py AT H N
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from rstar_exec.executive.traverse import step_fault
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.capability import TRAVERSE_RULE, footprint, obstacles
from rstar_exec.sim.pybullet.model import WHEEL_RADIUS
from rstar_exec.sim.pybullet.plant import PybulletPlant
from rstar_exec.sim.scenario import MODES, load_scenario

SURFACES = "".join(f"      {m}: {{cost_factor: 1.0, speed_factor: 1.0}}\n" for m in MODES)
LOADED_N = 20.0  # a wheel bearing this much is standing (a quarter of the weight ~300 N)


def main(argv: list[str]) -> int:
    try:
        at, height, n = float(argv[0]), float(argv[1]), int(argv[2])
    except (IndexError, ValueError):
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    graph = load_graph()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "one.yaml"
        path.write_text(
            "scenario: one\nlength_m: 5.0\nsurfaces:\n  firm:\n    friction: 0.8\n"
            f"    modes:\n{SURFACES}segments:\n  - {{from_m: 0.0, surface: firm}}\n"
            f"terrain:\n  x_max_m: 6.0\n  features:\n"
            f"    - {{kind: step, at_m: {at}, height_m: {height}}}\n"
        )
        scenario = load_scenario(path)
    goal = TRAVERSE_RULE.goal_m(
        max(o.far_m for o in obstacles(scenario.terrain)), footprint(graph, "WALK")
    )
    plant = PybulletPlant(scenario, graph, 0, posture=graph.mode_posture("WALK"))
    step = graph.mobility_primitive("WALK")
    fewest: list[int] = []
    monitor = plant._senses.monitor

    def watched(t: float, tau: np.ndarray) -> float:
        loads = [plant.world.wheel_ground_contact(leg)[0] for leg in range(4)]
        fewest.append(sum(f >= LOADED_N for f in loads))
        return monitor(t, tau)

    plant._senses.monitor = watched  # type: ignore[method-assign]
    steps: list[tuple[float, ...]] = []
    stride = plant._stride

    def recorded(q_stance: np.ndarray, primitive: object) -> object:
        motion, prober = stride(q_stance, primitive)  # type: ignore[arg-type]
        steps.append(prober.footing.step or ())
        return motion, prober

    plant._stride = recorded  # type: ignore[assignment,method-assign]
    print(f"edge {at} m, height {height} m, goal x {goal:.3f} m")
    t0, total, verdict = time.perf_counter(), 0.0, f"not over after {n} strides"
    for i in range(n):
        fewest.clear()
        steps.clear()
        out = plant.execute(step)
        total += out.energy_j
        tel = out.telemetry
        pos = plant.world.base_pose()[0]
        loads = " ".join(f"{plant.world.wheel_ground_contact(leg)[0]:4.0f}" for leg in range(4))
        code = step_fault(out, step)
        w = plant.world
        wheels = [
            w._p.getLinkState(w.robot, 8 * leg + 7, physicsClientId=w.cid)[4] for leg in range(4)
        ]
        feet = " ".join(f"{c[0] - at:+.2f}/{c[2] - WHEEL_RADIUS:.2f}" for c in wheels)
        print(
            f"{i:2d} x={plant.position_m:.3f} z={pos[2]:.3f} d={out.distance_m:+.3f} "
            f"E={out.energy_j:7.1f} tilt={tel.get('tilt_rad', 0.0):.3f} "
            f"jump={tel['max_tick_jump_m']:.4f} felt={tel.get('footholds_probed', 0):.0f} "
            f"loads=[{loads}] fewest={min(fewest, default=-1)} "
            f"steps=[{' '.join(f'{v:.2f}' for v in (steps[0] if steps else ()))}] "
            f"feet=[{feet}] fault={code}",
            flush=True,
        )
        if code:
            verdict = f"{code} at stride {i} (x {plant.position_m:.3f} m)"
            break
        if plant.position_m >= goal:
            verdict = f"over after {i + 1} strides"
            break
    print(f"RESULT edge {at}: {verdict}, {total:.0f} J, wall {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
