"""The state vector of the terrain-aware selectors, computed from one Observation (pure).

Seed 000 §III-A describes the robot's state as the DEM ahead plus features derived from it
and the proprioception; seed 001 adds Azayev's box statistics. Here, from one
:class:`~rstar_exec.sim.observation.Observation` (the primitive just run):

1. **DEM cells** (``dem_rRR_cCC``): the 20 × 18 grid of 10 cm cells (rows forward from
   0.35 m, columns left from −0.9 m), heights above the wheel-contact plane. A missing
   cell (no ray hit it, or synthetic occlusion hid it) is filled by the least-squares
   plane through the visible cells (seed 000's choice; ``reconstruct.lsq_plane_fill``),
   so every feature is finite; what was missing is not lost: see 2.
2. **Coverage** (``cov_*``): the fraction of visible cells overall, per 0.5 m band ahead
   and per wheel track (what the filling had to invent).
3. **Haar-like differences** (``haar_*``, seed 000): the DEM cut into 4 bands ahead
   (0.5 m) × 3 strips across (right track, centre, left track); mean height of each block
   (filled DEM); the differences between consecutive bands of each strip (a step or ramp
   ahead), between the left and right strips of each band (a cross slope or one-sided
   obstacle) and between the centre strip and the tracks' mean (a log or ditch under the
   belly).
4. **Plane** (``plane_*``): the least-squares plane through the visible cells: its slopes
   along and across (dz/dx, dz/dy), offset at the grid centre and the RMS residual (rough).
5. **Azayev's boxes** (``box_front_*``, ``box_ahead_*``): per box the median height, the
   median of its 10 lowest and of its 10 highest visible cells, and its coverage. The
   front box is Azayev's [0.35, 0.7] × [−0.35, 0.35] m on our 10 cm cells: rows 0–3 and
   columns 6–11, i.e. [0.35, 0.75] × [−0.3, 0.3] m (24 cells). His rear box lies behind
   the front wheels, where our DEM never reaches (it starts at 0.35 m, just behind the
   front axle): the ground under the body is the wheel-contact plane, zero by
   construction, so a rear box would be constant. We keep two boxes by taking the next
   four rows ahead, [0.75, 1.15] × [−0.3, 0.3] m, instead (``box_ahead``). A box with no
   visible cell takes its statistics from the filled DEM.
6. **Proprioception** (over the primitive's 10 Hz trace): pitch and roll (mean and largest
   |·|, degrees), commanded and actual speed, mean |lateral| and |vertical| body speed,
   body height, per-limb joint torque magnitudes (the seed's motor currents) and wheel
   torques (means), the mode one-hot (``mode_none`` for a transition) and time in mode.

The names (:data:`FEATURE_NAMES`) and their order are part of a dataset and a model: a
change of them is a new ``FEATURES_VERSION``.
"""

from __future__ import annotations

import math

import numpy as np

from rstar_exec.learn.reconstruct import lsq_plane_fill
from rstar_exec.sim.dem import GRID
from rstar_exec.sim.observation import LIMBS, Observation

FEATURES_VERSION = 1

MODES = ("DRIVE", "INCHWORM", "SCULL", "WALK")  # the dictionary's mode order

ROWS, COLS = GRID.shape
BANDS = 4  # 0.5 m bands ahead (5 rows each)
STRIPS = (("right", slice(0, 6)), ("centre", slice(6, 12)), ("left", slice(12, 18)))
# y in [-0.9, -0.3), [-0.3, 0.3), [0.3, 0.9]: the wheel tracks sit at |y| ≈ 0.53 m
BOXES = (("front", slice(0, 4)), ("ahead", slice(4, 8)))  # rows: x in [0.35, 0.75), [0.75, 1.15)
BOX_COLS = slice(6, 12)  # y in [-0.3, 0.3): Azayev's ±0.35 m on our 10 cm cells
BOX_K = 10  # Azayev: the median of the 10 lowest / 10 highest cells

_CELL = tuple(f"dem_r{r:02d}_c{c:02d}" for r in range(ROWS) for c in range(COLS))
_COVERAGE = (
    "cov_all",
    *(f"cov_band{b}" for b in range(BANDS)),
    "cov_track_right",
    "cov_track_left",
)
_HAAR = (
    *(f"haar_fwd_{s}_{b}{b + 1}" for s, _ in STRIPS for b in range(BANDS - 1)),
    *(f"haar_lr_band{b}" for b in range(BANDS)),
    *(f"haar_centre_band{b}" for b in range(BANDS)),
)
_PLANE = ("plane_slope_x", "plane_slope_y", "plane_offset_m", "plane_rms_m")
_BOX = tuple(
    f"box_{name}_{stat}" for name, _ in BOXES for stat in ("median", "low10", "high10", "cov")
)
_PROPRIO = (
    "pitch_mean_deg",
    "pitch_absmax_deg",
    "roll_mean_deg",
    "roll_absmax_deg",
    "speed_cmd_mps",
    "speed_mps",
    "lateral_speed_abs_mps",
    "vertical_speed_abs_mps",
    "body_height_m",
    *(f"limb_torque_nm_{limb}" for limb in LIMBS),
    *(f"wheel_torque_nm_{limb}" for limb in LIMBS),
    *(f"mode_{m}" for m in MODES),
    "mode_none",
    "time_in_mode_s",
)

