"""Seed 001 Fig. 5's ground truth: labelled test states by counterfactual rollouts.

For each test obstacle the expert (``learn/expert.py``) drives the PyBullet robot from the
start; at ``--states`` positions spread over the window ``[at − 1.5, at + 0.3]`` m of body
position (``at``: the first feature's near edge, so the obstacle is in the DEM at the
first state and under the front wheels at the last) the whole plant is checkpointed
(``learn/counterfactual.py``) and the observation kept (the DEM with its NaN cells, the
truth, the feature vector). Then every mode is rolled out from the checkpoint for
``--horizon`` decisions and ``--tail`` expert decisions; the walk resumes from the
checkpoint. The walk stops at its first fault, past the window, or after 40 decisions.

One file per obstacle (``<scenario>.npz``, no pickles), so a run can be split under the
physics lock::

    for s in test-ditch test-logs test-mound-side-slope test-parallel-logs test-rock-field; do
        flock /tmp/rstar-physics.lock python benchmarks/precision_ground_truth.py --scenario $s
    done
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from rstar_exec.sim.scenario import TEST_OBSTACLES

OUT = Path(__file__).resolve().parents[1] / "rstar_exec" / "learn" / "data" / "precision-states"
TESTS = tuple(sorted(TEST_OBSTACLES))


def main(argv: list[str] | None = None) -> int:
    """Run one obstacle (or all) and write its labelled states."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", action="append", help="a test scenario (default: all five)")
    ap.add_argument("--states", type=int, default=6)
    ap.add_argument("--horizon", type=int, default=3)
    ap.add_argument("--tail", type=int, default=0)
    ap.add_argument("--before-m", type=float, default=1.5)
    ap.add_argument("--after-m", type=float, default=0.3)
    ap.add_argument("--out", type=Path, default=OUT)
    a = ap.parse_args(argv)

    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.learn import counterfactual as cf
    from rstar_exec.learn.expert import plan_course
    from rstar_exec.learn.features import FEATURE_NAMES, features, zero_observation
    from rstar_exec.learn.reward import COMPONENTS, load_reward_config
    from rstar_exec.sim.pybullet.plant import PybulletPlant
    from rstar_exec.sim.scenario import load_scenario

    graph, cfg = load_graph(), load_reward_config()
    modes = tuple(graph.modes)
    a.out.mkdir(parents=True, exist_ok=True)
    n_steps = a.horizon + a.tail
    for name in a.scenario or TESTS:
        t0 = time.perf_counter()
        sc = load_scenario(name, plant="pybullet")
        plan = plan_course(sc, graph)
        assert sc.terrain is not None
        at = min(f.at_m for f in sc.terrain.features)
        lo, hi = at - a.before_m, at + a.after_m
        targets = list(np.linspace(lo, hi, a.states))
        plant = PybulletPlant(sc, graph, 0, posture=graph.mode_posture("DRIVE"))
        obs = zero_observation("DRIVE", plant.posture)
        rec: dict[str, list] = {k: [] for k in ("S", "dem", "dem_truth", "position_m", "mode_now")}
        faults, rewards, permitted, comps, nst = [], [], [], [], []
        walk_fault = ""
        for _ in range(40):
            here = plant.position_m
            if here > hi + 0.05 or not targets:
                break
            if here >= targets[0] - 1e-9 and obs.dem is not None:
                while targets and here >= targets[0] - 1e-9:
                    targets.pop(0)
                cp = cf.checkpoint(plant)
                row_f, row_r, row_p, row_c, row_n = [], [], [], [], []
                for m in modes:
                    cf.restore(plant, cp)
                    r = cf.rollout(
                        plant,
                        graph,
                        m,
                        plan,
                        cfg,
                        horizon=a.horizon,
                        expert_tail=a.tail,
                        goal_m=sc.length_m,
                    )
                    c = np.zeros((n_steps, len(COMPONENTS)))
                    c[: len(r.steps)] = [s.components for s in r.steps]
                    row_f.append(r.fault)
                    row_r.append(r.discounted_reward)
                    row_p.append(r.permitted)
                    row_c.append(c)
                    row_n.append(len(r.steps))
                    print(
                        f"{name} x={here:.2f} {m}: fault={r.fault or '-'} "
                        f"R={r.discounted_reward:+.3f} permitted={r.permitted}",
                        flush=True,
                    )
                cf.restore(plant, cp)
                cf.release(plant, cp)
                rec["S"].append(features(obs))
                rec["dem"].append(np.asarray(obs.dem, np.float32))
                rec["dem_truth"].append(np.asarray(obs.dem_truth, np.float32))
                rec["position_m"].append(here)
                rec["mode_now"].append(graph.posture(plant.posture).mode or "")
                faults.append(row_f)
                rewards.append(row_r)
                permitted.append(row_p)
                comps.append(row_c)
                nst.append(row_n)
            step, seen = cf.decide(plant, graph, plan.mode_at(here), cfg)
            if step.fault or seen is None:
                walk_fault = f"{step.fault} at {plant.position_m:.2f} m in {step.mode}"
                break
            obs = seen
        meta = {
            "scenario": name,
            "modes": list(modes),
            "feature_names": list(FEATURE_NAMES),
            "reward_names": list(COMPONENTS),
            "horizon": a.horizon,
            "tail": a.tail,
            "gamma": 0.8,
            "window_m": [lo, hi],
            "walk_fault": walk_fault,
            "seed": 0,
            "wall_s": round(time.perf_counter() - t0, 1),
        }
        np.savez_compressed(
            a.out / f"{name}.npz",
            meta=np.frombuffer(json.dumps(meta, sort_keys=True).encode(), np.uint8),
            S=np.array(rec["S"], np.float64).reshape(-1, len(FEATURE_NAMES)),
            dem=np.array(rec["dem"], np.float32).reshape(-1, 20, 18),
            dem_truth=np.array(rec["dem_truth"], np.float32).reshape(-1, 20, 18),
            position_m=np.array(rec["position_m"], np.float64),
            mode_now=np.array(rec["mode_now"], dtype="U16"),
            fault=np.array(faults, dtype="U32").reshape(-1, len(modes)),
            discounted_reward=np.array(rewards, np.float64).reshape(-1, len(modes)),
            permitted=np.array(permitted, bool).reshape(-1, len(modes)),
            components=np.array(comps, np.float64).reshape(
                -1, len(modes), n_steps, len(COMPONENTS)
            ),
            n_steps=np.array(nst, np.int64).reshape(-1, len(modes)),
        )
        print(
            f"{name}: {len(rec['S'])} states, walk {walk_fault or 'no fault'}, {meta['wall_s']} s",
            flush=True,
        )
        if not math.isfinite(meta["wall_s"]):
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
