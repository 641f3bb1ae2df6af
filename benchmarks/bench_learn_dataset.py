"""Size and load time of a collected learning dataset (docs/learning.md, the dataset).

    python benchmarks/bench_learn_dataset.py [DATASET]   (default: the shipped small one)

Prints the episode count, rows, bytes on disk (total and per row), and the time of
``load_dataset`` (the FQI samples) and of ``raw_dems`` (the DEMs of seed 001's forests),
the best of 5 reads, against the time of reading the same files' bytes in the same run.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from rstar_exec.learn.dataset import episode_files, load_dataset, raw_dems

DEFAULT = Path(__file__).resolve().parents[1] / "rstar_exec/learn/data/dataset-small"


def best(fn, n: int = 5) -> float:
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return min(out)


def main() -> None:
    d = Path(sys.argv[1]) if len(sys.argv) > 1 else DEFAULT
    files = episode_files(d)
    size = sum(p.stat().st_size for p in files)
    ts = load_dataset(d)
    raw = best(lambda: [p.read_bytes() for p in files])
    t_load = best(lambda: load_dataset(d))
    t_dems = best(lambda: raw_dems(d))
    kinds = {k: int((ts.kind == k).sum()) for k in sorted(set(ts.kind.tolist()))}
    print(f"dataset {d.name}: {len(files)} episodes, {len(ts)} rows {kinds}")
    print(f"on disk: {size / 1e6:.2f} MB ({size / max(len(ts), 1) / 1e3:.1f} kB per row)")
    print(f"load_dataset: {t_load * 1e3:.1f} ms ({t_load / raw:.0f}x reading the bytes)")
    print(f"raw_dems:     {t_dems * 1e3:.1f} ms ({t_dems / raw:.0f}x reading the bytes)")


if __name__ == "__main__":
    main()
