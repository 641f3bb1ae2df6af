"""Reduce one chunk of runs to what the report needs, and merge chunks in run order.

A chunk's summary holds its per-run metrics, the envelope excess of every envelope bound
that selects its cell, the energy reached at each point of a distance grid (max and min
over the chunk's runs), a few sample traces and its worst traces. Merging summaries in
chunk order gives the same result whatever the chunk-to-worker assignment.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from vv.campaign import Bound, Campaign
from vv.loop import BatchResult, RunMetrics

# Bounds are compared with a stated tolerance so that float round-off (a noise-free run
# on a margin-0 envelope misses it by ~1e-15 J) is not a violation, while any physical
# excess (1e-6 J and up) still is: a figure violates its limit only when it exceeds it by
# more than TOL_ABS (J or m) + TOL_REL x |limit|.
TOL_ABS_J = 1e-9
TOL_ABS_M = 1e-9
TOL_REL = 1e-12


def beyond(value: np.ndarray, limit: np.ndarray | float, tol_abs: float) -> np.ndarray:
    """Tell, element-wise, whether ``value`` exceeds ``limit`` by more than the tolerance."""
    return value - limit > tol_abs + TOL_REL * np.abs(limit)


def envelope_levels(campaign: Campaign, lower_bounds: dict[str, float]) -> tuple[float, float]:
    """Return ``(c_lo, c_hi)``: the lowest and highest C-bar of the reference's modes."""
    levels = [lower_bounds[leg.mode] for leg in campaign.reference]
    return min(levels), max(levels)


def envelope_lines(
    bound: Bound, c_lo: float, c_hi: float, d: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Return the (lower, upper) envelope energies at distances ``d``."""
    upper = (1.0 + bound.margin_rel) * c_hi * np.maximum(d, 0.0) + bound.margin_j
    lower = (1.0 - bound.margin_rel) * c_lo * d - bound.margin_j
    return lower, upper


def _grid_energy(cum_d: np.ndarray, e: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Energy ``(G, n)`` when each run first reached each grid distance (NaN: never).

    ``cum_d`` (the running maximum of distance) is non-decreasing down each column, so the
    first step at or past a grid point is a binary search.
    """
    steps, n = e.shape
    out = np.full((len(grid), n), np.nan)
    targets = grid - 1e-12
    for k in range(n):
        idx = np.searchsorted(cum_d[:, k], targets, side="left")
        hit = idx < steps
        out[hit, k] = e[idx[hit], k]
    return out


def _dedup(d: np.ndarray, e: np.ndarray, m: np.ndarray) -> dict[str, list[float]]:
    keep = np.ones(len(d), dtype=bool)
    keep[1:] = (np.diff(d) != 0.0) | (np.diff(e) != 0.0)
    return {"d": d[keep].tolist(), "e": e[keep].tolist(), "m": m[keep].tolist()}


@dataclass(slots=True)
class ChunkSummary:
    """What one chunk of one cell contributes to the report."""

    cell: int
    metrics: RunMetrics
    excess: dict[str, np.ndarray]  # bound name -> (n,) max over the trace of E - upper
    deficit: dict[str, np.ndarray]  # bound name -> (n,) max of lower - E
    outside: dict[str, np.ndarray]  # bound name -> (n,) left the envelope beyond tolerance
    grid_total: tuple[np.ndarray, np.ndarray]  # (max, min) over runs, (G,)
    grid_mobility: tuple[np.ndarray, np.ndarray]
    samples: list[dict[str, Any]] = field(default_factory=list)
    worst: dict[str, dict[str, Any]] = field(default_factory=dict)  # "total"/"mobility" -> trace


def summarise(
    cell: int,
    result: BatchResult,
    bounds: Sequence[Bound],
    c_lo: float,
    c_hi: float,
    grid: np.ndarray,
    trace_runs: int,
) -> ChunkSummary:
    """Reduce one chunk's :class:`BatchResult`."""
    m = result.metrics
    d, e, mob = result.trace_d, result.trace_e, result.trace_m
    excess, deficit, outside = {}, {}, {}
    for b in bounds:
        if b.kind != "envelope":
            continue
        energy = mob if b.energy == "mobility" else e
        lower, upper = envelope_lines(b, c_lo, c_hi, d)
        excess[b.name] = (energy - upper).max(axis=0)
        deficit[b.name] = (lower - energy).max(axis=0)
        # point by point, each against the tolerance at its own energy
        out = beyond(energy, upper, TOL_ABS_J) | beyond(-energy, -lower, TOL_ABS_J)
        outside[b.name] = out.any(axis=0)
    cum = np.maximum.accumulate(d, axis=0)
    gt, gm = _grid_energy(cum, e, grid), _grid_energy(cum, mob, grid)
    samples = [
        {"run": int(r), **_dedup(d[:, k], e[:, k], mob[:, k])}
        for k, r in enumerate(m.runs)
        if r < trace_runs
    ]
    worst = {}
    for key, final in (("total", m.final_energy_j), ("mobility", m.mobility_energy_j)):
        k = int(np.argmax(final))  # first maximum: the lowest run index on ties
        worst[key] = {
            "run": int(m.runs[k]),
            "value": float(final[k]),
            **_dedup(d[:, k], e[:, k], mob[:, k]),
        }
    with np.errstate(all="ignore"):
        return ChunkSummary(
            cell,
            m,
            excess,
            deficit,
            outside,
            (np.nanmax(gt, axis=1, initial=-np.inf), np.nanmin(gt, axis=1, initial=np.inf)),
            (np.nanmax(gm, axis=1, initial=-np.inf), np.nanmin(gm, axis=1, initial=np.inf)),
            samples,
            worst,
        )


def merge(parts: Sequence[ChunkSummary]) -> ChunkSummary:
    """Merge the chunks of one cell, given in run order."""
    first = parts[0]
    metrics = RunMetrics(
        **{
            f.name: np.concatenate([getattr(p.metrics, f.name) for p in parts])
            for f in fields(RunMetrics)
        }
    )
    excess = {k: np.concatenate([p.excess[k] for p in parts]) for k in first.excess}
    deficit = {k: np.concatenate([p.deficit[k] for p in parts]) for k in first.deficit}
    outside = {k: np.concatenate([p.outside[k] for p in parts]) for k in first.outside}
    gt = (
        np.max([p.grid_total[0] for p in parts], axis=0),
        np.min([p.grid_total[1] for p in parts], axis=0),
    )
    gm = (
        np.max([p.grid_mobility[0] for p in parts], axis=0),
        np.min([p.grid_mobility[1] for p in parts], axis=0),
    )
    samples = [s for p in parts for s in p.samples]
    worst = {}
    for key in first.worst:
        best = first.worst[key]
        for p in parts[1:]:
            if p.worst[key]["value"] > best["value"]:  # strict: earlier run wins ties
                best = p.worst[key]
        worst[key] = best
    return ChunkSummary(first.cell, metrics, excess, deficit, outside, gt, gm, samples, worst)
