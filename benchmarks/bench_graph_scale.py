"""Feasibility graph at seed 002's scale: 1,000 postures and 10,000 primitives.

Seed 002 (Table 1) reports 0.62 GB for the whole decision module, "statically allocated
to simulate hundreds of modes and thousands of primitives". This builds such a graph
(200 modes, each with a posture and a mobility primitive; 9,800 transitions: a two-way
ring so every posture reaches every other, plus random chords), then reports:

- build time: pydantic models, validation (every rule), indexing; and a full load of the
  same graph written as YAML through ``yamlio`` (the path a ground file takes);
- path-query time of ``FeasibilityGraph.shortest_path`` against a plain-dict Dijkstra
  (heapq, float labels, no tie-break, no checks) on the same pairs in the same process;
- ``transition_matrix`` over all 200 modes (the executive's precomputation);
- the graph's memory (tracemalloc peak while building it) next to the 0.62 GB.

Run: ``python benchmarks/bench_graph_scale.py [--postures N] [--primitives M] [--queries Q]``.
"""

from __future__ import annotations

import argparse
import heapq
import random
import tempfile
import time
import tracemalloc
from pathlib import Path

from rstar_exec.feasibility_graph import N_JOINTS, Posture, Primitive, build_graph, load_graph
from rstar_exec.feasibility_graph.loader import parse_document
from rstar_exec.yamlio import load_file

SEED_002_GB = 0.62


def make_parts(n_postures: int, n_primitives: int, n_modes: int, rng: random.Random):
    names = [f"P{i:05d}" for i in range(n_postures)]
    modes = [f"M{i:04d}" for i in range(n_modes)]
    joints = tuple(round(rng.uniform(-3.0, 3.0), 3) for _ in range(N_JOINTS))
    postures = [
        Posture(
            name=n, joints=joints, safe=(i == 0), mode=modes[i - 1] if 1 <= i <= n_modes else None
        )
        for i, n in enumerate(names)
    ]
    prims = []
    for i, m in enumerate(modes):
        home = names[i + 1]
        cost = rng.uniform(5.0, 200.0)
        prims.append(
            Primitive(
                name=f"MOB_{m}",
                kind="mobility",
                mode=m,
                from_posture=home,
                to_posture=home,
                distance_m=0.1,
                duration_s=2.0,
                energy_j=cost * 0.1,
                lower_bound_j_per_m=cost,
            )
        )
    edges = set()
    for i in range(n_postures):  # two-way ring: strongly connected
        edges.add((i, (i + 1) % n_postures))
        edges.add(((i + 1) % n_postures, i))
    while len(edges) < n_primitives - n_modes:
        a, b = rng.randrange(n_postures), rng.randrange(n_postures)
        if a != b:
            edges.add((a, b))
    for k, (a, b) in enumerate(sorted(edges)):
        prims.append(
            Primitive(
                name=f"T{k:06d}",
                kind="transition",
                from_posture=names[a],
                to_posture=names[b],
                energy_j=round(rng.uniform(1.0, 50.0), 3),
                duration_s=round(rng.uniform(1.0, 20.0), 3),
            )
        )
    return names, modes, postures, prims


def plain_dijkstra(adj: dict[str, list[tuple[str, float]]], a: str, b: str) -> float:
    """Baseline: textbook Dijkstra over a dict of (neighbour, weight) lists."""
    dist = {a: 0.0}
    heap = [(0.0, a)]
    done = set()
    while heap:
        d, u = heapq.heappop(heap)
        if u in done:
            continue
        if u == b:
            return d
        done.add(u)
        for v, w in adj.get(u, ()):
            nd = d + w
            if nd < dist.get(v, float("inf")):
                dist[v] = nd
                heapq.heappush(heap, (nd, v))
    return float("inf")


