"""Generated terrain for roaming scans: random, seeded terrain sections (pure).

Seed 001 trains its conditional models of the DEM on a large unannotated set: every state
the robot passed, plus roaming runs over varied terrain. Our roaming ground is a
:class:`~rstar_exec.sim.terrain_geometry.TerrainSpec` of 2–6 features drawn from the
terrain module's vocabulary (steps, boxes, stairs, ramps, side slopes, logs, ditches,
mounds, rubble) with random sizes and places, every feature clear of the start area and
inside the map, so the composed map passes the same checks as a scenario's.
:func:`random_terrain` is a pure function of its generator.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rstar_exec.sim import terrain_geometry as tg

X_MAX_M = 8.0
KINDS = ("step", "box", "stairs", "ramp", "side-slope", "log", "ditch", "mound", "rubble")


def _feature(kind: str, at: float, rng: np.random.Generator) -> dict[str, Any]:
    u = rng.uniform
    if kind == "step":
        return {"kind": kind, "at_m": at, "height_m": float(rng.choice([-1, 1]) * u(0.03, 0.2))}
    if kind == "box":
        w = u(0.3, 2.4)
        return {
            "kind": kind,
            "at_m": at,
            "y_m": u(-0.9, 0.9),
            "length_m": u(0.3, 1.5),
            "width_m": w,
            "height_m": u(0.04, 0.25),
        }
    if kind == "stairs":
        return {
            "kind": kind,
            "at_m": at,
            "count": int(rng.integers(1, 4)),
            "rise_m": float(rng.choice([-1, 1]) * u(0.04, 0.18)),
            "run_m": u(0.3, 1.0),
        }
    if kind == "ramp":
        return {"kind": kind, "at_m": at, "length_m": u(0.3, 1.5), "angle_deg": u(-15.0, 15.0)}
    if kind == "side-slope":
        return {
            "kind": kind,
            "at_m": at,
            "length_m": u(0.8, 2.5),
            "angle_deg": u(-15.0, 15.0),
            "transition_m": u(0.1, 0.5),
        }
    if kind == "log":
        d = u(0.06, 0.3)
        out: dict[str, Any] = {"kind": kind, "at_m": at + d / 2, "diameter_m": d}
        if rng.random() < 0.6:
            out.update(y_m=u(-0.8, 0.8), length_m=u(0.5, 2.0))
        return out
    if kind == "ditch":
        return {"kind": kind, "at_m": at, "width_m": u(0.15, 0.6), "depth_m": u(0.05, 0.25)}
    if kind == "mound":
        r = u(0.3, 1.0)
        return {
            "kind": kind,
            "at_m": at + r,
            "y_m": u(-0.8, 0.8),
            "radius_m": r,
            "height_m": float(rng.choice([-1, 1]) * u(0.05, 0.3)),
        }
    lo = u(0.03, 0.12)
    return {
        "kind": "rubble",
        "at_m": at,
        "length_m": u(0.5, 2.5),
        "density_per_m2": u(1.0, 8.0),
        "size_min_m": lo,
        "size_max_m": lo + u(0.02, 0.2),
        "seed": int(rng.integers(0, 2**31)),
    }


def random_terrain(rng: np.random.Generator) -> tg.TerrainSpec:
    """Return a random terrain section (8 m long, 2–6 features from 1 m on), seeded.

    Features that would leave the map or stack beyond the height limit are redrawn: the
    result composes to heights within ``±MAX_HEIGHT_M`` and every footprint is inside the
    rectangle and clear of the start area.
    """
    for _ in range(100):
        n = int(rng.integers(2, 7))
        ats = np.sort(rng.uniform(1.0, 6.0, n))
        feats = []
        for at in ats:
            kind = str(rng.choice(KINDS))
            feats.append(_feature(kind, float(at), rng))
        spec = tg.TerrainSpec.model_validate({"x_max_m": X_MAX_M, "features": feats}, strict=False)
        ok = True
        for f in spec.features:
            ext = tg.feature_extent(f, spec)
            assert ext is not None
            if ext[0] < tg.START_CLEAR_M or ext[1] > spec.x_max_m:
                ok = False
            if ext[2] < -spec.half_width_m - 1e-9 or ext[3] > spec.half_width_m + 1e-9:
                ok = False
        if ok and float(np.abs(spec.height_map().heights).max()) <= tg.MAX_HEIGHT_M:
            return spec
    raise RuntimeError("no valid random terrain in 100 draws")  # pragma: no cover
