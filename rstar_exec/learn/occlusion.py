"""Seed 001's reconstruction of occluded terrain: the DEM corpus, the forests, Table I (pure).

The pieces around :mod:`rstar_exec.learn.forest` and :mod:`rstar_exec.learn.reconstruct`
that turn a corpus of scanned DEMs into trained conditional forests and measure them:

- **Rows.** A state is the DEM's 360 cells (row-major, ``dem.GRID``: rows forward, columns
  left) followed by the body's pitch and roll in degrees (proprioception, never missing):
  :func:`state_rows`. A NaN cell is one no ray hit (real occlusion).
- **Synthetic front occlusion** (seed 001 §IV): the ``fraction`` of DEM rows farthest ahead
  hidden, growing toward the robot (``dem.occlusion_mask("far", …)``). The *hidden* cells
  of an experiment are the cells that were visible and that this occlusion hides
  (:func:`hide_front`); a cell no ray hit is missing in the input but is never scored.
- **Training set** (:func:`training_rows`): every corpus state ``copies`` times, each copy
  with its own front fraction drawn from ``TRAIN_FRACTIONS``, so the trees learn to route
  around missing rows (seed 001 §III-C: "synthetic occlusions added").
- **Forests** (:func:`train_forests`): one ``fit_conditional`` of 24 trees per DEM cell;
  :func:`save_forests` / :func:`load_forests` keep them in one ``.npz`` (no pickle).
- **Errors** (:func:`hidden_mae`): the mean absolute error of the hidden cells against the
  height map's truth.
"""

from __future__ import annotations

import io
import json
import os
import time
import zipfile
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from rstar_exec.learn.forest import FeatureConditional, FlatTree, fit_conditional
from rstar_exec.learn.reconstruct import lsq_plane_fill
from rstar_exec.sim.dem import GRID, occlusion_mask

ROWS, COLS = GRID.shape
N_CELLS = ROWS * COLS
N_STATE = N_CELLS + 2  # the cells, then pitch and roll (degrees)
TRAIN_FRACTIONS = tuple(k / 10 for k in range(11))
FOREST_FORMAT = "rstar-occlusion-forests"
FOREST_VERSION = 1
FOREST_FILE = "forests.npz"


