"""The evaluation's report: report.json, one Fig. 5 PNG per obstacle, report.html.

:func:`build_report` turns an :class:`~rstar_exec.learn.evaluation.Evaluation` and its
episodes into one JSON-ready dictionary: the window definition, every cell's figures
(mean, spread, runs), every run's, and the traces of seed 000's Fig. 5 (per obstacle,
the lowest seed that both AC and MC ran: per step |pitch|, |roll|, mode and fault
against distance; a fault is drawn as a cross). The PNGs and the page are drawn from
that dictionary alone, so everything they show is in report.json. :func:`write_report`
renders all of it in memory, then writes a fresh directory (an existing path is
refused), each file atomically.
"""

from __future__ import annotations

import io
import json
import math
import os
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

from rstar_exec.atomicfile import write_fresh_folder
from rstar_exec.errors import RunRefused
from rstar_exec.executive.energyplot import MODE_COLOURS
from rstar_exec.htmlpage import esc, figure, page, png_img, table
from rstar_exec.learn.evaluation import METRICS, SELECTORS, Evaluation
from rstar_exec.learn.transitions import EpisodeSteps

FORMAT = "rstar-exec-learn-evaluation"
VERSION = 1
WINDOW_TEXT = (
    "Each obstacle is measured over its window [x_start, x_end] along the course: from the "
    "start of the first step that ends at or past x_start to the end of the first step that "
    "ends at or past x_end. Traversal time is that span (undefined if the run never reached "
    "x_end); |pitch|, |roll| and |joint torque| are time means over the window's steps; "
    "energy is their sum; mode changes count from the mode the robot arrived in. Faults "
    "and completion are over the whole run. Cells: mean ± sample standard deviation over "
    "the seeds, (n) the runs a figure is defined for."
)
DECIMALS = {"mode_changes": 1, "energy_j": 0, "traversal_s": 1}
LINE = {"AC": ("tab:blue", "-"), "MC": ("black", "-"), "RSTAR": ("0.5", "--")}


def _num(x: float) -> float | None:
    return x if math.isfinite(x) else None


def _clean(obj: Any) -> Any:
    """Return ``obj`` with every non-finite float as None (JSON has no NaN)."""
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, float):
        return _num(obj)
    return obj


def _trace(ep: EpisodeSteps) -> dict[str, Any]:
    return {
        "seed": ep.seed,
        "x_m": ep.x_m.tolist(),
        "abs_pitch_deg": ep.abs_pitch_deg.tolist(),
        "abs_roll_deg": ep.abs_roll_deg.tolist(),
        "mode": ep.mode.tolist(),
        "fault": ep.fault.tolist(),
    }


def _fig5_traces(episodes: Sequence[EpisodeSteps], scenario: str) -> dict[str, Any]:
    mine = [e for e in episodes if e.scenario == scenario]
    seeds = {sel: {e.seed for e in mine if e.selector == sel} for sel in SELECTORS}
    common = sorted(seeds["AC"] & seeds["MC"]) or sorted({e.seed for e in mine})
    seed = common[0]
    return {
        "seed": seed,
        "selectors": {
            e.selector: _trace(e) for e in sorted(mine, key=lambda e: e.selector) if e.seed == seed
        },
    }


def build_report(
    evaluation: Evaluation, episodes: Sequence[EpisodeSteps], *, model_sha256: str | None = None
) -> dict[str, Any]:
    """Return the report as plain JSON data (NaN written as null)."""
    return {
        "format": FORMAT,
        "version": VERSION,
        "model_sha256": model_sha256,
        "window_definition": WINDOW_TEXT,
        "metrics": [{"key": k, "label": label, "unit": u} for k, label, u in METRICS],
        "windows": {
            k: {"x_start_m": w.x_start, "x_end_m": w.x_end} for k, w in evaluation.windows.items()
        },
        "cells": [_clean(asdict(c)) for c in evaluation.cells],
        "runs": [_clean(asdict(r)) for r in evaluation.runs],
        "fig5": {s: _fig5_traces(episodes, s) for s in evaluation.windows},
        # every run's steps, so a fault can be named by scenario, selector, seed and step
        "traces": [
            {
                "scenario": e.scenario,
                "selector": e.selector,
                "completed": bool(e.completed),
                "time_s": e.time_s.tolist(),
                "energy_j": e.energy_j.tolist(),
                **_trace(e),
            }
            for e in episodes
        ],
    }


def _mode_bar(ax: Any, trace: dict[str, Any], label: str) -> None:
    x = trace["x_m"]
    for i, mode in enumerate(trace["mode"]):
        a = x[i - 1] if i else x[0]
        ax.axvspan(min(a, x[i]), max(a, x[i]), color=MODE_COLOURS.get(mode, "0.85"), lw=0)
    ax.set_yticks([])
    ax.set_ylabel(label, rotation=0, ha="right", va="center", fontsize=9)


