"""The uplink's ``report.html``: one self-contained page a person reads after a sol.

It shows the outcome and what the exit code means, the sol's figures against its
budgets, the per-mode and per-segment figures (measured J/m beside the graph's
nominal), R*'s switches, the plot, and the event log as a table. :func:`render` is a
pure function of values; :func:`write` reads the finished output files and writes the
page atomically beside ``summary.json``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from rstar_exec.executive.energyplot import Segment, last_attempt_rows, segments
from rstar_exec.executive.outfolder import REPORT_FILE
from rstar_exec.htmlpage import esc, figure, page, png_img, table

MAX_EVENT_ROWS = 5000
"""More events than this are summarised (the page stays small; events.jsonl has them all)."""

EXIT_MEANING = {
    0: "0: the sequence completed (or stopped at its STOP command)",
    3: "3: a fault stopped the robot in its safe posture; the rest of the sol was skipped",
    5: "5: halted in place, brakes on: the terrain model permits no mode; operator decision "
    "needed (the DEM and the QPDF plot are in this folder)",
}


def _share(used: float | None, budget: float | None) -> str:
    if used is None or not budget:
        return "-"
    return f"{100.0 * used / budget:,.1f} %"


def _summary_rows(s: Mapping[str, Any], exit_code: int) -> list[tuple[str, str]]:
    budgets = s.get("budgets") or {}
    rows = [
        ("outcome", f"<span class='{esc(s['status'])}'>{esc(s['status'])}</span>"),
        ("exit code", esc(EXIT_MEANING.get(exit_code, str(exit_code)))),
        ("plant, scenario, seed", esc(f"{s['plant']}, {s['scenario']}, seed {s['seed']}")),
        ("distance (odometer at the end)", figure(s["distance_m"], "m", 3)),
        ("energy", figure(s["energy_j"], "J", 1)),
        ("energy per metre", figure(s["j_per_m"], "J/m", 1)),
        ("time", figure(s["time_s"], "s", 1)),
        (
            "energy budget",
            f"{figure(budgets.get('energy_j'), 'J', 0)} "
            f"({_share(s['energy_j'], budgets.get('energy_j'))} used)",
        ),
        (
            "time budget",
            f"{figure(budgets.get('time_s'), 's', 0)} "
            f"({_share(s['time_s'], budgets.get('time_s'))} used)",
        ),
        (
            "commands",
            f"{s['commands_uplinked']:,} uplinked, {s['commands_executed']:,} executed, "
            f"{s['commands_failed']:,} failed",
        ),
        ("unit steps", f"{s['unit_steps']:,}"),
        ("R* mode switches", f"{s['rstar_switches']:,} (on-board decisions inside TRAVERSE)"),
        (
            "commanded mode changes",
            f"{s['commanded_mode_changes']:,} (mobility commands naming another mode)",
        ),
        (
            "end state",
            esc(
                f"posture {s['final_state']['posture']}, position "
                f"{figure(s['final_state']['position_m'], 'm', 3)}"
            ),
        ),
    ]
    if s.get("fault"):
        f = s["fault"]
        rows.insert(2, ("fault", esc(f"{f['kind']} in command {f['command']}: {f['message']}")))
    return rows


def _mode_rows(s: Mapping[str, Any], nominal: Mapping[str, float]) -> list[list[str]]:
    rows = [
        [
            esc(mode),
            figure(a["distance_m"], "m", 3),
            figure(a["energy_j"], "J", 1),
            figure(a["j_per_m"], "J/m", 1),
            figure(nominal.get(mode), "J/m", 1),
            f"{a['steps']:,}",
        ]
        for mode, a in s["by_mode"].items()
    ]
    st = s["stance_changes"]
    rows.append(
        [
            "posture transitions",
            figure(st["distance_m"], "m", 3),
            figure(st["energy_j"], "J", 1),
            "-",
            "-",
            "-",
        ]
    )
    return rows


def _segment_rows(segs: Sequence[Segment], nominal: Mapping[str, float]) -> list[list[str]]:
    return [
        [
            f"{g.command:,}",
            esc(g.mode),
            figure(g.start_m, "m", 3),
            figure(g.distance_m, "m", 3),
            figure(g.energy_j, "J", 1),
            figure(g.energy_j / g.distance_m if g.distance_m > 1e-9 else None, "J/m", 1),
            figure(nominal.get(g.mode), "J/m", 1),
            f"{g.steps:,}",
        ]
        for g in segs
    ]


def _event_rows(events: Sequence[Mapping[str, Any]]) -> list[list[str]]:
    return [
        [
            f"{e['seq']:,}",
            figure(e["time_s"], "s", 1),
            "-" if e.get("command") is None else f"{e['command']:,}",
            esc(e["severity"]),
            esc(e["event"]),
            esc(e["message"]),
        ]
        for e in events[:MAX_EVENT_ROWS]
    ]


def render(
    summary: Mapping[str, Any],
    events: Sequence[Mapping[str, Any]],
    segs: Sequence[Segment],
    *,
    exit_code: int,
    nominal_j_per_m: Mapping[str, float],
    plot_png: bytes | None,
) -> str:
    """Return the page for one sol (pure: every input is a value)."""
    s = summary
    title = f"sol {s['sol']} {s['sequence']}: {s['status']}"
    parts = [
        f"<h1>Sol {s['sol']} <code>{esc(s['sequence'])}</code>: "
        f"<span class='{esc(s['status'])}'>{esc(s['status'])}</span></h1>",
        "<p class='caption'>Distances are the sol's odometer: metres along the heading since "
        "the sol started, the same odometer as events.jsonl and telemetry.csv. Commands are "
        "counted from 1.</p>",
        "<h2>Summary</h2>",
        table(None, [(esc(k), v) for k, v in _summary_rows(s, exit_code)]),
        "<h2>Per mode</h2>",
        table(
            ["mode", "distance", "energy", "measured", "graph's nominal", "unit steps"],
            _mode_rows(s, nominal_j_per_m),
            numeric=(1, 2, 3, 4, 5),
        ),
        "<h2>Segments</h2><p class='caption'>A segment is a run of unit steps in one mode; "
        "each is compared with its mode's nominal J/m from its own start (the dotted lines "
        "of the plot).</p>",
        table(
            [
                "command",
                "mode",
                "starts at",
                "distance",
                "energy",
                "measured",
                "graph's nominal",
                "unit steps",
            ],
            _segment_rows(segs, nominal_j_per_m),
            numeric=(0, 2, 3, 4, 5, 6, 7),
        ),
    ]
    if s["switches"]:
        parts += [
            "<h2>R* mode switches</h2>",
            table(
                ["command", "odometer", "from", "to"],
                [
                    [
                        f"{w['command']:,}",
                        figure(w["odometer_m"], "m", 3),
                        esc(w["from_mode"]),
                        esc(w["to_mode"]),
                    ]
                    for w in s["switches"]
                ],
                numeric=(0, 1),
            ),
        ]
    parts.append("<h2>Energy against the odometer</h2>")
    if plot_png is not None:
        # The PNG carries its own caption (it is also read on its own).
        parts.append(png_img("energy against the odometer", plot_png))
    else:
        parts.append("<p>No plot: the run was asked for none (--no-plot).</p>")
    parts.append(f"<h2>Events ({len(events):,})</h2>")
    if len(events) > MAX_EVENT_ROWS:
        parts.append(
            f"<p>The first {MAX_EVENT_ROWS:,} of {len(events):,} events; events.jsonl holds "
            "them all.</p>"
        )
    parts.append(
        table(
            ["seq", "time", "command", "severity", "event", "message"],
            _event_rows(events),
            numeric=(0, 1, 2),
        )
    )
    parts.append(f"<p class='caption'>Dictionary sha256 {esc(s['dictionary_sha256'])}.</p>")
    return page(title, "\n".join(parts))


def write(
    out_dir: Path,
    summary: Mapping[str, Any],
    *,
    exit_code: int,
    nominal_j_per_m: Mapping[str, float],
    telemetry_csv: Path,
    events_jsonl: Path,
    plot_png: Path | None,
) -> Path:
    """Read the sol's finished files back and write ``report.html`` beside them."""
    from rstar_exec.atomicfile import write_atomic
    from rstar_exec.executive.eventlog import read_events
    from rstar_exec.executive.telemetry import read_telemetry

    rows = last_attempt_rows(read_telemetry(telemetry_csv)) if telemetry_csv.exists() else []
    text = render(
        summary,
        read_events(events_jsonl),
        segments(rows),
        exit_code=exit_code,
        nominal_j_per_m=nominal_j_per_m,
        plot_png=plot_png.read_bytes() if plot_png is not None and plot_png.exists() else None,
    )
    path = out_dir / REPORT_FILE
    write_atomic(path, text.encode("utf-8"))
    return path
