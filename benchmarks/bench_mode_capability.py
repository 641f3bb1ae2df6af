"""What each mode can do: sweep obstacle sizes per mode on the PyBullet plant.

For each mode (DRIVE, INCHWORM, SCULL, WALK) and each axis of the capability table
(``rstar_exec/sim/capability.py``: step up and down, ramp, side slope, log, ditch, rubble,
a box under one track) it builds a small scenario with that one obstacle 1.1 m ahead
(written to a temporary directory), places the robot in the mode's stance and runs the
mode's unit primitive until the body is *over* the obstacle, *stuck* or *faulted*
(``rstar_exec/executive/traverse.py``: the executive's own fault rules and the one spatial
rule of ``TraverseRule``); every size is run (a failure is cheap: it ends early). It also
runs each mode over every shipped ``train-*`` and ``test-*`` scenario (over = past the
last obstacle).

Cells are cached in ``benchmarks/data/mode_capability.json`` with a fingerprint of the
plant's code and the graph: a rerun only runs missing or stale cells, so after a change of
the gaits the same command measures everything again. ``--max-seconds`` stops starting new
cells after that long (exit 10: cells remain), so each piece can run under the shared lock:

    until flock /tmp/rstar-cpu.lock python benchmarks/bench_mode_capability.py \
        --max-seconds 240; do sleep 30; done
    python benchmarks/bench_mode_capability.py --write-table --write-docs

``--write-table`` writes ``rstar_exec/sim/data/capability.yaml`` (checked by its loader
before it replaces the old file); ``--write-docs`` writes the tables into docs/terrain.md
between its capability markers. Both need every cell measured.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import sys
import tempfile
import time
from pathlib import Path

import yaml

from rstar_exec.atomicfile import write_atomic
from rstar_exec.executive.faults import MOTION_LIMITS, PhysicsLimits
from rstar_exec.executive.traverse import traverse
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.capability import (
    AXES,
    AXIS_UNITS,
    CAPABILITY_YAML,
    TRAVERSE_RULE,
    footprint,
    load_capability,
    obstacles,
)
from rstar_exec.sim.plants import make_plant
from rstar_exec.sim.scenario import MODES, SCENARIO_DIR, load_scenario, shipped_scenarios

ROOT = Path(__file__).resolve().parents[1]
CACHE = ROOT / "benchmarks" / "data" / "mode_capability.json"
DOCS = ROOT / "docs" / "terrain.md"
BEGIN, END = "<!-- capability-table:begin -->", "<!-- capability-table:end -->"
AT_M = 1.1  # the near edge: clear of the longest stance (inch-worm front wheels reach 0.955 m)
SIZES: dict[str, tuple[float, ...]] = {
    "step-up": (0.08, 0.144, 0.2, 0.3, 0.4),
    "step-down": (0.1, 0.2, 0.4, 0.6),
    "ramp": (10.0, 20.0, 30.0),
    "side-slope": (10.0, 20.0, 30.0),
    "log": (0.1, 0.18, 0.25),
    "ditch": (0.2, 0.4),
    "rubble": (3.0, 6.0),
    "track-box": (0.144, 0.25),
}
UNIT_M = {"DRIVE": 0.1, "INCHWORM": 0.2, "SCULL": 0.2, "WALK": 0.1}  # checked in main
FINGERPRINTED = (
    "rstar_exec/sim/pybullet",
    "rstar_exec/feasibility_graph/data/robosimian.yaml",
)


def fingerprint() -> str:
    """Return a digest of the code and figures a cell's result depends on."""
    h = hashlib.sha256()
    for rel in FINGERPRINTED:
        p = ROOT / rel
        for f in sorted(p.glob("*.py")) if p.is_dir() else [p]:
            h.update(f.read_bytes())
    # the rules the cells were judged by: the spatial rule and the executive's limits
    # (not the step budget: it only cuts a deterministic run short, so a cell that did not
    # run out of steps stands under any budget; one that did is rerun: _stands)
    rule = dataclasses.replace(TRAVERSE_RULE, budget_factor=1.6)
    h.update(repr((rule, AT_M, PhysicsLimits(), MOTION_LIMITS)).encode())
    return h.hexdigest()[:16]


