"""Reports: report.json (every figure), the PNGs, and a self-contained report.html.

``build_report`` turns a :class:`~vv.runner.CampaignResult` into plain JSON types (NaN
becomes null); it holds no wall-clock time, so a seeded campaign gives the same
report.json byte for byte. ``write_report`` writes every file atomically (temp file,
fsync, rename), so a crash leaves either the old file or the new one.
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
from pathlib import Path

import numpy as np

from rstar_exec.atomicfile import fsync_dir, write_atomic
from rstar_exec.sim.scenario import MODES
from vv.runner import CampaignResult
from vv.summary import ChunkSummary

REPORT_VERSION = 1


def _f(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _stats(a: np.ndarray) -> dict:
    a = np.asarray(a, dtype=float)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return {
            "count": 0,
            "min": None,
            "p5": None,
            "p50": None,
            "mean": None,
            "p95": None,
            "p99": None,
            "max": None,
        }
    p = np.percentile(a, [5, 50, 95, 99])
    return {
        "count": int(a.size),
        "min": _f(a.min()),
        "p5": _f(p[0]),
        "p50": _f(p[1]),
        "mean": _f(a.mean()),
        "p95": _f(p[2]),
        "p99": _f(p[3]),
        "max": _f(a.max()),
    }


def _trace(t: dict) -> dict:
    return {k: ([_f(x) for x in v] if isinstance(v, list) else v) for k, v in t.items()}


def _cell(entry_label: str, noise: str, s: ChunkSummary) -> dict:
    m = s.metrics
    left = ~np.isnan(m.leave_m)
    returned = left & ~np.isnan(m.return_m)
    counts = np.bincount(m.switches, minlength=1)
    return {
        "policy": entry_label,
        "noise": noise,
        "runs": int(len(m.runs)),
        "final_energy_j": _stats(m.final_energy_j),
        "mobility_energy_j": _stats(m.mobility_energy_j),
        "final_distance_m": _stats(m.final_distance_m),
        "duration_s": _stats(m.duration_s),
        "steps": _stats(m.steps),
        "switches": {**_stats(m.switches), "histogram": [int(c) for c in counts]},
        "completed_runs": int(m.completed.sum()),
        "stalled_runs": int(m.stalled.sum()),
        "faulted_runs": int((m.fault != 0).sum()),
        "left_reference_runs": int(left.sum()),
        "returned_runs": int(returned.sum()),
        "leave_distance_m": _stats(m.leave_m[left]),
        "return_distance_m": _stats((m.return_m - m.leave_m)[returned]),
        "mode_distance_m": {
            mode: _stats(m.mode_distance_m[:, j])["mean"] for j, mode in enumerate(MODES)
        },
        "grid": {
            "total_max_j": [_f(x) for x in s.grid_total[0]],
            "total_min_j": [_f(x) for x in s.grid_total[1]],
            "mobility_max_j": [_f(x) for x in s.grid_mobility[0]],
            "mobility_min_j": [_f(x) for x in s.grid_mobility[1]],
        },
        "worst": {k: _trace(v) for k, v in s.worst.items()},
        "samples": [_trace(t) for t in s.samples],
    }


def build_report(result: CampaignResult) -> dict:
    """Return the report as plain JSON types: campaign, cells, bounds, verdict."""
    c = result.campaign
    return {
        "report_version": REPORT_VERSION,
        "campaign": c.campaign,
        "description": c.description,
        "campaign_file": os.path.basename(result.loaded.path),
        "campaign_sha256": result.loaded.sha256,
        "scenario": result.loaded.scenario.scenario,
        "plant": c.plant,
        "runs": c.runs,
        "master_seed": c.master_seed,
        "reference": [{"mode": leg.mode, "distance_m": leg.distance_m} for leg in c.reference],
        "policies": [{"label": p.label, **p.policy.model_dump()} for p in c.policies],
        "noise_levels": [n.model_dump(mode="json") for n in c.noise_levels],
        "loop": c.loop.model_dump(),
        "lower_bounds": c.lower_bounds,
        "envelope": {"c_lo_j_per_m": result.c_lo, "c_hi_j_per_m": result.c_hi},
        "grid_m": [float(x) for x in result.grid],
        "cells": [
            _cell(e.label, n.name, s)
            for (e, n), s in zip(result.cells, result.summaries, strict=True)
        ],
        "bounds": [
            {
                "name": b.bound.name,
                "kind": b.bound.kind,
                "expect": b.bound.expect,
                "energy": b.bound.energy,
                "margin_rel": b.bound.margin_rel,
                "margin_j": b.bound.margin_j,
                "max_j": b.bound.max_j,
                "max_m": b.bound.max_m,
                "status": b.status,
                "cells": [
                    {
                        "policy": v.policy,
                        "noise": v.noise,
                        "runs": v.runs,
                        "violating_runs": v.violating_runs,
                        "worst": _f(v.worst) if v.worst is not None else None,
                        "worst_run": v.worst_run,
                    }
                    for v in b.cells
                ],
            }
            for b in result.bounds
        ],
        "passed": result.passed,
    }


def _num(x: float | None) -> str:
    return "" if x is None else f"{x:.4g}"


def render_html(report: dict, pngs: dict[str, bytes]) -> str:
    """Return a self-contained HTML page: tables and every PNG embedded as base64."""
    esc = html.escape
    rows = "".join(
        f"<tr><td>{esc(b['name'])}</td><td>{esc(b['kind'])}</td><td>{esc(b['expect'])}</td>"
        f"<td>{esc(v['policy'])}</td><td>{esc(v['noise'])}</td><td>{v['violating_runs']}"
        f"/{v['runs']}</td><td>{_num(v['worst'])}</td>"
        f"<td class='{esc(b['status'])}'>{esc(b['status'])}</td></tr>"
        for b in report["bounds"]
        for v in b["cells"]
    )
    cells = "".join(
        f"<tr><td>{esc(c['policy'])}</td><td>{esc(c['noise'])}</td><td>{c['runs']}</td>"
        f"<td>{c['final_energy_j']['mean']:.4g}</td><td>{c['final_energy_j']['max']:.4g}</td>"
        f"<td>{c['mobility_energy_j']['max']:.4g}</td><td>{c['switches']['mean']:.3g}</td>"
        f"<td>{c['switches']['max']:.0f}</td><td>{c['completed_runs']}</td>"
        f"<td>{_num(c['return_distance_m']['mean'])}</td></tr>"
        for c in report["cells"]
    )
    imgs = "".join(
        f"<h3>{esc(name)}</h3><img alt='{esc(name)}' src='data:image/png;base64,"
        f"{base64.b64encode(data).decode('ascii')}'/>"
        for name, data in pngs.items()
    )
    verdict = "PASSED: every bound holds" if report["passed"] else "FAILED: a bound is violated"
    legs = ", ".join(f"{leg['mode']} {leg['distance_m']:g} m" for leg in report["reference"])
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>V&amp;V: {esc(report["campaign"])}</title>
<style>body{{font-family:sans-serif;margin:2em;max-width:1400px}}
table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #aaa;padding:3px 8px}}
.holds{{background:#c8f0c8}}.demonstrated{{background:#c8e0f8}}
.violated,.not-demonstrated{{background:#f8c8c8}}img{{max-width:100%}}</style></head><body>
<h1>V&amp;V campaign {esc(report["campaign"])}: {verdict}</h1>
<p>{esc(report["description"])}</p>
<p>scenario <b>{esc(report["scenario"])}</b>; reference {esc(legs)}; {report["runs"]} runs per
cell, master seed {report["master_seed"]}; envelope {report["envelope"]["c_lo_j_per_m"]:g} to
{report["envelope"]["c_hi_j_per_m"]:g} J/m. Campaign file {esc(report["campaign_file"])}
(sha256 {esc(report["campaign_sha256"])}).</p>
<h2>Bounds</h2><table><tr><th>bound</th><th>kind</th><th>expect</th><th>policy</th>
<th>noise</th><th>violating runs</th><th>worst</th><th>status</th></tr>{rows}</table>
<h2>Cells</h2><table><tr><th>policy</th><th>noise</th><th>runs</th><th>mean E (J)</th>
<th>max E (J)</th><th>max mobility E (J)</th><th>mean switches</th><th>max switches</th>
<th>completed</th><th>mean return distance (m)</th></tr>{cells}</table>
<h2>Figures</h2>{imgs}</body></html>
"""


def write_report(result: CampaignResult, out_dir: str | Path) -> list[Path]:
    """Render everything in memory first, then write report.json, the PNGs and report.html."""
    from vv.plots import FIGURES

    report = build_report(result)
    text = json.dumps(report, indent=1, sort_keys=False, allow_nan=False) + "\n"
    pngs = {name: draw(report) for name, draw in FIGURES.items()}
    page = render_html(report, pngs)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, data in [
        ("report.json", text.encode()),
        *pngs.items(),
        ("report.html", page.encode()),
    ]:
        write_atomic(out / name, data, mode=0o644, sync_dir=False)
        written.append(out / name)
    fsync_dir(out)
    return written
