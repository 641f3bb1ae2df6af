"""Calibrate the feasibility graph and the surrogate's rope pulls on the PyBullet robot.

Measures, on the PyBullet plant (the shipped ``flat`` scenario, the plant's default dt):

- each mode's firm-ground J/m and duration per unit step: the mean of unit steps 2-5 from
  its stance (the first step leaves the start settle behind; README, pybullet section);
- each transition primitive's energy and duration, executed once from its from-posture;
- under a rope pull of the ``slip-rope`` scenario's force, acting for the whole of unit
  steps 2-3: each mode's progress as a fraction of its firm-ground progress per step, and
  its energy per step as a multiple of its firm-ground energy per step (the surrogate's
  pull ``progress`` and ``energy_factor``).

It prints them. With ``--write`` it writes the numbers (only the numbers, plus a comment
naming this script and the date) into the graph YAML (mobility ``lower_bound_j_per_m``,
``energy_j`` = C-bar x unit distance, ``duration_s``; transition ``energy_j`` and
``duration_s``; a duration only where the measured one can be the graph's: see
:func:`_duration_written`) and into the pull slips of ``slip-rope`` / ``slip-rope-noisy``. Each file
is validated by its own loader before it atomically replaces the old one: a figure the
loader would refuse changes nothing.

Usage: python benchmarks/calibrate_pybullet.py [--write] [--date WHEN]
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import re
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.plants import make_plant
from rstar_exec.sim.scenario import MODES, SCENARIO_DIR, PullSlip, load_scenario

ROOT = Path(__file__).resolve().parents[1]
GRAPH_YAML = ROOT / "rstar_exec" / "feasibility_graph" / "data" / "robosimian.yaml"
PULL_SCENARIOS = ("slip-rope", "slip-rope-noisy")
FIRM_STEPS = (2, 5)  # mean of unit steps 2..5 (1-based), as the README's table
PULLED_STEPS = 2  # steps 2..3 under the pull
MARK = "# calibrated:"
DURATION_TOLERANCE_S = 0.01  # a few physics steps of rounding


@dataclass(frozen=True)
class ModeFigures:
    """Firm-ground and pulled figures of one mode's unit step."""

    j_per_m: float
    distance_m: float  # mean true distance per step, firm ground
    duration_s: float
    energy_j: float  # mean energy per step, firm ground
    pull_progress: float  # pulled distance per step / firm distance per step
    pull_energy: float  # pulled energy per step / firm energy per step


def _steps(plant, prim, n: int) -> list:
    outs = []
    for _ in range(n):
        out = plant.execute(prim)
        if out.fault is not None:
            raise SystemExit(f"{prim.name}: fault {out.fault} during calibration")
        outs.append(out)
    return outs


def measure_mode(graph, flat, pulled_sc, mode: str) -> ModeFigures:
    """Measure one mode on firm ground and under the pull (two plants, one world)."""
    prim = graph.mobility_primitive(mode)
    first, last = FIRM_STEPS
    outs = _steps(make_plant("pybullet", flat, graph, 0, posture=prim.from_posture), prim, last)[
        first - 1 : last
    ]
    dist = sum(o.telemetry["true_distance_m"] for o in outs)
    energy = sum(o.energy_j for o in outs)
    dur = sum(o.duration_s for o in outs) / len(outs)
    # The pull arms when the body first passes half a unit, i.e. at the start of step 2,
    # and lasts exactly PULLED_STEPS step durations.
    pull = pulled_sc.slips[0]
    slip = pull.model_copy(
        update={"at_m": 0.5 * prim.distance_m, "duration_s": PULLED_STEPS * prim.duration_s}
    )
    sc = pulled_sc.model_copy(update={"slips": (slip,), "scenario": "calibrate-pull"})
    plant = make_plant("pybullet", sc, graph, 0, posture=prim.from_posture)
    _steps(plant, prim, 1)
    if plant.position_m < 0.5 * prim.distance_m:
        raise SystemExit(
            f"{mode}: first step made {plant.position_m:.3f} m, too little to "
            "arm the pull at half a unit"
        )
    pulled = _steps(plant, prim, PULLED_STEPS)
    n = len(outs)
    p_dist = sum(o.telemetry["true_distance_m"] for o in pulled) / PULLED_STEPS
    p_energy = sum(o.energy_j for o in pulled) / PULLED_STEPS
    return ModeFigures(
        j_per_m=energy / dist,
        distance_m=dist / n,
        duration_s=dur,
        energy_j=energy / n,
        pull_progress=p_dist / (dist / n),
        pull_energy=p_energy / (energy / n),
    )


