"""Heightfield grid resolution: build time, stepping cost and edge sharpness per resolution.

For each resolution in 0.02-0.05 m, builds the pallet-stairs terrain, drives two DRIVE
steps and prints the heightfield build time, the physics wall time per step relative to
the plane's, and the width of a box edge as the heightfield draws it (one sample
spacing: the edge is a ramp between two samples). Ratios only.

    python benchmarks/bench_terrain_resolution.py
"""

from __future__ import annotations

import time


def main() -> None:
    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.sim.pybullet.plant import PybulletPlant
    from rstar_exec.sim.scenario import load_scenario
    from rstar_exec.sim.terrain_geometry import TerrainSpec

    graph = load_graph()
    prim = graph.mobility_primitive("DRIVE")

    def physics_per_step(sc) -> tuple[float, float]:
        t0 = time.perf_counter()
        plant = PybulletPlant(sc, graph, 0, posture=prim.from_posture)
        build = time.perf_counter() - t0
        ph0 = plant.world.physics_wall_s
        for _ in range(2):
            plant.execute(prim)
        return (plant.world.physics_wall_s - ph0) / 2, build

    flat, _ = physics_per_step(load_scenario("flat"))
    base = load_scenario("train-pallet-stairs")
    assert base.terrain is not None
    print(" res (m)  samples   build (s)  physics/step vs plane  box edge (m)")
    for res in (0.02, 0.03, 0.04, 0.05):
        spec = TerrainSpec.model_validate({**base.terrain.model_dump(), "resolution_m": res})
        sc = base.model_copy(update={"terrain": spec})
        ny, nx = spec.shape()
        ph, build = physics_per_step(sc)
        print(f" {res:6.2f}  {nx * ny:8d}  {build:9.3f}  {ph / flat:21.2f}  {res:12.2f}")


if __name__ == "__main__":
    main()