FEATURE_NAMES: tuple[str, ...] = (*_CELL, *_COVERAGE, *_HAAR, *_PLANE, *_BOX, *_PROPRIO)
"""Every feature's name, in vector order."""

N_FEATURES = len(FEATURE_NAMES)
DEM_SLICE = slice(0, ROWS * COLS)
"""Where the DEM cells sit in the vector (seed 001 reconstructs these)."""


def cell_centres() -> tuple[np.ndarray, np.ndarray]:
    """Return the heading-frame x of each row's and y of each column's centre."""
    xs = GRID.x0_m + (np.arange(ROWS) + 0.5) * GRID.cell_m
    ys = GRID.y0_m + (np.arange(COLS) + 0.5) * GRID.cell_m
    return xs, ys


def _dem_of(obs: Observation) -> np.ndarray:
    if obs.dem is None:
        return np.full(GRID.shape, np.nan)
    dem = np.asarray(obs.dem, np.float64)
    if dem.shape != GRID.shape:
        raise ValueError(f"DEM of shape {dem.shape}, the features expect {GRID.shape}")
    return np.where(np.isfinite(dem), dem, np.nan)


def _plane(dem: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> tuple[float, float, float, float]:
    """Return (dz/dx, dz/dy, height at the grid centre, RMS residual) of the visible cells."""
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    seen = np.isfinite(dem)
    if seen.sum() < 3:
        return 0.0, 0.0, 0.0, 0.0
    cx, cy = float(xs.mean()), float(ys.mean())
    a = np.column_stack([np.ones(seen.sum()), gx[seen] - cx, gy[seen] - cy])
    coef = np.linalg.lstsq(a, dem[seen], rcond=None)[0]
    rms = float(np.sqrt(np.mean((a @ coef - dem[seen]) ** 2)))
    return float(coef[1]), float(coef[2]), float(coef[0]), rms


def _box(dem: np.ndarray, filled: np.ndarray, rows: slice) -> tuple[float, float, float, float]:
    raw = dem[rows, BOX_COLS].ravel()
    seen = raw[np.isfinite(raw)]
    cov = seen.size / raw.size
    vals = np.sort(seen if seen.size else filled[rows, BOX_COLS].ravel())
    k = min(BOX_K, vals.size)
    return float(np.median(vals)), float(np.median(vals[:k])), float(np.median(vals[-k:])), cov


def _terrain(obs: Observation) -> np.ndarray:
    xs, ys = cell_centres()
    dem = _dem_of(obs)
    # the plane's coordinates must be the cells' (rows along x), lsq_plane_fill takes
    # (rows, cols) with xs per column: hand it the transpose
    filled = lsq_plane_fill(dem.T, xs, ys).T
    seen = np.isfinite(dem)
    per = ROWS // BANDS
    cov = [
        seen.mean(),
        *(seen[b * per : (b + 1) * per].mean() for b in range(BANDS)),
        seen[:, STRIPS[0][1]].mean(),
        seen[:, STRIPS[2][1]].mean(),
    ]
    blocks = np.array(
        [[filled[b * per : (b + 1) * per, s].mean() for _, s in STRIPS] for b in range(BANDS)]
    )  # (bands, strips)
    fwd = [blocks[b + 1, s] - blocks[b, s] for s in range(len(STRIPS)) for b in range(BANDS - 1)]
    lr = [blocks[b, 2] - blocks[b, 0] for b in range(BANDS)]
    centre = [blocks[b, 1] - 0.5 * (blocks[b, 0] + blocks[b, 2]) for b in range(BANDS)]
    boxes = [v for _, rows in BOXES for v in _box(dem, filled, rows)]
    return np.concatenate(
        [filled.ravel(), cov, fwd, lr, centre, _plane(dem, xs, ys), boxes]
    ).astype(np.float64)


def terrain_stack(dems: np.ndarray) -> np.ndarray:
    """Return the terrain part of the state vector for a stack of *complete* DEMs at once.

    ``dems``: ``(S, ROWS, COLS)``, every cell finite (Gibbs samples of a DEM: every missing
    cell drawn). The same features as the scalar path (``_terrain``) on each DEM, in the
    same order, computed for the whole stack in one vectorised pass: with nothing missing
    every coverage is 1, the fill is the DEM itself, the plane is one least-squares solve
    with ``S`` right-hand sides and each box's medians come from one sort. Equal to the
    scalar path to rounding (``tests/test_learn_features.py``). Seed 001's QPDF needs the
    features of its 50 samples each decision: 51 scalar passes cost ~40 ms, this ~1 ms.

    Raises:
        ValueError: not a stack of DEMs of the grid's shape, or a cell not finite.
    """
    d = np.asarray(dems, np.float64)
    if d.ndim != 3 or d.shape[1:] != GRID.shape:
        raise ValueError(f"DEM stack of shape {d.shape}, the features expect (S, *{GRID.shape})")
    if not np.isfinite(d).all():
        raise ValueError("terrain_stack takes complete DEMs (no missing cell)")
    n = d.shape[0]
    xs, ys = cell_centres()
    per = ROWS // BANDS
    cov = np.ones((n, 1 + BANDS + 2))
    blocks = np.stack(
        [
            np.stack([d[:, b * per : (b + 1) * per, s].mean(axis=(1, 2)) for _, s in STRIPS], 1)
            for b in range(BANDS)
        ],
        1,
    )  # (S, bands, strips)
    fwd = (blocks[:, 1:, :] - blocks[:, :-1, :]).transpose(0, 2, 1).reshape(n, -1)
    lr = blocks[:, :, 2] - blocks[:, :, 0]
    centre = blocks[:, :, 1] - 0.5 * (blocks[:, :, 0] + blocks[:, :, 2])
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    a = np.column_stack([np.ones(gx.size), gx.ravel() - xs.mean(), gy.ravel() - ys.mean()])
    z = d.reshape(n, -1)
    coef = np.linalg.lstsq(a, z.T, rcond=None)[0]  # (3, S)
    rms = np.sqrt(np.mean((a @ coef - z.T) ** 2, axis=0))
    plane = np.column_stack([coef[1], coef[2], coef[0], rms])
    boxes = []
    for _, rows in BOXES:
        vals = np.sort(d[:, rows, BOX_COLS].reshape(n, -1), axis=1)
        k = min(BOX_K, vals.shape[1])
        boxes += [
            np.median(vals, axis=1),
            np.median(vals[:, :k], axis=1),
            np.median(vals[:, -k:], axis=1),
            np.ones(n),
        ]
    return np.concatenate([z, cov, fwd, lr, centre, plane, np.column_stack(boxes)], axis=1).astype(
        np.float64
    )


def _proprio(obs: Observation) -> np.ndarray:
    trace = np.asarray(obs.trace, np.float64)
    if trace.ndim != 2 or len(trace) == 0:
        trace = np.zeros((1, len(obs.names)))
    trace = np.nan_to_num(trace, nan=0.0, posinf=0.0, neginf=0.0)

    def ch(name: str) -> np.ndarray:
        return trace[:, obs.names.index(name)]

    pitch, roll = np.degrees(ch("pitch_rad")), np.degrees(ch("roll_rad"))
    onehot = [1.0 if obs.mode == m else 0.0 for m in MODES]
    return np.array(
        [
            pitch.mean(),
            np.abs(pitch).max(),
            roll.mean(),
            np.abs(roll).max(),
            ch("speed_cmd_mps").mean(),
            ch("speed_mps").mean(),
            np.abs(ch("lateral_speed_mps")).mean(),
            np.abs(ch("vertical_speed_mps")).mean(),
            ch("body_height_m").mean(),
            *(ch(f"limb_torque_nm_{limb}").mean() for limb in LIMBS),
            *(ch(f"wheel_torque_nm_{limb}").mean() for limb in LIMBS),
            *onehot,
            0.0 if any(onehot) else 1.0,
            obs.time_in_mode_s if math.isfinite(obs.time_in_mode_s) else 0.0,
        ],
        np.float64,
    )


def features(obs: Observation) -> np.ndarray:
    """Return the state vector of ``obs`` (``(N_FEATURES,)``, every entry finite).

    Raises:
        ValueError: a DEM of another shape than the robot's grid.
    """
    out = np.concatenate([_terrain(obs), _proprio(obs)])
    # a finite input gives finite features; this guards a pathological trace (inf torque)
    return np.asarray(np.nan_to_num(out, nan=0.0, posinf=0.0, neginf=0.0), np.float64)


def zero_observation(mode: str | None, posture: str) -> Observation:
    """Return an observation of nothing sensed yet (before the first primitive)."""
    from rstar_exec.sim.observation import CHANNELS

    return Observation.build(
        np.zeros(0), np.zeros((0, len(CHANNELS))), mode=mode, posture=posture, time_in_mode_s=0.0
    )