def measure_transitions(graph, flat) -> dict[str, tuple[float, float]]:
    """Execute each transition once from its from-posture: name -> (energy J, duration s)."""
    out = {}
    for name, prim in graph.primitives.items():
        if prim.kind != "transition":
            continue
        res = _steps(make_plant("pybullet", flat, graph, 0, posture=prim.from_posture), prim, 1)
        out[name] = (res[0].energy_j, res[0].duration_s)
    return out


# -- writing -------------------------------------------------------------------------
def _sig(v: float, digits: int = 3) -> str:
    """Round to ``digits`` significant figures, printed as a plain YAML float."""
    r = float(f"{v:.{digits}g}")
    return repr(r) if abs(r) < 1e6 else f"{r:.1f}"


def _set_in_block(text: str, name: str, key: str, value: str) -> str:
    """Replace ``key: ...`` inside the primitive block that starts with ``- name: NAME``."""
    pat = re.compile(
        rf"(  - name: {re.escape(name)}\n(?:    (?!name:).*\n)*?    {key}: )"
        r"[^\n#]*"
    )
    new, n = pat.subn(lambda m: m.group(1) + value, text, count=1)
    if n != 1:
        raise SystemExit(f"graph YAML: no '{key}' in primitive {name}")
    return new


def _stamp(text: str, note: str) -> str:
    """Put (or replace) the one ``# calibrated:`` comment line after the header comments."""
    line = f"{MARK} {note}\n"
    if MARK in text:
        return re.sub(rf"^{re.escape(MARK)}.*\n", line, text, count=1, flags=re.M)
    head = re.match(r"(?:#.*\n)*", text)
    end = head.end() if head else 0
    return text[:end] + line + text[end:]


def graph_text(
    text: str,
    modes: dict[str, ModeFigures],
    transitions: dict[str, tuple[float, float]],
    graph,
    note: str,
) -> str:
    """Return the graph YAML with the measured figures written in."""
    for mode, f in modes.items():
        prim = graph.mobility_primitive(mode)
        cbar = float(_sig(f.j_per_m))
        text = _set_in_block(text, prim.name, "lower_bound_j_per_m", _sig(cbar))
        # energy_j = C-bar x the unit distance (the graph's rule: C-bar <= energy/distance)
        text = _set_in_block(text, prim.name, "energy_j", _sig(cbar * prim.distance_m, 4))
        if _duration_written(prim, f.duration_s):
            text = _set_in_block(text, prim.name, "duration_s", _sig(f.duration_s, 4))
    for name, (energy, duration) in transitions.items():
        text = _set_in_block(text, name, "energy_j", _sig(energy))
        if _duration_written(graph.primitives[name], duration):
            text = _set_in_block(text, name, "duration_s", _sig(duration, 4))
    return _stamp(text, note)


def _duration_written(prim, measured_s: float) -> bool:
    """Whether a measured duration is a figure the graph can hold (a fixed point).

    The plant runs each gait for the graph's duration_s; some gaits append a settle phase
    after it (README, pybullet section), so their measured duration is the graph's plus
    the settle, whatever the graph says: writing it would lengthen the gait on every run.
    Those keep the graph's (commanded) duration and are reported instead.
    """
    return abs(measured_s - prim.duration_s) <= DURATION_TOLERANCE_S


def _flow(values: dict[str, float]) -> str:
    return "{" + ", ".join(f"{m}: {_sig(values[m])}" for m in MODES) + "}"


def scenario_text(text: str, modes: dict[str, ModeFigures], note: str) -> str:
    """Return a pull scenario with every pull's progress and energy_factor written in."""
    progress = _flow({m: f.pull_progress for m, f in modes.items()})
    energy = _flow({m: f.pull_energy for m, f in modes.items()})
    text = re.sub(r"^(    progress: ).*$", lambda m: m.group(1) + progress, text, flags=re.M)
    if "energy_factor:" in text:
        text = re.sub(r"^(    energy_factor: ).*$", lambda m: m.group(1) + energy, text, flags=re.M)
    else:
        text = re.sub(
            r"^(    progress: .*\n)",
            lambda m: m.group(1) + f"    energy_factor: {energy}\n",
            text,
            flags=re.M,
        )
    return _stamp(text, note)