def draw_fig5(report: dict[str, Any], scenario: str) -> bytes:
    """Return seed 000 Fig. 5 for one obstacle as PNG bytes (from the report alone)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    f5 = report["fig5"][scenario]
    w = report["windows"][scenario]
    traces = f5["selectors"]
    fig, axes = plt.subplots(
        4, 1, figsize=(9, 6.4), sharex=True, gridspec_kw={"height_ratios": [3, 3, 0.45, 0.45]}
    )
    for ax, key, label in (
        (axes[0], "abs_pitch_deg", "|pitch| (°)"),
        (axes[1], "abs_roll_deg", "|roll| (°)"),
    ):
        for sel in SELECTORS:
            if sel in traces:
                colour, style = LINE[sel]
                t = traces[sel]
                ax.step(t["x_m"], t[key], where="pre", color=colour, ls=style, lw=1.5, label=sel)
                bad = [i for i, f in enumerate(t["fault"]) if f]
                ax.plot(
                    [t["x_m"][i] for i in bad],
                    [t[key][i] for i in bad],
                    "x",
                    color=colour,
                    ms=9,
                    mew=2,
                    label=f"{sel} fault" if key == "abs_pitch_deg" and bad else None,
                )
        ax.axvspan(w["x_start_m"], w["x_end_m"], color="0.92", zorder=0)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper left")
    for ax, sel in zip(axes[2:], ("AC", "MC"), strict=True):
        if sel in traces:
            _mode_bar(ax, traces[sel], f"{sel} mode")
        else:
            ax.set_yticks([])
            ax.set_ylabel(f"{sel}: no run", rotation=0, ha="right", va="center", fontsize=9)
    used = sorted({m for t in traces.values() for m in t["mode"] if m in MODE_COLOURS})
    handles = [Patch(color=MODE_COLOURS[m], label=m) for m in used]
    handles.append(Patch(color="0.85", label="transition / no mode"))
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8, frameon=False)
    axes[3].set_xlabel("distance along the course (m); grey band: the obstacle window")
    axes[0].set_title(
        f"{scenario}, seed {f5['seed']}: per-step mean |pitch| and |roll|; AC's and MC's modes",
        fontsize=11,
    )
    fig.tight_layout(rect=(0.0, 0.04, 1.0, 1.0))
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return buf.getvalue()


def _cell_text(m: dict[str, Any], key: str) -> str:
    d = DECIMALS.get(key, 2)
    if m["mean"] is None:
        return "-"
    return f"{figure(m['mean'], '', d)} ± {figure(m['std'], '', d)} ({m['n']})"


def _ratio_sentence(cells: dict[str, dict[str, Any]]) -> str:
    if "AC" not in cells or "MC" not in cells:
        return ""
    parts = []
    for key, label in (("traversal_s", "traversal time"), ("energy_j", "energy")):
        a, m = cells["AC"]["metrics"][key]["mean"], cells["MC"]["metrics"][key]["mean"]
        if a is not None and m:
            parts.append(f"{label} AC/MC = {a / m:.2f}")
    return f"<p>{esc('; '.join(parts))}</p>" if parts else ""


def _faulted(n: int) -> str:
    return f"<span class='{'faulted' if n else 'ok'}'>{n:,}</span>"


def render_html(report: dict[str, Any], pngs: dict[str, bytes]) -> str:
    """Return report.html from the report dictionary and its PNGs."""
    heads = ["selector", "runs", "completed", "faulted runs"] + [
        f"{label} ({unit})" if unit else label
        for label, unit in ((m["label"], m["unit"]) for m in report["metrics"])
    ]
    parts = [
        "<h1>Learned mode selection against the expert: seed 000 Tables I-II</h1>",
        f"<p class='caption'>{esc(report['window_definition'])}</p>",
    ]
    if report.get("model_sha256"):
        parts.append(f"<p>model sha256 {esc(report['model_sha256'])}</p>")
    for scenario, w in report["windows"].items():
        cells = {c["selector"]: c for c in report["cells"] if c["scenario"] == scenario}
        rows = [
            [
                esc(sel),
                f"{c['runs']:,}",
                f"{c['completed']:,}",
                _faulted(c["faulted_runs"]),
            ]
            + [esc(_cell_text(c["metrics"][m["key"]], m["key"])) for m in report["metrics"]]
            for sel, c in cells.items()
        ]
        parts.append(
            f"<h2>{esc(scenario)}: window {figure(w['x_start_m'], 'm', 2)} to "
            f"{figure(w['x_end_m'], 'm', 2)}</h2>"
        )
        parts.append(table(heads, rows, numeric=tuple(range(1, len(heads)))))
        parts.append(_ratio_sentence(cells))
        name = fig5_name(scenario)
        if name in pngs:
            parts.append(png_img(f"Fig. 5, {scenario}", pngs[name]))
    return page("rstar learn evaluate: AC, MC and R*", "\n".join(parts))


def fig5_name(scenario: str) -> str:
    """Return the PNG file name of an obstacle's Fig. 5."""
    safe = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in scenario)
    return f"fig5_{safe}.png"


def write_report(
    evaluation: Evaluation,
    episodes: Sequence[EpisodeSteps],
    out_dir: str | Path,
    *,
    model_sha256: str | None = None,
) -> list[Path]:
    """Render report.json, the PNGs and report.html, then write them into a fresh ``out_dir``.

    Raises:
        RunRefused: ``out_dir`` exists (even as a dangling symlink).
    """
    out = Path(out_dir)
    if os.path.lexists(out):
        raise RunRefused(f"--out {out} already exists; give a new --out (never overwritten)")
    report = build_report(evaluation, episodes, model_sha256=model_sha256)
    text = json.dumps(report, indent=1, allow_nan=False) + "\n"
    pngs = {fig5_name(s): draw_fig5(report, s) for s in report["windows"]}
    html_text = render_html(report, pngs)
    files = [("report.json", text.encode()), *pngs.items(), ("report.html", html_text.encode())]
    try:
        return write_fresh_folder(out, files)
    except FileExistsError:
        raise RunRefused(f"--out {out} appeared while the report was drawn") from None
