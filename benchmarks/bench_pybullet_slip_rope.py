"""Seed 002's slip-recovery experiment (Fig. 7) on the PyBullet robot, end to end.

Runs ``rstar uplink benchmarks/data/pybullet-slip-rope.yaml --plant pybullet --scenario
slip-rope`` as a real subprocess, then reads its telemetry and events and prints the mode
switches (where R* left driving and where it came back), the energy and distance, the
real-time factor, and writes the energy-vs-distance plot next to each mode's slope (the
lower bounds the sol uplinked, measured on firm ground) to
``benchmarks/bench_pybullet_slip_rope.png``.

    python benchmarks/bench_pybullet_slip_rope.py [--seed N]
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from rstar_exec.executive.energyplot import MODE_COLOURS

HERE = Path(__file__).resolve().parent
SEQUENCE = HERE / "data" / "pybullet-slip-rope.yaml"
FIGURE = HERE / "bench_pybullet_slip_rope.png"
COLOURS = MODE_COLOURS  # the one palette


def _slopes() -> dict[str, float]:
    """Return the J/m the sol uplinks per mode (RSTAR_SET_LOWER_BOUND commands)."""
    from rstar_exec.yamlio import load_file

    doc = load_file(SEQUENCE)
    return {
        c["args"]["mode"]: float(c["args"]["value_j_per_m"])
        for c in doc.data["commands"]
        if c["cmd"] == "RSTAR_SET_LOWER_BOUND"
    }


def main() -> int:
    """Run the sol, print its figures and write the plot; return the uplink's exit code."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    out = Path(tempfile.mkdtemp(prefix="bench-slip-rope-"))
    rstar = Path(sys.executable).with_name("rstar")
    t0 = time.perf_counter()
    proc = subprocess.run(
        [
            str(rstar),
            "uplink",
            str(SEQUENCE),
            "--plant",
            "pybullet",
            "--scenario",
            "slip-rope",
            "--seed",
            str(args.seed),
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    wall = time.perf_counter() - t0
    print(proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else proc.stderr)
    rows = list(csv.DictReader((out / "telemetry.csv").open()))
    events = [json.loads(line) for line in (out / "events.jsonl").open()]
    for e in events:
        if e["event"] in ("MODE_SWITCH", "RETURN_TO_REFERENCE"):
            print(f"  t {e['time_s']:7.1f} s  {e['event']:20s} {e['message']}")
    sim_s = float(rows[-1]["time_s"]) if rows else 0.0
    print(
        f"  sol time {sim_s:.1f} s simulated in {wall:.1f} s wall: RTF {sim_s / wall:.1f} "
        f"(whole uplink process, model load included)"
    )
    _plot(rows, _slopes(), events)
    print(f"  plot: {FIGURE}")
    return proc.returncode


def _plot(rows: list[dict[str, str]], slopes: dict[str, float], events: list[dict]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    first = next(i for i, r in enumerate(rows) if r["mode"])
    base = float(rows[first - 1]["energy_j"]) if first else 0.0  # energy before the traverse
    trav = rows[first:]
    fig, ax = plt.subplots(figsize=(8, 5))
    d = [0.0] + [float(r["odometer_m"]) for r in trav]
    e = [0.0] + [float(r["energy_j"]) - base for r in trav]
    for mode, slope in slopes.items():
        ax.plot(
            [0, 3.2],
            [0, slope * 3.2],
            ":",
            color=COLOURS[mode],
            label=f"{mode} on firm ground ({slope:,.0f} J/m)",
        )
    ax.plot(d, e, "-", color="k", lw=1.8, label="measured (mobility + transitions)")
    for i, r in enumerate(trav):
        if r["kind"] == "mobility":
            ax.plot(d[i : i + 2], e[i : i + 2], "-", color=COLOURS[r["mode"]], lw=3)
    for ev in events:
        if ev["event"] == "MODE_SWITCH":
            ax.annotate(
                f"{ev['args']['from_mode']}->{ev['args']['to_mode']}",
                (ev["args"]["odometer_m"], 0),  # the sol odometer, as the x axis
                rotation=90,
                fontsize=7,
                xytext=(0, 4),
                textcoords="offset points",
            )
    ax.set_ylim(0, max(e) * 1.2)
    ax.set_xlim(min(0.0, min(d)), 3.2)
    ax.set_xlabel("odometer: distance since the sol started (m)")
    ax.set_ylabel("energy since the traverse started (J)")
    ax.set_title("slip-rope on PyBullet (seed 002 Fig. 7): thick = mobility steps by mode")
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(FIGURE, dpi=110)


if __name__ == "__main__":
    raise SystemExit(main())
