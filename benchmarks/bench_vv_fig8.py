"""Benchmark: the 10,000-run fig8-noise campaign end to end, against a plain scalar loop.

Runs ``rstar vv``'s engine in this process: the whole campaign (every policy x noise level
cell, 10,000 runs each) with the batched loop on local worker processes, plus the report,
and times the plain Python loop over the scalar policy and scalar surrogate plant on the
same worlds for a subset of the runs of every cell (scaled to runs/s). The figure is the
ratio of runs per second. The scalar and batched loops give identical results
(tests/test_vv_runner.py), so the ratio compares like with like.

Usage: python benchmarks/bench_vv_fig8.py [--runs N] [--scalar-runs M] [--workers K]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

from vv.campaign import load_campaign
from vv.loop import traverse_scalar
from vv.report import write_report
from vv.runner import cells_of, run_campaign
from vv.worlds import shipped_graph


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10_000)
    ap.add_argument("--scalar-runs", type=int, default=250)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    loaded = load_campaign("fig8-noise")
    campaign = loaded.campaign.model_copy(update={"runs": args.runs})
    cells = cells_of(campaign)
    graph = shipped_graph()

    t0 = time.perf_counter()
    result = run_campaign(loaded, runs=args.runs, workers=args.workers)
    t_run = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as out:
        t1 = time.perf_counter()
        write_report(result, os.path.join(out, "report"))  # a fresh folder, as vv run makes
        t_report = time.perf_counter() - t1
    total_runs = args.runs * len(cells)
    wall = t_run + t_report

    # The same engine in this one process (chunks, shared worlds, summaries), fewer runs.
    m = min(args.runs, 2500)
    t2 = time.perf_counter()
    run_campaign(loaded, runs=m, workers=1)
    batch_1p = m * len(cells) / (time.perf_counter() - t2)

    # Plain scalar loop, same worlds (the first scalar_runs runs of each cell).
    k = min(args.runs, args.scalar_runs)
    t3 = time.perf_counter()
    for entry, level in cells:
        traverse_scalar(campaign, loaded.scenario, graph, entry, level, range(k))
    scalar = k * len(cells) / (time.perf_counter() - t3)

    verdicts = ", ".join(f"{b.bound.name}: {b.status}" for b in result.bounds)
    print(f"fig8-noise: {args.runs} runs x {len(cells)} cells = {total_runs:,} traverses")
    print(
        f"  end to end ({args.workers} workers + report): {wall:.1f} s "
        f"(runs {t_run:.1f} s, report {t_report:.1f} s) -> {total_runs / wall:,.0f} runs/s"
    )
    print(f"  batched, 1 process, no report ({m} runs/cell): {batch_1p:,.0f} runs/s")
    print(f"  plain scalar loop, 1 process ({k} runs/cell): {scalar:,.0f} runs/s")
    print(
        f"  ratio end-to-end / scalar: {total_runs / wall / scalar:.1f}x; "
        f"batched / scalar, one process each: {batch_1p / scalar:.1f}x"
    )
    print(f"  scalar loop would take {total_runs / scalar:.0f} s for the whole campaign")
    print(f"  bounds: {verdicts}")


if __name__ == "__main__":
    main()