def feature(axis: str, size: float) -> dict:
    """Return the one terrain feature of a sweep cell."""
    at = AT_M
    return {
        "step-up": {"kind": "step", "at_m": at, "height_m": size},
        "step-down": {"kind": "step", "at_m": at, "height_m": -size},
        "ramp": {"kind": "ramp", "at_m": at, "length_m": 1.2, "angle_deg": size},
        "side-slope": {
            "kind": "side-slope",
            "at_m": at,
            "length_m": 2.2,
            "angle_deg": size,
            # blended in over 0.6 m: a wheel climbs the blend at about the slope's angle
            "transition_m": 0.6,
        },
        "log": {"kind": "log", "at_m": at + size / 2, "diameter_m": size},
        "ditch": {"kind": "ditch", "at_m": at, "width_m": size, "depth_m": 0.2},
        "rubble": {
            "kind": "rubble",
            "at_m": at,
            "length_m": 1.5,
            "density_per_m2": size,
            "size_min_m": 0.05,
            "size_max_m": 0.25,
            "seed": 11,
        },
        "track-box": {
            "kind": "box",
            "at_m": at,
            "y_m": 0.6,
            "length_m": 1.2,
            "width_m": 0.8,
            "height_m": size,
        },
    }[axis]


def far_edge(sc) -> float:
    """Return the far edge of a scenario's last obstacle (its terrain features)."""
    obs = obstacles(sc.terrain)
    return max((o.far_m for o in obs), default=AT_M)


def cell_scenario(axis: str, size: float, folder: Path, graph) -> Path:
    """Write a one-obstacle scenario into ``folder`` and return its path."""
    base = yaml.safe_load((SCENARIO_DIR / "train-pallet.yaml").read_text(encoding="utf-8"))
    feat = feature(axis, size)
    tmp = folder / "probe.yaml"
    base["terrain"] = {"x_max_m": 6.0, "features": [feat]}
    tmp.write_text(yaml.safe_dump(base), encoding="utf-8")
    far = far_edge(load_scenario(tmp))
    rear = max(footprint(graph, m).rear_m for m in MODES)
    x_max = round(far + rear + 2.0, 1)
    base.update(
        scenario=f"cap-{axis}-{size:g}".replace(".", "p"),
        description=f"capability sweep: {axis} {size:g}",
        length_m=x_max - 0.5,
    )
    base["terrain"] = {"x_max_m": x_max, "features": [feat]}
    path = folder / f"{axis}-{size:g}.yaml"
    path.write_text(yaml.safe_dump(base, sort_keys=False), encoding="utf-8")
    return path


def run_cell(graph, mode: str, scenario_path) -> dict:
    """Run one mode over one scenario's obstacles; return the cell's record."""
    sc = load_scenario(scenario_path)
    prim = graph.mobility_primitive(mode)
    goal = TRAVERSE_RULE.goal_m(far_edge(sc), footprint(graph, mode))
    t0 = time.perf_counter()
    plant = make_plant("pybullet", sc, graph, 0, posture=prim.from_posture)
    res = traverse(plant, prim, goal)
    wall = time.perf_counter() - t0
    return {
        "outcome": res.outcome,
        "code": res.code,
        "reached_m": round(res.reached_m, 3),
        "goal_m": round(goal, 3),
        "energy_j": round(res.energy_j, 1),
        "time_s": round(res.time_s, 1),
        "steps": res.steps,
        "wall_s": round(wall, 1),
    }


def shipped_obstacle_scenarios() -> list[str]:
    """Return the shipped training and test scenarios."""
    return [n for n in shipped_scenarios() if n.startswith(("train-", "test-"))]


def plan() -> list[tuple[str, str, float | str]]:
    """Return every cell (mode, axis or 'shipped', size or scenario), fastest modes first."""
    cells: list[tuple[str, str, float | str]] = []
    # smallest sizes of every axis first, so a sweep cut short still covers each axis
    depth = max(len(v) for v in SIZES.values())
    sweep = {
        m: [(m, a, SIZES[a][i]) for i in range(depth) for a in AXES if i < len(SIZES[a])]
        for m in MODES
    }
    shipped = {m: [(m, "shipped", n) for n in shipped_obstacle_scenarios()] for m in MODES}
    # the slow limb modes' table cells before their long shipped traverses
    for part in (
        *[sweep[m] + shipped[m] for m in ("DRIVE", "INCHWORM")],
        sweep["SCULL"],
        sweep["WALK"],
        shipped["SCULL"],
        shipped["WALK"],
    ):
        cells += part
    return cells


def key(mode: str, axis: str, size: float | str) -> str:
    return f"{mode}|{axis}|{size:g}" if isinstance(size, float) else f"{mode}|{axis}|{size}"


def load_cache(fp: str) -> dict:
    """Return the cached cells measured with fingerprint ``fp``."""
    if not CACHE.exists():
        return {}
    data = json.loads(CACHE.read_text(encoding="utf-8"))
    cells = data.get("cells", {})
    return {
        k: v
        for k, v in cells.items()
        if v.get("fingerprint") == fp and _same_obstacle(k, v) and _stands(k, v)
    }