def to_yaml(modes, postures, prims) -> str:
    lines = ["graph: bench", "version: 1", f"modes: [{', '.join(modes)}]", "postures:"]
    for p in postures:
        lines.append(
            f"  - {{name: {p.name}, safe: {str(p.safe).lower()}, "
            + (f"mode: {p.mode}, " if p.mode else "")
            + f"joints: [{', '.join(str(j) for j in p.joints)}]}}"
        )
    lines.append("primitives:")
    for q in prims:
        extra = (
            f", mode: {q.mode}, distance_m: {q.distance_m}, "
            f"lower_bound_j_per_m: {q.lower_bound_j_per_m}"
            if q.kind == "mobility"
            else ""
        )
        lines.append(
            f"  - {{name: {q.name}, kind: {q.kind}, from_posture: {q.from_posture}, "
            f"to_posture: {q.to_posture}, duration_s: {q.duration_s}, "
            f"energy_j: {q.energy_j}{extra}}}"
        )
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--postures", type=int, default=1000)
    ap.add_argument("--primitives", type=int, default=10_000)
    ap.add_argument("--modes", type=int, default=200)
    ap.add_argument("--queries", type=int, default=300)
    ap.add_argument("--seed", type=int, default=2)
    args = ap.parse_args()
    rng = random.Random(args.seed)

    tracemalloc.start()
    t0 = time.perf_counter()
    names, modes, postures, prims = make_parts(args.postures, args.primitives, args.modes, rng)
    t1 = time.perf_counter()
    parts_bytes, _ = tracemalloc.get_traced_memory()
    graph = build_graph("bench", 1, modes, postures, prims)
    t2 = time.perf_counter()
    current, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    print(
        f"graph: {len(graph.postures):,} postures, {len(graph.primitives):,} primitives, "
        f"{len(graph.modes)} modes"
    )
    print(f"build: models {t1 - t0:.3f} s, validate + index {t2 - t1:.3f} s")
    print(
        f"memory (tracemalloc, models + graph): {current / 2**20:.1f} MiB held, "
        f"{peak / 2**20:.1f} MiB peak = {peak / (SEED_002_GB * 1e9):.2%} of seed 002's "
        f"{SEED_002_GB} GB; the index alone (over the models) "
        f"{(current - parts_bytes) / 2**20:.1f} MiB"
    )

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.yaml"
        path.write_text(to_yaml(modes, postures, prims))
        t3 = time.perf_counter()
        doc = load_file(path)
        t4 = time.perf_counter()
        loaded, problems = parse_document(doc)
        t5 = time.perf_counter()
        assert loaded is not None and not problems, problems[:3]
        print(
            f"load from YAML ({path.stat().st_size / 1e6:.2f} MB): read {t4 - t3:.3f} s, "
            f"validate + build {t5 - t4:.3f} s"
        )
        assert load_graph(path).sha256 == loaded.sha256

    pairs = [(rng.choice(names), rng.choice(names)) for _ in range(args.queries)]
    adj: dict[str, list[tuple[str, float]]] = {}
    for q in prims:
        if q.kind == "transition":
            adj.setdefault(q.from_posture, []).append((q.to_posture, q.energy_j))
    t6 = time.perf_counter()
    ours = [graph.shortest_path(a, b).energy_j for a, b in pairs]
    t7 = time.perf_counter()
    base = [plain_dijkstra(adj, a, b) for a, b in pairs]
    t8 = time.perf_counter()
    worst = max(abs(x - y) for x, y in zip(ours, base, strict=True))
    assert worst < 1e-6, worst  # same optimum: the comparison is like for like
    per_ours = (t7 - t6) / len(pairs) * 1e3
    per_base = (t8 - t7) / len(pairs) * 1e3
    print(
        f"path query ({len(pairs)} random pairs, by energy): {per_ours:.3f} ms each; "
        f"plain-dict Dijkstra {per_base:.3f} ms; ratio {per_ours / per_base:.2f}x"
    )
    # Worst case for the name tie-break: every transition 1 J, so equal-cost paths abound.
    flat = [q.model_copy(update={"energy_j": 1.0}) if q.kind == "transition" else q for q in prims]
    tied = build_graph("bench-ties", 1, modes, postures, flat)
    flat_adj = {k: [(v, 1.0) for v, _ in edges] for k, edges in adj.items()}
    t6 = time.perf_counter()
    ours = [tied.shortest_path(a, b).energy_j for a, b in pairs]
    t7 = time.perf_counter()
    base = [plain_dijkstra(flat_adj, a, b) for a, b in pairs]
    t8 = time.perf_counter()
    assert ours == base
    print(
        f"same, every transition 1 J (ties everywhere): "
        f"{(t7 - t6) / len(pairs) * 1e3:.3f} ms each; ratio {(t7 - t6) / (t8 - t7):.2f}x"
    )
    t9 = time.perf_counter()
    matrix = graph.transition_matrix()
    t10 = time.perf_counter()
    print(
        f"transition_matrix over {len(graph.modes)} modes ({len(matrix):,} paths): {t10 - t9:.3f} s"
    )


if __name__ == "__main__":
    main()
