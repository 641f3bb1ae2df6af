"""Measure the transition guard's signals on normal posture transitions and on the failing one.

For every posture transition of the feasibility graph, on each shipped obstacle scenario
at a few body positions (before, at and past its first feature; the robot is put there
in the transition's start posture and settled for 1 s), and on the flat ground at the
start of the course, this runs the transition with the guards recording but never
tripping (``PybulletPlant.guard_check = False``) and prints, per transition: the end-of-
transition posture check's verdict, the body's largest sideways drift (across its start
heading), its largest horizontal drift, its largest turn, its largest roll/pitch, and
for each held wheel the longest time it bore under ``anchor_load_n``. Then it replays
the train-shoal perturbed episode 8 (``EpisodeTask(8, "train-shoal", "perturbed",
2000, 0.3, 16)``), which falls in ``HIGH_TO_DRIVE`` at x ~ 0.98 m, recording the same
signals for every transition of the episode, and prints when the limits of
``rstar_exec/sim/data/plant_limits.yaml`` would have tripped on the failing one.

    flock /tmp/rstar-physics.lock python benchmarks/bench_transition_guard.py \
        [--scenarios a,b] [--offsets -0.6,0,0.4] [--no-episode] [--json out.json]

Physics only (about 20 s of wall time per position on 2 shared cores).
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from rstar_exec.sim.scenario import TEST_OBSTACLES, TRAINING_OBSTACLES

OBSTACLES = TRAINING_OBSTACLES + tuple(sorted(TEST_OBSTACLES))
SETTLE_S = 1.0


def signals(guard, limits) -> dict:  # noqa: ANN001 - a GuardedReference, GuardLimits
    """Return the guard trace's summary figures (the module doc)."""
    from rstar_exec.sim.pybullet.transition_guard import edge_distance, unloaded_s

    tr = np.array(guard.trace)
    lat = guard.lateral_m()
    along = guard.along_m()
    yaw = guard.yaw_change_rad()
    held = [k for k in range(4) if not np.isnan(tr[:, 6 + k]).all()]
    runs = {}
    for k in held:
        loads = tr[:, 6 + k]
        longest = max(
            unloaded_s(tr[: i + 1, 0], loads[: i + 1], limits.unloaded_n) for i in range(len(tr))
        )
        runs[k] = (round(longest, 2), round(float(np.nanmin(loads)), 1))
    edge = math.inf
    if guard.hmap is not None:
        for r in tr:
            pts = np.vstack((r[10:18].reshape(4, 2), r[1:3]))
            edge = min(edge, edge_distance(pts, guard.hmap))
    return {
        "edge_m": round(edge, 3),
        "lateral_m": round(float(np.abs(lat).max()), 4),
        "drift_m": round(float(np.hypot(lat, along).max()), 4),
        "along_end_m": round(float(along[-1]), 4),
        "yaw_rad": round(float(np.abs(yaw).max()), 4),
        "roll_rad": round(float(np.abs(tr[:, 4]).max()), 4),
        "pitch_rad": round(float(np.abs(tr[:, 5]).max()), 4),
        "unloaded": runs,
        "tripped": guard.fault,
    }


def _teleport(plant, x: float) -> None:  # noqa: ANN001 - a PybulletPlant
    """Put the robot's body at ``x`` on the course, above the ground, and settle it."""
    from rstar_exec.sim.pybullet import gaits
    from rstar_exec.sim.pybullet.motor import EnergyMeter
    from rstar_exec.sim.pybullet.transition_guard import WHEEL_LINKS

    w = plant.world
    state = w.full_state()
    base = state["base"]
    dx = x - base[0]
    links = w._p.getLinkStates(w.robot, list(WHEEL_LINKS), physicsClientId=w.cid)
    under = [w.terrain.height_under(s[4][0] + dx, s[4][1]) for s in links]
    before = [w.terrain.height_under(s[4][0], s[4][1]) for s in links]
    base[0] = x
    base[2] += max(under) - max(before) + 0.005
    w.set_full_state(state)
    q = w.joint_state()[0]
    zero, charged = np.zeros(len(q)), np.ones(len(q), bool)
    w.run(lambda t: (q, zero, gaits.ANCHORED, charged), SETTLE_S, EnergyMeter(), plant._wheel_hold)
    plant._x_origin = 0.0


def measure_positions(
    names: list[str], offsets: list[float], only: list[str] | None = None, flat: bool = True
) -> list[dict]:
    """Run every transition at each position of each scenario (guards recording)."""
    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.sim.pybullet.plant import PybulletPlant
    from rstar_exec.sim.pybullet.transition_guard import load_limits
    from rstar_exec.sim.scenario import load_scenario

    graph, limits = load_graph(), load_limits()
    transitions = [
        p
        for p in graph.primitives.values()
        if p.kind == "transition" and (not only or p.name in only)
    ]
    rows = []
    for name in names:
        sc = load_scenario(name, plant="pybullet")
        assert sc.terrain is not None
        first = min(f.at_m for f in sc.terrain.features)
        spots = [("flat", 0.0)] if flat and name == names[0] else []
        spots += [(f"{off:+.1f}", first + off) for off in offsets]
        for label, x in spots:
            for prim in transitions:
                plant = PybulletPlant(sc, graph, 0, posture=prim.from_posture)
                plant.guard_check = False
                _teleport(plant, x)
                out = plant.execute(prim)
                assert plant.last_guard is not None
                row = {
                    "scenario": name,
                    "at": label,
                    "x_m": round(x, 3),
                    "transition": prim.name,
                    "posture_check": out.fault or "ok",
                    **signals(plant.last_guard, limits),
                }
                rows.append(row)
                print(json.dumps(row), flush=True)
    return rows


