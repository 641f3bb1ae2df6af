"""The uplink's energy-vs-odometer plot (seed 002 Fig. 7) and the mobility segments it draws.

The plot reads the telemetry file back (the last attempt of each command). A *segment*
is a run of consecutive unit steps in one mode; each gets its own dotted expected line,
the graph's nominal C̄ of that mode drawn from the segment's own start, so a multi-mode
sol is compared segment by segment (a slope drawn from the first step would drift away
from the trace after the first stance change). Posture transitions are drawn in grey:
they cost energy, and on the physics robot they move the body, sometimes backwards,
which makes the trace run leftwards for a moment; the caption says so.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

MODE_COLOURS = {  # the one palette of every figure that colours modes
    "DRIVE": "tab:green",
    "INCHWORM": "tab:orange",
    "SCULL": "tab:purple",
    "WALK": "tab:red",
}

CAPTION = (
    "Dotted: each mode's expected energy, the graph's nominal J/m drawn from the start of "
    "each segment of unit steps in that mode. Grey: posture transitions (unstow, stance "
    "changes, stow). Where the body moved back (a stance change shifting it, a pull "
    "dragging it) the odometer falls and the trace runs leftwards."
)


@dataclass(frozen=True, slots=True)
class Segment:
    """Consecutive unit steps in one mode: where they started and ended on the odometer."""

    mode: str
    command: int
    start_m: float
    start_j: float
    end_m: float
    end_j: float
    steps: int

    @property
    def distance_m(self) -> float:
        """Metres the segment covered."""
        return self.end_m - self.start_m

    @property
    def energy_j(self) -> float:
        """Joules the segment spent."""
        return self.end_j - self.start_j


def last_attempt_rows(rows: Sequence[Mapping[str, str]]) -> list[Mapping[str, str]]:
    """Keep, per command, only the rows of its last attempt (a killed attempt is redone)."""
    last: dict[str, str] = {}
    for r in rows:
        key = r["command"]
        if key not in last or int(r["attempt"]) > int(last[key]):
            last[key] = r["attempt"]
    return [r for r in rows if last[r["command"]] == r["attempt"]]


def segments(rows: Sequence[Mapping[str, str]]) -> list[Segment]:
    """Cut telemetry rows into mobility segments (a transition or a mode change ends one).

    Each segment starts at the odometer and energy of the row before its first unit step
    (the sol's start when there is none).
    """
    out: list[Segment] = []
    prev_m, prev_j = 0.0, 0.0
    current: Segment | None = None
    for r in rows:
        m, j = float(r["odometer_m"]), float(r["energy_j"])
        if r["kind"] == "mobility":
            if current is not None and current.mode == r["mode"]:
                current = Segment(
                    current.mode,
                    current.command,
                    current.start_m,
                    current.start_j,
                    m,
                    j,
                    current.steps + 1,
                )
            else:
                if current is not None:
                    out.append(current)
                current = Segment(r["mode"], int(r["command"]), prev_m, prev_j, m, j, 1)
        elif current is not None:
            out.append(current)
            current = None
        prev_m, prev_j = m, j
    if current is not None:
        out.append(current)
    return out


def plot_energy(
    telemetry_csv: Path, png: Path, nominal_j_per_m: Mapping[str, float], title: str
) -> None:
    """Draw integrated energy against the sol's odometer, each segment's expected slope dotted."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rstar_exec.executive.telemetry import read_telemetry

    rows = last_attempt_rows(read_telemetry(telemetry_csv)) if telemetry_csv.exists() else []
    xs = [0.0] + [float(r["odometer_m"]) for r in rows]
    ys = [0.0] + [float(r["energy_j"]) for r in rows]
    fig, ax = plt.subplots(figsize=(8, 5.2))
    # The measured trace, piece by piece: mobility in blue, transitions in grey.
    labelled = set()
    for k, r in enumerate(rows):
        mobility = r["kind"] == "mobility"
        label = "measured, unit steps" if mobility else "measured, posture transitions"
        ax.plot(
            xs[k : k + 2],
            ys[k : k + 2],
            color="tab:blue" if mobility else "0.55",
            linewidth=2.0 if mobility else 1.4,
            label=None if label in labelled else label,
            solid_capstyle="round",
        )
        labelled.add(label)
    for seg in segments(rows):
        slope = nominal_j_per_m.get(seg.mode)
        if slope is None:
            continue
        label = f"expected {seg.mode} ({slope:,.1f} J/m)"
        ax.plot(
            [seg.start_m, seg.end_m],
            [seg.start_j, seg.start_j + slope * seg.distance_m],
            linestyle=":",
            linewidth=1.8,
            color=MODE_COLOURS.get(seg.mode, "black"),
            label=None if label in labelled else label,
        )
        labelled.add(label)
        ax.annotate(
            seg.mode,
            (seg.start_m, seg.start_j),
            fontsize=8,
            textcoords="offset points",
            xytext=(3, 6),
            color=MODE_COLOURS.get(seg.mode, "black"),
        )
    top = max(ys) if ys else 1.0
    ax.set_ylim(0.0, max(top * 1.15, 1.0))
    span = max(max(xs), 0.1)
    ax.set_xlim(min(min(xs), 0.0) - 0.02 * span, span * 1.02)
    ax.set_xlabel("odometer: distance since the sol started (m)")
    ax.set_ylabel("energy spent since the sol started (J)")
    ax.set_title(title, fontsize=11)
    ax.yaxis.set_major_formatter(matplotlib.ticker.StrMethodFormatter("{x:,.0f}"))
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    fig.text(0.01, 0.01, CAPTION, fontsize=7.5, wrap=True, va="bottom", ha="left")
    fig.tight_layout(rect=(0.0, 0.09, 1.0, 1.0))
    tmp = png.with_name(f".{png.stem}.tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, png)
