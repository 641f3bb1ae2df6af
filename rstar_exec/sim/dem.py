"""The robot's DEM: 10 cm cells in its heading frame, from scanner hits or the height map.

Pure numpy; the PyBullet shell (``pybullet/senses.py``) casts the rays. The grid
(:data:`GRID`) covers both wheel tracks (track 1.486 m + a wheel width: |y| <= 0.9 m)
from just behind the front wheels' axle (x = 0.35 m ahead of the body centre, the axle is
at 0.463 m) to 2.35 m ahead (1.9 m beyond the axle, > 1.5 m); x forward along the body's
yaw, y to the left. A cell holds the highest point that fell in it, relative to the plane
through the four wheel contacts (``contact_plane``); a cell no point fell in is NaN, so
what an obstacle shadows stays missing. Synthetic occlusion (:func:`occlusion_mask`) hides
more on top, seeded, as seed 001's experiments need.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rstar_exec.sim.heightmap import HeightMap


@dataclass(frozen=True, slots=True)
class DemGrid:
    """Rows along x (forward), columns along y (left), in the heading frame."""

    cell_m: float = 0.1
    x0_m: float = 0.35
    rows: int = 20
    y0_m: float = -0.9
    cols: int = 18

    @property
    def shape(self) -> tuple[int, int]:
        """Return (rows, cols)."""
        return self.rows, self.cols

    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the heading-frame (x, y) of every cell centre, each (rows, cols)."""
        x = self.x0_m + (np.arange(self.rows) + 0.5) * self.cell_m
        y = self.y0_m + (np.arange(self.cols) + 0.5) * self.cell_m
        return np.meshgrid(x, y, indexing="ij")


GRID = DemGrid()


@dataclass(frozen=True, slots=True)
class Pose2:
    """The heading frame: body centre (x, y) in the world and the body's yaw."""

    x: float
    y: float
    yaw: float

    def to_local(self, pts: np.ndarray) -> np.ndarray:
        """Return world (N, >=2) points' heading-frame (N, 2) x, y."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        dx, dy = pts[:, 0] - self.x, pts[:, 1] - self.y
        return np.stack([c * dx + s * dy, -s * dx + c * dy], axis=1)

    def to_world(self, lx: np.ndarray, ly: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return the world x, y of heading-frame points."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        return self.x + c * lx - s * ly, self.y + s * lx + c * ly


def contact_plane(contacts: np.ndarray) -> np.ndarray:
    """Fit z = a + b x + c y (world) through the wheel contacts, least squares.

    Args:
        contacts: (4, 3) world points where the wheels touch (or would touch) the ground.

    Returns:
        (a, b, c).
    """
    a = np.column_stack([np.ones(len(contacts)), contacts[:, 0], contacts[:, 1]])
    coef, *_ = np.linalg.lstsq(a, contacts[:, 2], rcond=None)
    return coef


def _plane_z(plane: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return plane[0] + plane[1] * x + plane[2] * y


def dem_from_points(
    points: np.ndarray, pose: Pose2, plane: np.ndarray, grid: DemGrid = GRID
) -> np.ndarray:
    """Bin world hit points into the DEM: per cell the highest, relative to the plane.

    Args:
        points: (N, 3) world hit points.
        pose: the heading frame.
        plane: the contact plane (``contact_plane``).
        grid: the DEM grid.

    Returns:
        (rows, cols) heights in metres, NaN where no point fell.
    """
    out = np.full(grid.shape, -np.inf)
    if len(points):
        local = pose.to_local(points)
        r = np.floor((local[:, 0] - grid.x0_m) / grid.cell_m).astype(np.int64)
        c = np.floor((local[:, 1] - grid.y0_m) / grid.cell_m).astype(np.int64)
        ok = (r >= 0) & (r < grid.rows) & (c >= 0) & (c < grid.cols)
        rel = points[:, 2] - _plane_z(plane, points[:, 0], points[:, 1])
        np.maximum.at(out, (r[ok], c[ok]), rel[ok])
    out[np.isneginf(out)] = np.nan
    return out


def dem_truth(
    hmap: HeightMap | None,
    pose: Pose2,
    plane: np.ndarray,
    grid: DemGrid = GRID,
    oversample: int = 5,
) -> np.ndarray:
    """Return the DEM computed from the height map itself (evaluation only; never NaN).

    Each cell takes the highest of ``oversample`` x ``oversample`` samples spread over
    it (the same per-cell maximum the scanner's cells take). Off the map the ground is
    the plane 1 m below the map (terrain_body); without a map it is z = 0.
    """
    sub = (np.arange(oversample) + 0.5) / oversample * grid.cell_m
    lx = (grid.x0_m + np.arange(grid.rows) * grid.cell_m)[:, None] + sub[None, :]
    ly = (grid.y0_m + np.arange(grid.cols) * grid.cell_m)[:, None] + sub[None, :]
    gx = np.broadcast_to(lx[:, :, None, None], (grid.rows, oversample, grid.cols, oversample))
    gy = np.broadcast_to(ly[None, None, :, :], gx.shape)
    wx, wy = pose.to_world(gx, gy)
    if hmap is None:
        z = np.zeros_like(wx)
    else:
        z = hmap.height_at(wx, wy)
        z = np.where(np.isnan(z), float(hmap.heights.min()) - 1.0, z)
    rel = z - _plane_z(plane, wx, wy)
    return rel.max(axis=(1, 3))


OCCLUSIONS = ("none", "far", "random", "all")


def occlusion_mask(
    kind: str, fraction: float, rng: np.random.Generator, grid: DemGrid = GRID
) -> np.ndarray:
    """Return the cells synthetic occlusion hides (True: hidden).

    Args:
        kind: ``none``; ``far``: the ``fraction`` of rows farthest ahead, growing toward
            the robot up to every row at 1.0; ``random``: that fraction of cells, drawn
            from ``rng`` without replacement; ``all``: every cell.
        fraction: in [0, 1].
        rng: the seeded generator (``random`` only).
        grid: the DEM grid.

    Raises:
        ValueError: an unknown kind.
    """
    mask = np.zeros(grid.shape, dtype=bool)
    if kind == "none":
        return mask
    if kind == "all":
        mask[:] = True
        return mask
    if kind == "far":
        n = int(round(fraction * grid.rows))
        if n:
            mask[grid.rows - n :, :] = True
        return mask
    if kind == "random":
        n = int(round(fraction * mask.size))
        idx = rng.choice(mask.size, size=n, replace=False)
        mask.ravel()[idx] = True
        return mask
    raise ValueError(f"unknown occlusion kind {kind!r}; one of {', '.join(OCCLUSIONS)}")
