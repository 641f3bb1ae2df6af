"""Reports: report.json (every figure), the PNGs, and a self-contained report.html.

``build_report`` turns a :class:`~vv.runner.CampaignResult` into plain JSON types (NaN
becomes null); it holds no wall-clock time, so a seeded campaign gives the same
report.json byte for byte. ``write_report`` creates the output folder fresh (an existing
path is refused, never overwritten or followed) and writes every file atomically (temp
file, fsync, rename), so a crash leaves only whole files.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from rstar_exec.atomicfile import fsync_dir, write_atomic
from rstar_exec.errors import RstarError
from rstar_exec.sim.scenario import MODES
from vv.bounds import explain, figure_name, figure_unit, tolerance_text
from vv.page import render_html
from vv.runner import CampaignResult
from vv.summary import TOL_ABS_J, TOL_ABS_M, TOL_REL, ChunkSummary
from vv.versions import report_versions

REPORT_VERSION = 2


def _f(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _stats(a: np.ndarray) -> dict[str, Any]:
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


def _trace(t: dict[str, Any]) -> dict[str, Any]:
    return {k: ([_f(x) for x in v] if isinstance(v, list) else v) for k, v in t.items()}


def _cell(entry_label: str, noise: str, s: ChunkSummary) -> dict[str, Any]:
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
        "seen_cost_j_per_m": _stats(
            np.where(m.seen_costs > 0, m.seen_cost_sum / np.maximum(m.seen_costs, 1), np.nan)
        ),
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


def build_report(result: CampaignResult) -> dict[str, Any]:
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
                "explanation": explain(b.bound, result.c_lo, result.c_hi),
                "worst_is": figure_name(b.bound),
                "worst_unit": figure_unit(b.bound),
                "cells": [
                    {
                        "policy": v.policy,
                        "noise": v.noise,
                        "runs": v.runs,
                        "violating_runs": v.violating_runs,
                        "worst": _f(v.worst)
                        if v.worst is not None and figure_unit(b.bound)
                        else None,
                        "worst_run": v.worst_run,
                    }
                    for v in b.cells
                ],
            }
            for b in result.bounds
        ],
        "tolerance": {
            "abs_j": TOL_ABS_J,
            "abs_m": TOL_ABS_M,
            "rel": TOL_REL,
            "rule": tolerance_text(),
        },
        "passed": result.passed,
        "versions": report_versions(result.dask),
    }


class OutputExists(RstarError):
    """The output folder already exists: reports never overwrite or merge into one."""


def refuse_existing(out_dir: str | Path) -> Path:
    """Return ``out_dir`` as a path if nothing (not even a dangling symlink) is there.

    Raises:
        OutputExists: the path exists; the message says to give a new ``--out``.
    """
    out = Path(out_dir)
    if os.path.lexists(out):
        raise OutputExists(
            f"--out {out} already exists; give a new --out (an existing output is never "
            f"overwritten)"
        )
    return out


def write_report(result: CampaignResult, out_dir: str | Path) -> list[Path]:
    """Render everything in memory first, then write report.json, the PNGs and report.html.

    ``out_dir`` is created here, fresh (its parents as needed): an existing path, even a
    symlink, is refused, so no file outside it is ever written through a link.

    Raises:
        OutputExists: ``out_dir`` exists (also when it appeared while the campaign ran).
    """
    from vv.plots import FIGURES

    out = refuse_existing(out_dir)
    report = build_report(result)
    text = json.dumps(report, indent=1, sort_keys=False, allow_nan=False) + "\n"
    pngs = {name: draw(report) for name, draw in FIGURES.items()}
    page = render_html(report, pngs)
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        out.mkdir(mode=0o755)  # exclusive: fails if anything appeared at that name
    except FileExistsError:
        refuse_existing(out)
        raise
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
