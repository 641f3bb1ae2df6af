"""Surrogate vs PyBullet on the same scenario: J/m and speed of each mode's unit primitive.

Both plants read the same scenario file (docs/architecture.md), so the V&V harness can run a
campaign on the surrogate thousands of times and on PyBullet a handful; this prints how
far apart they are, mode by mode, on firm ground: the calibration the surrogate's
figures (the graph's nominal C-bar) would need to stand for the physics robot.

Usage: python benchmarks/bench_vv_plants.py [--steps N] [--scenario flat]
"""

from __future__ import annotations

import argparse
import time

from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.plants import make_plant
from rstar_exec.sim.scenario import MODES, load_scenario


def _measure(name: str, scenario, graph, mode: str, steps: int) -> tuple[float, float, float]:
    plant = make_plant(name, scenario, graph, 0, posture=graph.mode_posture(mode))
    prim = graph.mobility_primitive(mode)
    dist = energy = dur = 0.0
    for _ in range(steps):
        out = plant.execute(prim)
        dist += out.distance_m
        energy += out.energy_j
        dur += out.duration_s
    return dist, energy, dur


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3)
    ap.add_argument("--scenario", default="flat")
    args = ap.parse_args()
    graph = load_graph()
    scenario = load_scenario(args.scenario)
    print(f"{args.scenario}, {args.steps} unit steps per mode from its stance")
    print(f"{'mode':9} {'plant':10} {'m/step':>8} {'m/s':>8} {'J/m':>10} {'wall s':>7}")
    for mode in MODES:
        rows = {}
        for name in ("surrogate", "pybullet"):
            t0 = time.perf_counter()
            dist, energy, dur = _measure(name, scenario, graph, mode, args.steps)
            wall = time.perf_counter() - t0
            jpm = energy / dist if dist > 1e-6 else float("inf")
            rows[name] = jpm
            print(
                f"{mode:9} {name:10} {dist / args.steps:8.3f} {dist / dur:8.4f} {jpm:10.1f} "
                f"{wall:7.2f}"
            )
        print(f"{'':9} {'ratio':10} {'':8} {'':8} {rows['pybullet'] / rows['surrogate']:9.1f}x")


if __name__ == "__main__":
    main()
