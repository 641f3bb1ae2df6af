"""Benchmark: validate a 10,000-command sequence, file to verdict.

Reports the median time of ``check_file`` (YAML door, dictionary types, pin, hazards,
posture walk, budgets, Plan) against two baselines run in the same process on the same
file: ``yaml.safe_load`` (pure-Python loader, what a naive checker would call) and
``yaml.load(..., CSafeLoader)`` (libyaml, which the door's parser also uses). Also the
split between the door and the checks. Run: ``python benchmarks/bench_validate.py``.
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

import yaml

from rstar_exec.dictionary import load_dictionary
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sequence import check_document, check_file
from rstar_exec.yamlio import load_file

N_COMMANDS = 10_000
REPEATS = 7

PATTERN = [
    "  - cmd: GOTO_POSTURE\n    args: {posture: DRIVE_STANCE}\n",
    "  - cmd: SET_ARTICULATION\n    args: {enabled: true}\n",
    "  - cmd: SET_CONTROLLER_GAINS\n    args: {mode: INCHWORM, kp: 800.0, kd: 40.0}\n",
    "  - cmd: TRAVERSE\n    args: {distance_m: 0.2, mode: INCHWORM}\n",
    "  - cmd: RSTAR_SET_PARAMS\n    args: {alpha: 0.1, lambda: 5.0}\n",
    "  - cmd: WAIT\n    args: {duration_s: 1.0}\n",
    "  - cmd: DOWNLINK\n    args: {product: SUMMARY, priority: 3, label: bench}\n",
    "  - cmd: SET_DISTANCE_GOAL\n    args: {mode: DRIVE, distance_m: 0.1}\n",
]


def write_sequence(path: Path, n: int) -> None:
    """Write an n-command sequence cycling through the pattern above."""
    body = "".join(PATTERN[i % len(PATTERN)] for i in range(n))
    path.write_text(
        "sequence: bench\nsol: 1\ndictionary: {name: robosimian, version: 1}\n"
        "budgets: {energy_j: 1.0e+9, duration_s: 1.0e+9}\ncommands:\n" + body
    )


def interleaved(fns: dict[str, object], repeats: int = REPEATS) -> dict[str, float]:
    """Median wall time of each function, runs interleaved so machine noise hits all alike."""
    for fn in fns.values():
        fn()  # warm-up
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            start = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - start)
    return {name: statistics.median(ts) for name, ts in times.items()}


def main() -> int:
    dictionary, graph = load_dictionary(), load_graph()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.yaml"
        write_sequence(path, N_COMMANDS)
        size = path.stat().st_size
        result = check_file(path, dictionary, graph)
        assert result.ok and result.plan is not None, result.diagnostics[:3]
        assert len(result.plan.commands) == N_COMMANDS

        def py_load() -> object:
            return yaml.safe_load(path.read_text())

        def c_load() -> object:
            return yaml.load(path.read_text(), Loader=yaml.CSafeLoader)  # noqa: S506

        doc = load_file(path)
        t = interleaved(
            {
                "full": lambda: check_file(path, dictionary, graph),
                "door": lambda: load_file(path),
                "checks": lambda: check_document(doc, dictionary, graph),
                "py": py_load,
                "c": c_load,
            }
        )
        t_full, t_door, t_checks, t_py, t_c = (t[k] for k in ("full", "door", "checks", "py", "c"))
    print(f"validate {N_COMMANDS:,} commands ({size / 1024:.0f} KiB), median of {REPEATS}:")
    print(f"  rstar check_file (file -> verdict + Plan) {t_full * 1e3:8.1f} ms")
    print(f"    of which the YAML door (load_file)      {t_door * 1e3:8.1f} ms")
    print(f"    of which the checks (check_document)    {t_checks * 1e3:8.1f} ms")
    print(f"  baseline yaml.safe_load (pure Python)     {t_py * 1e3:8.1f} ms")
    print(f"  baseline yaml.load(CSafeLoader)           {t_c * 1e3:8.1f} ms")
    print(f"  ratio check_file / yaml.safe_load         {t_full / t_py:8.2f}")
    print(f"  ratio check_file / CSafeLoader            {t_full / t_c:8.2f}")
    print(f"  per command                               {t_full / N_COMMANDS * 1e6:8.1f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main())