def _stands(k: str, rec: dict) -> bool:
    """Whether a cell holds under today's step budget (it did not run out of a smaller one)."""
    factor = rec.get("budget_factor", 1.6)
    if factor >= TRAVERSE_RULE.budget_factor or rec["code"] != "stuck":
        return True
    unit = UNIT_M[k.split("|")[0]]
    old = dataclasses.replace(TRAVERSE_RULE, budget_factor=factor)
    return rec["steps"] < old.budget(rec["goal_m"], unit)


def _same_obstacle(k: str, rec: dict) -> bool:
    """Whether a cached cell was measured on the obstacle the sweep builds today."""
    _, axis, size = k.split("|")
    return axis == "shipped" or rec.get("feature") == feature(axis, float(size))


def save_cache(cells: dict) -> None:
    write_atomic(CACHE, json.dumps({"cells": cells}, indent=1, sort_keys=True) + "\n")


def measure(graph, fp: str, max_seconds: float) -> bool:
    """Run missing cells until done or ``max_seconds`` passed; return True when complete."""
    cache = load_cache(fp)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for mode, axis, size in plan():
            k = key(mode, axis, size)
            if k in cache:
                continue
            if time.perf_counter() - t0 > max_seconds:
                return False
            path = (
                cell_scenario(axis, float(size), Path(tmp), graph)
                if axis != "shipped"
                else str(size)
            )
            rec = run_cell(graph, mode, path)
            rec["fingerprint"] = fp
            rec["budget_factor"] = TRAVERSE_RULE.budget_factor
            rec["feature"] = None if axis == "shipped" else feature(axis, float(size))
            cache[k] = rec
            save_cache(cache)
            print(
                f"{k:32} {rec['outcome']:8} {rec['code'] or '':18} "
                f"{rec['reached_m']:6.2f}/{rec['goal_m']:.2f} m  {rec['energy_j']:8.0f} J "
                f"{rec['time_s']:6.0f} s  ({rec['wall_s']:.0f} s wall)",
                flush=True,
            )
    return True


# -- the table and the docs ----------------------------------------------------------------


def axis_cells(cache: dict, mode: str, axis: str) -> list[tuple[float, str]]:
    """Return (size, outcome) of one mode along one axis: ``over`` or the fault code."""
    out = []
    for s in SIZES[axis]:
        rec = cache.get(key(mode, axis, s))
        if rec is not None:  # None: not run yet (a --partial write)
            out.append((s, "over" if rec["outcome"] == "over" else rec["code"]))
    return out


def complete(cache: dict) -> list[str]:
    """Return the cells still to run."""
    todo = []
    for mode, axis, size in plan():
        if key(mode, axis, size) not in cache:
            todo.append(key(mode, axis, size))
    return todo


def table_text(cache: dict, when: str) -> str:
    """Return the capability YAML (the surrogate's table) from the cells."""
    lines = [
        "# The per-mode capability table the surrogate reads (rstar_exec/sim/capability.py):",
        "# per mode and axis, the outcome measured on the PyBullet plant at each swept size",
        "# (over, stuck or the fault kind). Units: AXIS_UNITS in capability.py.",
        f"# calibrated: written by benchmarks/bench_mode_capability.py --write-table on {when}",
        f"source: benchmarks/bench_mode_capability.py, {when}",
    ]
    for mode in MODES:
        lines.append(f"{mode}:")
        for axis in AXES:
            cells = ", ".join(
                f"{{size: {float(s)!r}, outcome: {o}}}" for s, o in axis_cells(cache, mode, axis)
            )
            lines.append(f"  {axis}: {{cells: [{cells}]}}")
    return "\n".join(lines) + "\n"


def _cellword(rec: dict | None, unit_m: float) -> str:
    """One cell of the docs tables; a stuck that ran out of steps is marked slow."""
    if rec is None:
        return "(not run)"
    if rec["outcome"] == "over":
        return f"over, {rec['energy_j']:.0f} J, {rec['time_s']:.0f} s"
    slow = rec["code"] == "stuck" and rec["steps"] >= TRAVERSE_RULE.budget(rec["goal_m"], unit_m)
    return f"**{rec['code']}** at {rec['reached_m']:.2f} m" + (" (out of steps)" if slow else "")


