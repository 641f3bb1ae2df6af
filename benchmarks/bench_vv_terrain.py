"""Benchmark: the V&V campaign loop on the surrogate, on terrain scenarios against ``flat``.

With a ``terrain:`` section the surrogate judges each obstacle by the capability table and
charges the climb from the height profile (``rstar_exec/sim/capability.py``); this times
the batched traverse loop of ``rstar vv run`` (``vv.loop.traverse_batch``, in this
process, every cell of the ``ci-smoke`` campaign) on ``flat`` and on shipped terrain
scenarios with the same worlds, and prints each as a ratio to ``flat``: wall time per
campaign, and wall time per mobility step (a run that sticks on an obstacle ends early, so
the per-step figure is the like-for-like one).

Usage: python benchmarks/bench_vv_terrain.py [--runs N] [--repeat K] [SCENARIO ...]
"""

from __future__ import annotations

import argparse
import time

from rstar_exec.sim.scenario import load_scenario
from vv.campaign import load_campaign
from vv.loop import traverse_batch
from vv.runner import cells_of
from vv.worlds import chunk_worlds, shipped_graph


def campaign_time(campaign, scenario, graph, runs: int) -> tuple[float, int, int]:
    """Return (wall s, mobility steps, faulted runs) of every cell of ``campaign``."""
    steps = faulted = 0
    t0 = time.perf_counter()
    for entry, level in cells_of(campaign):
        ids = list(range(runs))
        res = traverse_batch(
            campaign, scenario, graph, entry, level, ids, chunk_worlds(campaign.master_seed, ids)
        )
        steps += int(res.metrics.steps.sum())
        faulted += int((res.metrics.fault != 0).sum())
    return time.perf_counter() - t0, steps, faulted


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=3, help="best of this many timings")
    ap.add_argument(
        "scenarios", nargs="*", default=["train-shoal", "test-rock-field", "train-pallet-stairs"]
    )
    args = ap.parse_args()
    campaign = load_campaign("ci-smoke").campaign
    graph = shipped_graph()
    rows = {}
    for name in ["flat", *args.scenarios]:
        sc = load_scenario(name)
        best = min(
            (campaign_time(campaign, sc, graph, args.runs) for _ in range(args.repeat)),
            key=lambda r: r[0],
        )
        rows[name] = best
    wall0, steps0, _ = rows["flat"]
    print(f"ci-smoke, {args.runs} runs per cell, surrogate, batched loop, best of {args.repeat}")
    print(
        f"{'scenario':22} {'wall s':>7} {'steps':>8} {'faulted':>7} {'wall/flat':>9} "
        f"{'per step/flat':>13}"
    )
    for name, (wall, steps, faulted) in rows.items():
        per = (wall / max(steps, 1)) / (wall0 / max(steps0, 1))
        print(f"{name:22} {wall:7.3f} {steps:8d} {faulted:7d} {wall / wall0:9.2f} {per:13.2f}")


if __name__ == "__main__":
    main()
