"""Height-map composition: a terrain section's features onto one grid (pure numpy).

Sample (j, i) of the grid lies at x = x_min + i * res, y = -half_width + j * res; the
array is ``heights[ny, nx]`` (rows along y, columns along x), which is also the layout a
PyBullet heightfield wants (pybullet-notes: data is H[ny, nx].ravel()). Features are
applied in list order, each adding its shape to what is there (a box on a ramp follows
the ramp; boxes on boxes stack, which is how stairs of pallets are built). A feature
with a surface marks the cells it covers (``surface_index``; -1: the scenario segment's).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from rstar_exec.sim import terrain_geometry as tg
from rstar_exec.sim.demfile import DemFileError, read_dem

if TYPE_CHECKING:
    from rstar_exec.sim.terrain_geometry import TerrainSpec


class FeatureError(ValueError):
    """A feature that cannot be composed: its index, the field to point at, rule, message."""

    def __init__(self, index: int, fld: tuple[str, ...], rule: str, message: str) -> None:
        super().__init__(message)
        self.index, self.field, self.rule, self.message = index, fld, rule, message


@dataclass(frozen=True, slots=True, eq=False)
class HeightMap:
    """A composed terrain: heights and surfaces on a regular grid (arrays read-only)."""

    x_min: float
    y_min: float
    resolution: float
    heights: np.ndarray  # (ny, nx) metres
    surface_index: np.ndarray  # (ny, nx) int16 index into surfaces, -1: the segment's
    surfaces: tuple[str, ...]
    dem_extents: dict[int, tuple[float, float, float, float]] = field(default_factory=dict)

    @property
    def x_max(self) -> float:
        """Return the x of the last column."""
        return self.x_min + (self.heights.shape[1] - 1) * self.resolution

    @property
    def y_max(self) -> float:
        """Return the y of the last row."""
        return self.y_min + (self.heights.shape[0] - 1) * self.resolution

    def digest(self) -> str:
        """Return a hash of the geometry (the PyBullet body is rebuilt when it changes)."""
        h = hashlib.sha256(np.ascontiguousarray(self.heights).tobytes())
        h.update(repr((self.x_min, self.y_min, self.resolution, self.heights.shape)).encode())
        return h.hexdigest()

    def _index(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        i = np.rint((np.asarray(x, float) - self.x_min) / self.resolution).astype(np.int64)
        j = np.rint((np.asarray(y, float) - self.y_min) / self.resolution).astype(np.int64)
        ny, nx = self.heights.shape
        inside = (i >= 0) & (i < nx) & (j >= 0) & (j < ny)
        return np.clip(j, 0, ny - 1), np.clip(i, 0, nx - 1), inside

    def height_at(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """Return the height of the nearest sample (NaN outside the grid)."""
        j, i, inside = self._index(np.asarray(x), np.asarray(y))
        return np.where(inside, self.heights[j, i], np.nan)

    def surface_at(self, x: float, y: float) -> str | None:
        """Return the feature surface at (x, y), None where the segment's surface applies."""
        j, i, inside = self._index(np.asarray(x), np.asarray(y))
        k = int(self.surface_index[j, i]) if bool(inside) else -1
        return None if k < 0 else self.surfaces[k]


def _grid(spec: TerrainSpec) -> tuple[np.ndarray, np.ndarray]:
    ny, nx = spec.shape()
    # rounded to a nanometre so that a feature edge on a sample includes it reliably
    xs = np.round(spec.x_min_m + np.arange(nx) * spec.resolution_m, 9)
    ys = np.round(-spec.half_width_m + np.arange(ny) * spec.resolution_m, 9)
    return np.meshgrid(xs, ys)  # (ny, nx) each


def _rect(x: np.ndarray, y: np.ndarray, x0: float, x1: float, y0: float, y1: float) -> np.ndarray:
    # half-open in x and y so that two abutting boxes do not overlap on a shared sample;
    # edges rounded like the samples (0.2 + 0.4 is 0.6000000000000001)
    x0, x1, y0, y1 = (round(v, 9) for v in (x0, x1, y0, y1))
    return (x >= x0) & (x < x1) & (y >= y0) & (y < y1)