def docs_text(cache: dict, when: str, graph) -> str:
    """Return the markdown tables written into docs/terrain.md."""
    unit = {m: graph.mobility_primitive(m).distance_m for m in MODES}
    out = [
        f"*Measured* with `benchmarks/bench_mode_capability.py` ({when}, today's gaits).",
        "",
        "| obstacle | " + " | ".join(MODES) + " |",
        "|---|" + "---|" * len(MODES),
    ]
    for axis in AXES:
        row = [f"{axis} ({AXIS_UNITS[axis]})"]
        for mode in MODES:
            cells = axis_cells(cache, mode, axis)
            over = [sz for sz, o in cells if o == "over"]
            fails = [f"{sz:g} {o}" for sz, o in cells if o != "over"]
            if not cells:
                row.append("(not run)")
                continue
            row.append(
                ("over to " + f"{max(over):g}" if over else "none over")
                + ("; " + ", ".join(fails) if fails else "")
            )
        out.append("| " + " | ".join(row) + " |")
    out += ["", "Every cell (energy and time of the whole run, from the stance to over):", ""]
    out += ["| obstacle | size | " + " | ".join(MODES) + " |", "|---|---|" + "---|" * len(MODES)]
    for axis in AXES:
        for s in SIZES[axis]:
            cells = [_cellword(cache.get(key(m, axis, s)), unit[m]) for m in MODES]
            out.append(f"| {axis} | {s:g} | " + " | ".join(cells) + " |")
    out += [
        "",
        "The shipped obstacles (over = past the last one); after the slash, what the surrogate",
        "does with the table above (= where the two plants agree on over / stuck / faulted):",
        "",
    ]
    out += ["| scenario | " + " | ".join(MODES) + " |", "|---|" + "---|" * len(MODES)]
    table = load_capability()
    agree = total = 0
    for name in shipped_obstacle_scenarios():
        cells = []
        for m in MODES:
            rec = cache.get(key(m, "shipped", name))
            sur = surrogate_outcome(graph, m, name, table)
            if rec is None:
                cells.append(f"(not run) / {sur[1] or sur[0]}")
                continue
            same = rec["outcome"] == sur[0]
            agree, total = agree + same, total + 1
            cells.append(f"{_cellword(rec, unit[m])} / {'=' if same else sur[1] or sur[0]}")
        out.append(f"| `{name}` | " + " | ".join(cells) + " |")
    out += ["", f"The plants agree on {agree} of the {total} shipped cells measured."]
    return "\n".join(out) + "\n"


def surrogate_outcome(graph, mode: str, name: str, table) -> tuple[str, str | None]:
    """Return (outcome, code) of the surrogate over a shipped scenario, by the same rule."""
    sc = load_scenario(name)
    prim = graph.mobility_primitive(mode)
    goal = TRAVERSE_RULE.goal_m(far_edge(sc), footprint(graph, mode))
    plant = make_plant("surrogate", sc, graph, 0, posture=prim.from_posture, capability=table)
    res = traverse(plant, prim, goal)
    return res.outcome, res.code


def write_docs(text: str) -> None:
    """Replace the text between the capability markers of docs/terrain.md."""
    doc = DOCS.read_text(encoding="utf-8")
    if BEGIN not in doc or END not in doc:
        raise SystemExit(f"{DOCS}: no {BEGIN} ... {END} markers")
    head, rest = doc.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    write_atomic(DOCS, head + BEGIN + "\n" + text + END + tail)


def write_table(text: str) -> None:
    """Check the table with its loader, then replace the shipped file atomically."""
    with tempfile.TemporaryDirectory() as tmp:
        probe = Path(tmp) / "capability.yaml"
        probe.write_text(text, encoding="utf-8")
        load_capability(probe)  # a table the loader refuses changes nothing
    write_atomic(CAPABILITY_YAML, text)


def main(argv: list[str] | None = None) -> int:
    """Measure missing cells, print, and write the table/docs when asked; return the exit code."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--max-seconds",
        type=float,
        default=float("inf"),
        help="start no new cell after this long (exit 10 while cells remain)",
    )
    ap.add_argument("--write-table", action="store_true", help="write the surrogate's table")
    ap.add_argument("--write-docs", action="store_true", help="write the docs/terrain.md tables")
    ap.add_argument(
        "--partial",
        action="store_true",
        help="write from the cells measured so far (a cell not run is left out)",
    )
    ap.add_argument(
        "--when",
        default=time.strftime("%Y-%m-%d", time.gmtime()),
        help="the date written with the figures",
    )
    args = ap.parse_args(argv)
    graph = load_graph()
    if UNIT_M != {m: graph.mobility_primitive(m).distance_m for m in MODES}:
        raise SystemExit("UNIT_M no longer the graph's unit distances: update it")
    fp = fingerprint()
    measure(graph, fp, args.max_seconds)
    cache = load_cache(fp)
    left = complete(cache)
    if left and not args.partial:
        print(f"{len(left)} cells remain; run again", file=sys.stderr)
        return 10
    if args.write_table:
        write_table(table_text(cache, args.when))
    text = docs_text(cache, args.when, graph)
    print(text)
    if args.write_docs:
        write_docs(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
