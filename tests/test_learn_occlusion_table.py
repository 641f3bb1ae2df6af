"""Seed 001 Table I's pieces: front occlusion, training rows, forest files, LSq, errors, roaming."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rstar_exec.learn import occlusion as occ
from rstar_exec.learn.reconstruct import gibbs_reconstruct
from rstar_exec.sim import terrain_geometry as tg
from rstar_exec.sim.heightmap import HeightMap
from rstar_exec.sim.pybullet.pose_scan import _quat, ground_under, place
from rstar_exec.sim.roam import random_terrain


def _rows(n: int, rng: np.random.Generator) -> np.ndarray:
    """Planes z = a·x + b·y on the DEM grid, then pitch, roll."""
    xs, ys = occ.cell_centres()
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    out = np.empty((n, occ.N_STATE))
    for k in range(n):
        a, b = rng.normal(0, 0.1, 2)
        out[k, : occ.N_CELLS] = (a * gx + b * gy).ravel()
        out[k, occ.N_CELLS :] = math.degrees(math.atan(a)), math.degrees(math.atan(b))
    return out


@pytest.mark.parametrize(
    ("fraction", "rows"), [(0.0, 0), (0.25, 5), (0.5, 10), (0.75, 15), (0.9, 18), (1.0, 20)]
)
def test_front_mask_hides_the_rows_farthest_ahead(fraction, rows):
    m = occ.front_mask(fraction).reshape(occ.ROWS, occ.COLS)
    assert m.sum() == rows * occ.COLS
    assert m[occ.ROWS - rows :].all() and not m[: occ.ROWS - rows].any()


def test_hide_front_scores_only_cells_that_were_visible():
    x = _rows(1, np.random.default_rng(0))[0]
    x[occ.N_CELLS - 1] = np.nan  # the far-left cell: no ray hit it
    x[0] = np.nan  # a near cell no ray hit, outside the occlusion
    xo, hidden = occ.hide_front(x, 0.25)
    assert hidden.sum() == 5 * occ.COLS - 1  # the front 5 rows less the real hole
    assert not hidden[occ.N_CELLS - 1] and not hidden[0]
    assert np.isnan(xo[: occ.N_CELLS][occ.front_mask(0.25)]).all()
    assert np.isnan(xo[0]) and xo[1] == x[1] and xo[occ.N_CELLS] == x[occ.N_CELLS]
    assert not np.isnan(x[occ.N_CELLS - 2])  # the input is not touched


@given(st.integers(0, 2**32 - 1))
def test_training_copies_hide_one_front_fraction_each(seed):
    rng = np.random.default_rng(seed)
    X = _rows(7, rng)
    out = occ.training_rows(X, copies=3, rng=rng)
    assert out.shape == (21, occ.N_STATE)
    masks = {tuple(occ.front_mask(f)) for f in occ.TRAIN_FRACTIONS}
    for r in out:
        assert tuple(np.isnan(r[: occ.N_CELLS])) in masks
        assert np.isfinite(r[occ.N_CELLS :]).all()  # proprioception never hidden


def test_lsq_rows_recovers_a_plane_along_the_rows_and_columns():
    xs, ys = occ.cell_centres()
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    x = np.zeros(occ.N_STATE)
    x[: occ.N_CELLS] = (0.05 + 0.1 * gx - 0.2 * gy).ravel()
    xo, hidden = occ.hide_front(x, 0.5)
    np.testing.assert_allclose(occ.lsq_rows(xo)[0], x[: occ.N_CELLS], atol=1e-12)
    assert occ.hidden_mae(occ.lsq_rows(xo), x[None, : occ.N_CELLS], hidden[None]) < 1e-12


def test_hidden_mae_by_hand():
    recon = np.array([[1.0, 2.0, 3.0], [0.0, 0.0, 0.0]])
    truth = np.array([[1.5, 2.0, 0.0], [1.0, 0.0, 0.0]])
    hidden = np.array([[True, False, True], [True, False, False]])
    assert occ.hidden_mae(recon, truth, hidden) == pytest.approx((0.5 + 3.0 + 1.0) / 3)
    assert math.isnan(occ.hidden_mae(recon, truth, np.zeros_like(hidden)))


def test_forests_written_and_read_back_reconstruct_identically(tmp_path):
    rng = np.random.default_rng(3)
    X = occ.training_rows(_rows(300, rng), copies=2, rng=rng)
    cells = [occ.N_CELLS - 1 - k for k in range(3)]  # three cells of the farthest row
    models = occ.train_forests(X, cells, n_trees=4, max_depth=5, max_samples=400)
    path = tmp_path / "f.npz"
    occ.save_forests(path, models, {"training": {"note": "test"}})
    back, meta = occ.load_forests(path)
    assert sorted(back) == sorted(cells) and meta["training"] == {"note": "test"}
    x = _rows(1, np.random.default_rng(9))[0]
    x[cells] = np.nan
    for i in cells:
        np.testing.assert_array_equal(back[i].edges, models[i].edges)
        np.testing.assert_allclose(
            back[i].probability_missing(x), models[i].probability_missing(x), rtol=1e-6
        )
    a = gibbs_reconstruct(x, models, burn_in=2, samples=5, rng=np.random.default_rng(1))
    b = gibbs_reconstruct(x, back, burn_in=2, samples=5, rng=np.random.default_rng(1))
    np.testing.assert_allclose(a.samples, b.samples, atol=1e-6)


def test_load_forests_refuses_another_format(tmp_path):
    p = tmp_path / "x.npz"
    np.savez(p, meta=np.array('{"format": "other", "version": 1, "cells": []}'))
    with pytest.raises(ValueError, match="not a rstar-occlusion-forests"):
        occ.load_forests(p)


def test_cache_dir_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("RSTAR_OCCLUSION_CACHE", str(tmp_path))
    assert occ.cache_dir() == tmp_path
    monkeypatch.delenv("RSTAR_OCCLUSION_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "c"))
    assert occ.cache_dir() == tmp_path / "c" / "rstar-exec" / "occlusion"


@given(st.integers(0, 2**32 - 1))
def test_random_terrain_is_a_valid_seeded_section(seed):
    spec = random_terrain(np.random.default_rng(seed))
    again = random_terrain(np.random.default_rng(seed))
    assert spec.features == again.features  # (the specs' cached maps compare by identity)
    assert 2 <= len(spec.features) <= 6
    for f in spec.features:
        x0, x1, y0, y1 = tg.feature_extent(f, spec)
        assert x0 >= tg.START_CLEAR_M and x1 <= spec.x_max_m
        assert y0 >= -spec.half_width_m - 1e-9 and y1 <= spec.half_width_m + 1e-9
    assert float(np.abs(spec.height_map().heights).max()) <= tg.MAX_HEIGHT_M


def _q0() -> np.ndarray:
    from rstar_exec.feasibility_graph import load_graph

    g = load_graph()
    return np.array(g.postures[g.mobility_primitive("DRIVE").from_posture].joints)


def _plane_map(slope_x: float, slope_y: float) -> HeightMap:
    xs = np.arange(-3.0, 3.0001, 0.02)
    ys = np.arange(-2.0, 2.0001, 0.02)
    gx, gy = np.meshgrid(xs, ys)
    h = slope_x * gx + slope_y * gy
    return HeightMap(xs[0], ys[0], 0.02, h, np.full(h.shape, -1, np.int16), ())


def test_placement_on_flat_ground_and_on_tilted_planes():
    from rstar_exec.sim.pybullet.kinematics import wheel_centres
    from rstar_exec.sim.pybullet.model import WHEEL_RADIUS

    q0 = _q0()
    flat = place(None, q0, 1.0, 0.2, 0.0)
    assert flat.pitch_deg == pytest.approx(0.0, abs=1e-9)
    assert flat.roll_deg == pytest.approx(0.0, abs=1e-9)
    bottoms = (flat.origin + wheel_centres(q0) @ flat.rot.T)[:, 2] - WHEEL_RADIUS
    np.testing.assert_allclose(bottoms, 0.0, atol=1e-3)
    # uphill along x by 5°: nose up 5°; left side up 8° across
    tilted = place(_plane_map(math.tan(math.radians(5)), 0.0), q0, 0.0, 0.0, 0.0)
    assert tilted.pitch_deg == pytest.approx(5.0, abs=0.2)
    assert tilted.roll_deg == pytest.approx(0.0, abs=0.2)
    side = place(_plane_map(0.0, math.tan(math.radians(8))), q0, 0.0, 0.0, 0.0)
    assert side.roll_deg == pytest.approx(8.0, abs=0.2)
    assert side.pitch_deg == pytest.approx(0.0, abs=0.2)


def test_ground_under_a_wheel_is_the_highest_point_of_its_patch():
    h = np.zeros((11, 11))
    h[5, 6] = 0.1  # one raised sample 0.02 m ahead of the centre
    hm = HeightMap(-0.1, -0.1, 0.02, h, np.full(h.shape, -1, np.int16), ())
    assert ground_under(hm, 0.0, 0.0) == pytest.approx(0.1)
    assert ground_under(hm, -0.1, 0.0) == pytest.approx(0.0)  # 0.12 m away: outside
    assert ground_under(None, 3.0, 1.0) == 0.0


@given(st.floats(-math.pi, math.pi), st.floats(-0.5, 0.5), st.floats(-0.5, 0.5))
def test_quaternion_of_a_rotation_matrix(yaw, pitch, roll):
    cy, sy, cp, sp, cr, sr = (
        math.cos(yaw),
        math.sin(yaw),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(roll),
        math.sin(roll),
    )
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    r = rz @ ry @ rx
    x, y, z, w = _quat(r)
    # the matrix back from the quaternion
    back = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    np.testing.assert_allclose(back, r, atol=1e-9)
