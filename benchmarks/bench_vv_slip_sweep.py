"""Slip recovery: how far R* inch-worms after the rope pulls, as a function of alpha, lambda.

Drives 3 m (the slip-recovery campaign's reference; the traverse is extended to 8 m here so
that slow returns are seen) on ``slip-rope`` (ideal odometry) and ``slip-rope-noisy`` (2 %
odometry and power noise), 50 runs per point, and prints the distance from the switch
away from driving to the switch back (mean, and how many runs returned). Seed 002 saw the
return after about 2 m.

Usage: python benchmarks/bench_vv_slip_sweep.py [--runs N] [--distance M]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from rstar_exec.policy.factory import PolicySpec
from rstar_exec.sim.noise import NoiseLevel
from rstar_exec.sim.scenario import load_scenario
from vv.campaign import Leg, PolicyEntry, load_campaign
from vv.loop import traverse_batch
from vv.worlds import shipped_graph

ALPHAS = (0.05, 0.1, 0.2, 0.3)
LAMBDAS = (250.0, 500.0, 750.0, 1500.0)
DELTA = 5000.0  # J/m, the dictionary's default (README, dictionary section: why)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=50)
    ap.add_argument("--distance", type=float, default=8.0)
    args = ap.parse_args()
    graph = shipped_graph()
    base = load_campaign("slip-recovery").campaign
    campaign = base.model_copy(update={"reference": (Leg(mode="DRIVE", distance_m=args.distance),)})
    started = time.perf_counter()
    for name in ("slip-rope", "slip-rope-noisy"):
        scenario = load_scenario(name)
        print(
            f"\n{name}: return distance (m), mean over runs that returned "
            f"[returned/{args.runs}]; delta {DELTA:g} J/m, rho 0.05"
        )
        print("alpha \\ lambda " + "".join(f"{lam:>16g}" for lam in LAMBDAS))
        for alpha in ALPHAS:
            cells = []
            for lam in LAMBDAS:
                spec = PolicySpec(name="rstar", alpha=alpha, delta=DELTA, lam=lam, rho=0.05)
                m = traverse_batch(
                    campaign,
                    scenario,
                    graph,
                    PolicyEntry(label="r", policy=spec),
                    NoiseLevel(name="none"),
                    range(args.runs),
                ).metrics
                back = ~np.isnan(m.return_m)
                span = (m.return_m - m.leave_m)[back]
                mean = f"{span.mean():.2f}" if span.size else "-"
                cells.append(f"{mean:>9} [{int(back.sum()):>2}]  ")
            print(f"{alpha:>14g} " + "".join(f"{c:>16}" for c in cells))
    print(f"\n({time.perf_counter() - started:.1f} s)")


if __name__ == "__main__":
    main()