def _rocks(f: tg.Rubble, spec: TerrainSpec, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    ext = tg.feature_extent(f, spec)
    assert ext is not None
    x0, x1, y0, y1 = ext
    rng = np.random.default_rng(f.seed)
    n = int(rng.poisson(f.density_per_m2 * (x1 - x0) * (y1 - y0)))
    n = min(n, tg.MAX_ROCKS)
    out = np.zeros_like(x)
    res = spec.resolution_m
    for _ in range(n):
        d = rng.uniform(f.size_min_m, f.size_max_m)
        r = d / 2
        cx = rng.uniform(x0 + r, max(x1 - r, x0 + r))
        cy = rng.uniform(y0 + r, max(y1 - r, y0 + r))
        i0 = max(int((cx - r - x[0, 0]) / res), 0)
        i1 = int((cx + r - x[0, 0]) / res) + 2
        j0 = max(int((cy - r - y[0, 0]) / res), 0)
        j1 = int((cy + r - y[0, 0]) / res) + 2
        xs, ys = x[j0:j1, i0:i1], y[j0:j1, i0:i1]
        rho2 = ((xs - cx) ** 2 + (ys - cy) ** 2) / r**2
        # a half ellipsoid as tall as half its diameter; rocks overlap by the taller
        bump = r * np.sqrt(np.clip(1.0 - rho2, 0.0, None))
        np.maximum(out[j0:j1, i0:i1], bump, out=out[j0:j1, i0:i1])
    return out


def _shape(
    index: int, f: object, spec: TerrainSpec, x: np.ndarray, y: np.ndarray, base_dir: Path
) -> tuple[np.ndarray, np.ndarray, tuple[float, float, float, float] | None]:
    """Return (height added, cells covered, file extent) of one feature."""
    zero = np.zeros_like(x)
    if isinstance(f, tg.Step):
        cover = x >= f.at_m
        return np.where(cover, f.height_m, 0.0), cover, None
    if isinstance(f, tg.Box):
        cover = _rect(
            x, y, f.at_m, f.at_m + f.length_m, f.y_m - f.width_m / 2, f.y_m + f.width_m / 2
        )
        return np.where(cover, f.height_m, 0.0), cover, None
    if isinstance(f, tg.Stairs):
        k = np.clip(np.floor((x - f.at_m) / f.run_m) + 1, 0, f.count)
        return k * f.rise_m, x >= f.at_m, None
    if isinstance(f, tg.Ramp):
        run = np.clip(x - f.at_m, 0.0, f.length_m)
        incline = (x >= f.at_m) & (x <= f.at_m + f.length_m)
        return run * np.tan(np.radians(f.angle_deg)), incline, None
    if isinstance(f, tg.SideSlope):
        t = f.transition_m
        u = x - f.at_m
        if t > 0:
            w = np.clip(np.minimum(u, f.length_m - u) / t, 0.0, 1.0)
        else:
            w = ((u >= 0) & (u <= f.length_m)).astype(float)
        cover = (u >= 0) & (u <= f.length_m)
        return w * y * np.tan(np.radians(f.angle_deg)), cover, None
    if isinstance(f, tg.Log):
        r = f.diameter_m / 2
        ext = tg.feature_extent(f, spec)
        assert ext is not None
        dx2 = (x - f.at_m) ** 2
        cover = (dx2 <= r * r) & (y >= ext[2]) & (y <= ext[3])
        # the top of a cylinder lying on the ground: r + sqrt(r^2 - dx^2)
        return np.where(cover, r + np.sqrt(np.clip(r * r - dx2, 0.0, None)), 0.0), cover, None
    if isinstance(f, tg.Ditch):
        cover = (x >= f.at_m) & (x < f.at_m + f.width_m)
        return np.where(cover, -f.depth_m, 0.0), cover, None
    if isinstance(f, tg.Mound):
        rho = np.hypot(x - f.at_m, y - f.y_m) / f.radius_m
        cover = rho < 1.0
        return np.where(cover, f.height_m * 0.5 * (1.0 + np.cos(np.pi * rho)), 0.0), cover, None
    if isinstance(f, tg.Rubble):
        add = _rocks(f, spec, x, y)
        return add, add > 0.0, None
    if isinstance(f, tg.Dem):
        try:
            grid = read_dem((base_dir / f.path) if not Path(f.path).is_absolute() else Path(f.path))
        except DemFileError as exc:
            raise FeatureError(index, ("path",), exc.rule, exc.message) from None
        gy, gx = grid.shape
        ext = (
            f.origin_x_m,
            f.origin_x_m + (gx - 1) * f.resolution_m,
            f.origin_y_m,
            f.origin_y_m + (gy - 1) * f.resolution_m,
        )
        cover = (x >= ext[0]) & (x <= ext[1]) & (y >= ext[2]) & (y <= ext[3])
        # nearest sample of the file's grid for each of ours (no smoothing added)
        i = np.clip(np.rint((x - f.origin_x_m) / f.resolution_m).astype(np.int64), 0, gx - 1)
        j = np.clip(np.rint((y - f.origin_y_m) / f.resolution_m).astype(np.int64), 0, gy - 1)
        return np.where(cover, grid[j, i], 0.0), cover, ext
    return zero, zero.astype(bool), None  # pragma: no cover - the union is closed


def compose(spec: TerrainSpec, base_dir: Path) -> HeightMap:
    """Compose a terrain section's features onto one height map.

    Args:
        spec: the validated terrain section.
        base_dir: the directory ``dem`` paths are relative to (the scenario file's).

    Raises:
        FeatureError: a ``dem`` file that cannot be read or is refused.
    """
    x, y = _grid(spec)
    heights = np.zeros_like(x)
    surf = np.full(x.shape, -1, dtype=np.int16)
    names: list[str] = []
    extents: dict[int, tuple[float, float, float, float]] = {}
    for k, f in enumerate(spec.features):
        add, cover, ext = _shape(k, f, spec, x, y, base_dir)
        heights += add
        if ext is not None:
            extents[k] = ext
        if f.surface is not None:
            if f.surface not in names:
                names.append(f.surface)
            surf[cover] = names.index(f.surface)
    heights.flags.writeable = False
    surf.flags.writeable = False
    return HeightMap(
        spec.x_min_m, -spec.half_width_m, spec.resolution_m, heights, surf, tuple(names), extents
    )