def cache_dir() -> Path:
    """Return where the large corpus and the trained forests live (not in the repository).

    ``$RSTAR_OCCLUSION_CACHE`` if set, else ``$XDG_CACHE_HOME/rstar-exec/occlusion`` (or
    ``~/.cache/rstar-exec/occlusion``).
    """
    env = os.environ.get("RSTAR_OCCLUSION_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "rstar-exec" / "occlusion"


def cell_centres() -> tuple[np.ndarray, np.ndarray]:
    """Return the heading-frame x of each DEM row's centre and y of each column's."""
    xs = GRID.x0_m + (np.arange(ROWS) + 0.5) * GRID.cell_m
    ys = GRID.y0_m + (np.arange(COLS) + 0.5) * GRID.cell_m
    return xs, ys


def state_rows(dems: np.ndarray, pitch_deg: Any, roll_deg: Any) -> np.ndarray:
    """Return the state rows ``(N, 362)``: the cells (NaN where missing), pitch, roll.

    Args:
        dems: ``(N, rows, cols)`` heights, NaN where no ray hit.
        pitch_deg: ``(N,)`` body pitch, nose up positive.
        roll_deg: ``(N,)`` body roll.
    """
    d = np.asarray(dems, dtype=float)
    if d.ndim != 3 or d.shape[1:] != GRID.shape:
        raise ValueError(f"DEMs of shape {d.shape}, expected (N, {ROWS}, {COLS})")
    out = np.empty((d.shape[0], N_STATE))
    out[:, :N_CELLS] = d.reshape(d.shape[0], -1)
    out[:, N_CELLS] = np.asarray(pitch_deg, float)
    out[:, N_CELLS + 1] = np.asarray(roll_deg, float)
    return out


def front_mask(fraction: float) -> np.ndarray:
    """Return the cells the front ``fraction`` occlusion covers, flat ``(360,)`` (True: hidden).

    ``round(fraction · rows)`` rows farthest ahead (seed 001: the front first, growing
    toward the robot); 1.0 covers the whole DEM.
    """
    if not 0.0 <= fraction <= 1.0:
        raise ValueError(f"fraction {fraction} outside [0, 1]")
    return occlusion_mask("far", fraction, np.random.default_rng(0)).ravel()


def hide_front(x: np.ndarray, fraction: float) -> tuple[np.ndarray, np.ndarray]:
    """Hide the front ``fraction`` of one or many state rows' DEMs.

    Returns:
        ``(x_occluded, hidden)``: a copy with those cells NaN, and per row the cells that
        were visible before and are hidden now (the cells an experiment scores).
    """
    xa = np.array(x, dtype=float, copy=True)
    cover = front_mask(fraction)
    dem = xa[..., :N_CELLS]
    hidden = cover & ~np.isnan(dem)
    dem[..., cover] = np.nan
    return xa, hidden


def training_rows(
    X: np.ndarray, *, copies: int = 2, rng: np.random.Generator, fractions: Iterable[float] = ()
) -> np.ndarray:
    """Return ``copies`` synthetically occluded copies of every state row, stacked.

    Each copy of each row hides its own front fraction, drawn uniformly from
    ``fractions`` (default :data:`TRAIN_FRACTIONS`, 0 to 1 by 0.1).
    """
    fr = np.asarray(tuple(fractions) or TRAIN_FRACTIONS, dtype=float)
    masks = np.stack([front_mask(float(f)) for f in fr])
    out = []
    for _ in range(copies):
        pick = rng.integers(0, fr.size, size=X.shape[0])
        c = np.array(X, dtype=float, copy=True)
        c[:, :N_CELLS][masks[pick]] = np.nan
        out.append(c)
    return np.concatenate(out)


def train_forests(
    X: np.ndarray,
    cells: Iterable[int] | None = None,
    *,
    n_trees: int = 24,
    bins: int = 32,
    max_depth: int = 10,
    min_samples_leaf: int = 30,
    max_samples: int | None = 6000,
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
) -> dict[int, FeatureConditional]:
    """Grow the conditional forest ``p(x_i | x_J)`` of every DEM cell ``i`` (24 trees each).

    Args:
        X: synthetically occluded training rows (:func:`training_rows`).
        cells: which cells (default: all 360).
        n_trees: trees per forest (the seed: 24).
        bins: histogram bins per cell.
        max_depth: the trees' depth limit.
        min_samples_leaf: the least samples in a leaf.
        max_samples: each tree's bootstrap sample size.
        seed: cell ``i`` is grown with seed ``seed + i``.
        progress: called with (done, total) after each cell.
    """
    todo = list(range(N_CELLS) if cells is None else cells)
    out: dict[int, FeatureConditional] = {}
    for k, i in enumerate(todo):
        out[int(i)] = fit_conditional(
            X,
            int(i),
            n_trees=n_trees,
            bins=bins,
            max_depth=max_depth,
            min_samples_leaf=min_samples_leaf,
            max_samples=max_samples,
            seed=seed + int(i),
        )
        if progress is not None:
            progress(k + 1, len(todo))
    return out


def save_forests(
    path: Path | str, models: Mapping[int, FeatureConditional], meta: Mapping[str, Any]
) -> None:
    """Write the forests to one compressed ``.npz`` (no pickled object), atomically.

    Per cell: its histogram edges; per tree: the split columns, thresholds, children and
    the leaf histograms (float32; inner nodes' rows, all zero, are not stored).
    """
    cells = sorted(models)
    arrays: dict[str, np.ndarray] = {}
    for i in cells:
        m = models[i]
        arrays[f"c{i}_edges"] = m.edges
        nodes = np.array([t.feature.size for t in m.trees], dtype=np.int64)
        arrays[f"c{i}_nodes"] = nodes
        arrays[f"c{i}_feature"] = np.concatenate([t.feature for t in m.trees]).astype(np.int16)
        arrays[f"c{i}_threshold"] = np.concatenate([t.threshold for t in m.trees])
        arrays[f"c{i}_left"] = np.concatenate([t.left for t in m.trees]).astype(np.int32)
        arrays[f"c{i}_right"] = np.concatenate([t.right for t in m.trees]).astype(np.int32)
        leaf = np.concatenate([t.feature < 0 for t in m.trees])
        hist = np.concatenate([t.hist for t in m.trees])
        arrays[f"c{i}_leafhist"] = hist[leaf].astype(np.float32)
    head = {"format": FOREST_FORMAT, "version": FOREST_VERSION, "cells": cells, **meta}
    arrays["meta"] = np.array(json.dumps(head))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        np.savez_compressed(fh, **arrays)  # type: ignore[arg-type]
    os.replace(tmp, path)


def load_forests(
    path: Path | str | None = None,
) -> tuple[dict[int, FeatureConditional], dict[str, Any]]:
    """Read forests written by :func:`save_forests` (default: ``cache_dir()/forests.npz``).

    Returns:
        ``(models, meta)``: the cell index → :class:`FeatureConditional` map
        :func:`~rstar_exec.learn.reconstruct.gibbs_reconstruct` takes, and the file's
        metadata (training settings, corpus, timings).

    Raises:
        ValueError: a file of another format or version.
    """
    p = cache_dir() / FOREST_FILE if path is None else Path(path)
    with np.load(p, allow_pickle=False) as z:
        return _forests_of(z, str(p))


def forests_from_bytes(
    raw: bytes, where: str
) -> tuple[dict[int, FeatureConditional], dict[str, Any]]:
    """Read forests from the bytes of a :func:`save_forests` file (a model product's).

    Raises:
        ValueError: not such a file (another format or version, missing or bad arrays);
            the message names ``where``.
    """
    try:
        with np.load(io.BytesIO(raw), allow_pickle=False) as z:
            return _forests_of(z, where)
    except (OSError, KeyError, IndexError, TypeError, zipfile.BadZipFile, EOFError) as exc:
        raise ValueError(
            f"{where}: not a readable forests file ({type(exc).__name__}: {exc})"
        ) from None


def _forests_of(z: Any, where: str) -> tuple[dict[int, FeatureConditional], dict[str, Any]]:
    meta = json.loads(str(z["meta"]))
    if meta.get("format") != FOREST_FORMAT or meta.get("version") != FOREST_VERSION:
        raise ValueError(f"{where}: not a {FOREST_FORMAT} version {FOREST_VERSION} file")
    models: dict[int, FeatureConditional] = {}
    for i in meta["cells"]:
        edges = z[f"c{i}_edges"]
        nodes = z[f"c{i}_nodes"]
        feat, thr = z[f"c{i}_feature"].astype(np.intp), z[f"c{i}_threshold"]
        left, right = z[f"c{i}_left"].astype(np.intp), z[f"c{i}_right"].astype(np.intp)
        leafhist = z[f"c{i}_leafhist"].astype(float)
        trees, at, leaf_at = [], 0, 0
        for n in nodes.tolist():
            f = feat[at : at + n]
            hist = np.zeros((n, edges.size - 1))
            leaves = np.flatnonzero(f < 0)
            hist[leaves] = leafhist[leaf_at : leaf_at + leaves.size]
            trees.append(FlatTree(f, thr[at : at + n], left[at : at + n], right[at : at + n], hist))
            at, leaf_at = at + n, leaf_at + leaves.size
        models[int(i)] = FeatureConditional(int(i), edges, tuple(trees))
    return models, meta


def lsq_rows(x: np.ndarray) -> np.ndarray:
    """Return the LSq baseline's reconstruction of state rows' DEM cells, ``(N, 360)``."""
    xs, ys = cell_centres()
    xa = np.atleast_2d(np.asarray(x, dtype=float))
    out = np.empty((xa.shape[0], N_CELLS))
    for k, row in enumerate(xa):
        # lsq_plane_fill's grid is (len(ys), len(xs)); ours is rows along x: transpose
        filled = lsq_plane_fill(row[:N_CELLS].reshape(ROWS, COLS).T, xs, ys).T
        out[k] = filled.ravel()
    return out


def hidden_mae(recon: np.ndarray, truth: np.ndarray, hidden: np.ndarray) -> float:
    """Return the mean absolute error over the hidden cells of every row (NaN if none).

    Args:
        recon: ``(N, 360)`` reconstructed heights.
        truth: ``(N, 360)`` the height map's truth.
        hidden: ``(N, 360)`` the cells scored.
    """
    h = np.asarray(hidden, bool)
    if not h.any():
        return float("nan")
    return float(np.abs(np.asarray(recon)[h] - np.asarray(truth)[h]).mean())


class Stopwatch:
    """Wall time of a block (``with Stopwatch() as sw: …; sw.s``)."""

    def __enter__(self) -> Stopwatch:
        self._t0 = time.perf_counter()
        self.s = 0.0
        return self

    def __exit__(self, *exc: object) -> None:
        self.s = time.perf_counter() - self._t0
