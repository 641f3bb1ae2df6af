"""The end-of-sol summary (``summary.json``) and the energy-vs-distance plot (seed 002 Fig. 7).

The summary is a pure function of the on-board memory and the plan, so a resumed run
and an uninterrupted one with the same seed produce the same file. The plot reads the
telemetry file back (the last attempt of each command) and draws, dotted, the expected
energy of each mode from the graph's nominal J/m (the dotted lines of Fig. 7).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from rstar_exec.executive.decisions import progress_rate
from rstar_exec.executive.onboard import Onboard


def build_summary(
    *,
    sequence: str,
    sol: int,
    seed: int,
    plant: str,
    scenario: str,
    status: str,
    fault: Mapping[str, Any] | None,
    commands_uplinked: int,
    onboard: Onboard,
    posture: str,
    position_m: float | None,
    dictionary_sha256: str,
) -> dict[str, Any]:
    """Return the summary of one sol as plain JSON values."""
    ob = onboard
    by_mode = {
        m: {"distance_m": a.distance_m, "energy_j": a.energy_j, "steps": a.steps}
        for m, a in sorted(ob.by_mode.items())
    }
    return {
        "sequence": sequence,
        "sol": sol,
        "seed": seed,
        "plant": plant,
        "scenario": scenario,
        "dictionary_sha256": dictionary_sha256,
        "status": status,
        "fault": dict(fault) if fault else None,
        "distance_m": ob.distance_m,
        "energy_j": ob.energy_j,
        "j_per_m": ob.energy_j / ob.distance_m if ob.distance_m > 1e-9 else None,
        "time_s": ob.time_s,
        "unit_steps": ob.steps,
        "mode_switches": ob.mode_switches,
        "switches": list(ob.switches),
        "by_mode": by_mode,
        "commands_uplinked": commands_uplinked,
        "commands_per_m": progress_rate(ob.distance_m, commands_uplinked),
        "commands_executed": ob.executed,
        "commands_failed": ob.failed,
        "final_state": ob.final_state(posture, position_m),
    }


def last_attempt_rows(rows: Sequence[Mapping[str, str]]) -> list[Mapping[str, str]]:
    """Keep, per command, only the rows of its last attempt (a killed attempt is redone)."""
    last: dict[str, str] = {}
    for r in rows:
        key = r["cmd_index"]
        if key not in last or int(r["attempt"]) > int(last[key]):
            last[key] = r["attempt"]
    return [r for r in rows if last[r["cmd_index"]] == r["attempt"]]


def plot_energy(
    telemetry_csv: Path, png: Path, nominal_j_per_m: Mapping[str, float], title: str
) -> None:
    """Draw integrated energy against distance, with each mode's expected slope dotted."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rstar_exec.executive.telemetry import read_telemetry

    rows = last_attempt_rows(read_telemetry(telemetry_csv)) if telemetry_csv.exists() else []
    xs = [0.0] + [float(r["distance_m"]) for r in rows]
    ys = [0.0] + [float(r["energy_j"]) for r in rows]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    span = max(max(xs), 0.1)
    # Anchor the expected slopes where the first unit step starts (after any unstowing),
    # as Fig. 7 draws them from the start of the traverse.
    first = next((k for k, r in enumerate(rows) if r["kind"] == "mobility"), None)
    x0, y0 = (xs[first], ys[first]) if first is not None else (0.0, 0.0)
    for mode, slope in nominal_j_per_m.items():
        ax.plot(
            [x0, span],
            [y0, y0 + slope * (span - x0)],
            linestyle=":",
            linewidth=1.2,
            label=f"expected {mode} ({slope:g} J/m)",
        )
    ax.plot(xs, ys, color="tab:blue", linewidth=2.0, label="measured")
    modes = [r["mode"] for r in rows]
    for k in range(1, len(rows)):
        if modes[k] != modes[k - 1] and rows[k]["kind"] == "mobility":
            ax.annotate(
                modes[k], (xs[k], ys[k]), fontsize=7, textcoords="offset points", xytext=(4, -10)
            )
    top = max(ys) if ys else 1.0
    ax.set_ylim(0.0, max(top * 1.3, 1.0))
    ax.set_xlim(min(min(xs), 0.0), span * 1.02)
    ax.set_xlabel("distance (m)")
    ax.set_ylabel("energy (J)")
    ax.set_title(title)
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    tmp = png.with_name(f".{png.stem}.tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, png)
