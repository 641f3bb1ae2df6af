"""Scanner + DEM cost per unit step against that step's physics wall time (issue: <= 10 %).

Drives unit steps of DRIVE on shaped terrain and prints, per step, the wall time spent
inside ``stepSimulation`` and the time spent scanning (``rayTestBatch``) and binning the
DEM (with the ground truth), and their ratio; then the same for a scanner at three scans
per step, and the heightfield's cost against the plane (one DRIVE step each). Ratios
only; absolute times depend on the machine (2 shared vCPUs here).

    python benchmarks/bench_terrain_scan.py [--steps N] [--scenario NAME]
"""

from __future__ import annotations

import argparse
import time


def _run(scenario_name: str, steps: int, rate_hz: float | None) -> None:
    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.sim.pybullet.plant import PybulletPlant
    from rstar_exec.sim.scenario import load_scenario

    graph = load_graph()
    sc = load_scenario(scenario_name)
    if rate_hz is not None and sc.terrain is not None:
        scanner = sc.terrain.scanner.model_copy(update={"rate_hz": rate_hz})
        sc = sc.model_copy(update={"terrain": sc.terrain.model_copy(update={"scanner": scanner})})
    prim = graph.mobility_primitive("DRIVE")
    plant = PybulletPlant(sc, graph, 0, posture=prim.from_posture)
    w, s = plant.world, plant._senses
    rays = sc.terrain.scanner.ray_count() if sc.terrain is not None else 0
    label = "end of step" if not rate_hz else f"{rate_hz:g} Hz"
    print(f"{scenario_name}: scanner {rays} rays/scan, scans {label}")
    print(" step  x (m)  physics (s)  scan+DEM (s)  ratio   rays")
    ratios = []
    for k in range(steps):
        ph0, sc0, r0 = w.physics_wall_s, s.scan_wall_s, s.rays_cast
        out = plant.execute(prim)
        ph, scan = w.physics_wall_s - ph0, s.scan_wall_s - sc0
        ratios.append(scan / ph)
        print(
            f" {k:4d}  {out.telemetry['position_m']:5.2f}  {ph:11.3f}  {scan:12.4f}  "
            f"{scan / ph:5.3f}  {s.rays_cast - r0:5d}"
        )
    print(f" mean ratio {sum(ratios) / len(ratios):.3f}, max {max(ratios):.3f}\n")


def _heightfield_cost() -> None:
    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.sim.pybullet.plant import PybulletPlant
    from rstar_exec.sim.scenario import load_scenario

    graph = load_graph()
    prim = graph.mobility_primitive("DRIVE")
    times = {}
    for name in ("flat", "train-pallet-stairs"):
        plant = PybulletPlant(load_scenario(name), graph, 0, posture=prim.from_posture)
        ph0 = plant.world.physics_wall_s
        t0 = time.perf_counter()
        plant.execute(prim)
        times[name] = (plant.world.physics_wall_s - ph0, time.perf_counter() - t0)
    a, b = times["flat"], times["train-pallet-stairs"]
    print(
        f"heightfield vs plane, one DRIVE step: physics {b[0] / a[0]:.2f}x, "
        f"plant wall {b[1] / a[1]:.2f}x"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--scenario", default="train-pallet-stairs")
    args = ap.parse_args()
    _run(args.scenario, args.steps, None)
    _run(args.scenario, 2, 1.5)
    _heightfield_cost()


if __name__ == "__main__":
    main()