def measure_episode() -> list[dict]:
    """Replay the failing train-shoal episode; record every transition's signals."""
    from rstar_exec.learn.collect import EpisodeTask, run_task
    from rstar_exec.sim.pybullet import plant as plant_module
    from rstar_exec.sim.pybullet.transition_guard import load_limits, off_map, verdict

    limits = load_limits()
    rows: list[dict] = []
    original = plant_module.PybulletPlant.execute

    def execute(self, prim):  # noqa: ANN001, ANN202
        self.guard_check = False
        out = original(self, prim)
        if prim.kind == "transition":
            g = self.last_guard
            row = {
                "scenario": "train-shoal episode 8",
                "at": "episode",
                "x_m": round(self.position_m, 3),
                "transition": prim.name,
                "posture_check": out.fault or "ok",
                **signals(g, limits),
            }
            if out.fault:
                tr = np.array(g.trace)
                lat = g.lateral_m()
                trip = None
                for i in range(len(tr)):
                    pts = np.vstack((tr[i, 10:18].reshape(4, 2), tr[i, 1:3]))
                    if off_map(pts, g.hmap, limits.off_map_margin_m):
                        trip = (round(float(tr[i, 0]), 2), "off-map", i)
                    else:
                        v = verdict(lat[: i + 1], limits)
                        if v is not None:
                            trip = (round(float(tr[i, 0]), 2), v[0], i)
                    if trip is not None:
                        break
                row["would_trip"] = trip
                if trip is not None:
                    i = trip[2]
                    row["at_trip"] = {
                        "roll_rad": round(float(tr[i, 4]), 3),
                        "pitch_rad": round(float(tr[i, 5]), 3),
                        "yaw_rad": round(float(g.yaw_change_rad()[i]), 3),
                        "lateral_m": round(float(lat[i]), 3),
                    }
                row["series"] = [
                    [round(float(v), 3) for v in (r[0], lat[j], g.yaw_change_rad()[j], *r[6:10])]
                    for j, r in enumerate(tr)
                    if j % 10 == 0
                ]
            rows.append(row)
            print(json.dumps({k: v for k, v in row.items() if k != "series"}), flush=True)
        return out

    plant_module.PybulletPlant.execute = execute  # type: ignore[method-assign]
    try:
        run_task(EpisodeTask(8, "train-shoal", "perturbed", 2000, 0.3, 16, None))
    finally:
        plant_module.PybulletPlant.execute = original  # type: ignore[method-assign]
    return rows


def main() -> None:
    """Parse the arguments, measure, print (and write the rows as JSON when asked)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", default=",".join(OBSTACLES))
    ap.add_argument("--offsets", default="-0.6,0.0,0.4")
    ap.add_argument("--no-episode", action="store_true")
    ap.add_argument("--no-positions", action="store_true")
    ap.add_argument("--json", default=None)
    ap.add_argument("--transitions", default="", help="comma-separated names (default: all)")
    ap.add_argument("--no-flat", action="store_true", help="skip the flat start position")
    a = ap.parse_args()
    t0 = time.perf_counter()
    rows: list[dict] = []
    if not a.no_episode:
        rows += measure_episode()
    if not a.no_positions:
        offsets = [float(v) for v in a.offsets.split(",")]
        only = [t for t in a.transitions.split(",") if t]
        rows += measure_positions(a.scenarios.split(","), offsets, only, not a.no_flat)
    normal = [r for r in rows if r["posture_check"] == "ok"]
    if normal:
        worst = {
            k: max(r[k] for r in normal) for k in ("lateral_m", "drift_m", "yaw_rad", "roll_rad")
        }
        longest = max((u[0] for r in normal for u in r["unloaded"].values()), default=0.0)
        print(f"normal transitions: {len(normal)} of {len(rows)}; worst {worst}")
        print(f"normal: longest held-wheel unloaded run {longest} s")
        both = [
            (u[0], r["lateral_m"], r["transition"], r["scenario"], r["at"])
            for r in normal
            for u in r["unloaded"].values()
            if u[0] > 0.0
        ]
        for b in sorted(both, reverse=True)[:8]:
            print("  unloaded s, lateral m:", b)
    print(f"wall {time.perf_counter() - t0:.0f} s")
    if a.json:
        with open(a.json, "w", encoding="utf-8") as fh:
            json.dump(rows, fh, indent=1)
    _ = math


if __name__ == "__main__":
    main()
