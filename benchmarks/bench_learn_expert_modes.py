"""Each mode alone over a training obstacle on PyBullet: where it stalls (the expert's evidence).

    python benchmarks/bench_learn_expert_modes.py [SCENARIO ...] [--modes DRIVE,WALK] [--steps N]

For each scenario (default: the three training obstacles) and mode, the robot starts in
the mode's stance and runs unit steps of that mode until a fault (the plant's or
``check_physics``: fall, tip-over, stuck), the course's end, or ``--steps``. Prints where
it ended, why, and the largest |pitch| / |roll| seen. These were the figures behind the
expert's first capabilities; he now reads the measured capability table
(``rstar_exec/sim/data/capability.yaml``, ``benchmarks/bench_mode_capability.py``;
docs/learning.md, "The expert"), and this script is a quick check of single modes.
Heavy: run it under the shared CPU lock.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from rstar_exec.executive.faults import check_physics
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.pybullet.plant import PybulletPlant
from rstar_exec.sim.scenario import load_scenario


def run(scenario: str, mode: str, steps: int) -> str:
    graph = load_graph()
    sc = load_scenario(scenario, plant="pybullet")
    plant = PybulletPlant(sc, graph, 0, posture=graph.mode_posture(mode))
    prim = graph.mobility_primitive(mode)
    pitch = roll = 0.0
    why = f"budget of {steps} steps"
    t0 = time.perf_counter()
    for _ in range(steps):
        out = plant.execute(prim)
        o = out.observation
        assert o is not None
        pitch = max(pitch, float(np.degrees(np.abs(o.channel("pitch_rad")).max())))
        roll = max(roll, float(np.degrees(np.abs(o.channel("roll_rad")).max())))
        fault = out.fault or (f.kind if (f := check_physics(out, prim)) else None)
        if fault:
            why = fault
            break
        if plant.position_m >= sc.length_m:
            why = "course end"
            break
    wall = time.perf_counter() - t0
    return (
        f"{scenario:22s} {mode:9s} ended at {plant.position_m:5.2f} m ({why}); "
        f"max |pitch| {pitch:4.1f} deg, |roll| {roll:4.1f} deg; {wall:.0f} s wall"
    )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument(
        "scenarios", nargs="*", default=["train-pallet", "train-pallet-stairs", "train-shoal"]
    )
    ap.add_argument("--modes", default="DRIVE,INCHWORM,SCULL,WALK")
    ap.add_argument("--steps", type=int, default=50)
    a = ap.parse_args()
    for s in a.scenarios:
        for m in a.modes.split(","):
            print(run(s, m, a.steps), flush=True)


if __name__ == "__main__":
    main()