def _replace_checked(path: Path, text: str, check) -> None:
    """Write ``text`` beside ``path``, check it with ``check(tmp)``, then rename over it."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}-", suffix=".yaml")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        check(Path(tmp))
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def main(argv: list[str] | None = None) -> int:
    """Measure, print, and with ``--write`` write the figures; return the exit code."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="write the figures into the files")
    ap.add_argument(
        "--date",
        default=dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        help="when, for the comment written with the figures (default: now)",
    )
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    graph = load_graph()
    flat = load_scenario("flat")
    rope = load_scenario("slip-rope")
    if not rope.slips or not isinstance(rope.slips[0], PullSlip):
        raise SystemExit("slip-rope has no rope pull to calibrate with")
    modes = {m: measure_mode(graph, flat, rope, m) for m in MODES}
    transitions = measure_transitions(graph, flat)
    wall = time.perf_counter() - t0
    force = rope.slips[0].force_n
    print(
        f"PyBullet, flat, steps {FIRM_STEPS[0]}-{FIRM_STEPS[1]}; pull {force:.0f} N over "
        f"{PULLED_STEPS} steps ({wall:.1f} s wall)"
    )
    print(
        f"{'mode':9} {'J/m':>9} {'m/step':>7} {'s/step':>7} {'J/step':>8} "
        f"{'pull prog':>9} {'pull E x':>8} {'pulled C as R* sees it':>22}"
    )
    for m, f in modes.items():
        xi = max(f.pull_progress * f.distance_m, 0.005)
        print(
            f"{m:9} {f.j_per_m:9.1f} {f.distance_m:7.4f} {f.duration_s:7.3f} "
            f"{f.energy_j:8.1f} {f.pull_progress:9.3f} {f.pull_energy:8.2f} "
            f"{f.pull_energy * f.energy_j / xi:22.0f}"
        )
    print(f"{'transition':20} {'J':>8} {'s':>6}")
    for name, (e, d) in transitions.items():
        print(f"{name:20} {e:8.1f} {d:6.3f}")
    longer = [
        (p.name, d, p.duration_s)
        for p, d in [(graph.mobility_primitive(m), f.duration_s) for m, f in modes.items()]
        + [(graph.primitives[n], d) for n, (_, d) in transitions.items()]
        if not _duration_written(p, d)
    ]
    if longer:
        print(
            "durations kept as commanded (the gait runs longer than the graph's "
            "duration_s, so no graph figure can match): "
            + ", ".join(f"{n} {d:.3f} s vs {g:.3f} s" for n, d, g in longer)
        )
    if not args.write:
        return 0
    note = (
        f"figures measured on the PyBullet plant by benchmarks/calibrate_pybullet.py "
        f"on {args.date} (flat, dt {make_dt()} s)"
    )
    _replace_checked(
        GRAPH_YAML,
        graph_text(GRAPH_YAML.read_text(encoding="utf-8"), modes, transitions, graph, note),
        load_graph,
    )
    pull_note = (
        f"pull progress/energy_factor measured on the PyBullet plant by "
        f"benchmarks/calibrate_pybullet.py on {args.date} ({force:.0f} N)"
    )
    for name in PULL_SCENARIOS:
        path = SCENARIO_DIR / f"{name}.yaml"
        _replace_checked(
            path, scenario_text(path.read_text(encoding="utf-8"), modes, pull_note), load_scenario
        )
    print(
        f"wrote {GRAPH_YAML.relative_to(ROOT)} and "
        + ", ".join(f"{n}.yaml" for n in PULL_SCENARIOS),
        file=sys.stderr,
    )
    return 0


def make_dt() -> float:
    """Return the PyBullet plant's default time step (its signature's default)."""
    import inspect

    from rstar_exec.sim.pybullet.plant import PybulletPlant

    return inspect.signature(PybulletPlant).parameters["dt"].default


if __name__ == "__main__":
    raise SystemExit(main())
