"""The feature vector: golden cases on hand-built DEMs and traces, always finite."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from rstar_exec.learn.features import (
    DEM_SLICE,
    FEATURE_NAMES,
    N_FEATURES,
    cell_centres,
    features,
    zero_observation,
)
from rstar_exec.sim.observation import CHANNELS, Observation


def _obs(dem, trace=None, mode="DRIVE", t_in_mode=4.0):
    if trace is None:
        trace = np.zeros((5, len(CHANNELS)))
    return Observation.build(
        np.arange(len(trace)) * 0.1,
        trace,
        mode=mode,
        posture="DRIVE_STANCE",
        time_in_mode_s=t_in_mode,
        dem=None if dem is None else np.asarray(dem, float),
    )


def _f(vec, name):
    return vec[FEATURE_NAMES.index(name)]


def test_names_are_unique_and_the_vector_matches():
    assert len(set(FEATURE_NAMES)) == N_FEATURES
    assert FEATURE_NAMES[DEM_SLICE][0] == "dem_r00_c00"
    assert FEATURE_NAMES[DEM_SLICE][-1] == "dem_r19_c17"
    assert features(_obs(np.zeros((20, 18)))).shape == (N_FEATURES,)


def test_flat_ground_is_all_zero_terrain_and_full_coverage():
    v = features(_obs(np.zeros((20, 18))))
    assert np.all(v[DEM_SLICE] == 0.0)
    for name in FEATURE_NAMES:
        if name.startswith(("haar_", "plane_", "box_")) and not name.endswith("_cov"):
            assert _f(v, name) == pytest.approx(0.0, abs=1e-12), name
        if name.startswith("cov_") or name.endswith("_cov"):
            assert _f(v, name) == 1.0, name


def test_a_step_up_ahead():
    # 0.2 m from row 5 on (x >= 0.85 m): by hand, the first band (rows 0-4) is 0,
    # the others 0.2; the ahead box (rows 4-7 x 6 columns: 6 zeros, 18 x 0.2) has median
    # 0.2, its 10 lowest are 6 zeros + 4 x 0.2 (median 0), its 10 highest all 0.2
    dem = np.zeros((20, 18))
    dem[5:] = 0.2
    v = features(_obs(dem))
    for s in ("right", "centre", "left"):
        assert _f(v, f"haar_fwd_{s}_01") == pytest.approx(0.2)
        assert _f(v, f"haar_fwd_{s}_12") == pytest.approx(0.0)
    assert _f(v, "haar_lr_band1") == pytest.approx(0.0)
    assert _f(v, "box_front_median") == 0.0
    assert _f(v, "box_ahead_median") == pytest.approx(0.2)
    assert _f(v, "box_ahead_low10") == pytest.approx(0.0)
    assert _f(v, "box_ahead_high10") == pytest.approx(0.2)
    assert _f(v, "plane_slope_x") > 0.05
    assert _f(v, "plane_rms_m") > 0.0


def test_missing_cells_are_filled_by_the_plane_and_coverage_says_so():
    xs, ys = cell_centres()
    truth = 0.1 * xs[:, None] + 0.05 * ys[None, :]  # a tilted plane, rows along x
    dem = truth.copy()
    dem[:, 12:] = np.nan  # the left track unseen
    v = features(_obs(dem))
    np.testing.assert_allclose(v[DEM_SLICE].reshape(20, 18), truth, atol=1e-12)
    assert _f(v, "cov_track_left") == 0.0
    assert _f(v, "cov_track_right") == 1.0
    assert _f(v, "cov_all") == pytest.approx(12 / 18)
    assert _f(v, "plane_slope_x") == pytest.approx(0.1)
    assert _f(v, "plane_slope_y") == pytest.approx(0.05)
    assert _f(v, "haar_lr_band0") == pytest.approx(0.05 * 1.2)  # strip centres at y = -0.6 and +0.6


def test_a_box_with_nothing_visible_reads_the_filled_dem():
    dem = np.full((20, 18), 0.3)
    dem[0:4, :] = np.nan  # the front box's rows
    v = features(_obs(dem))
    assert _f(v, "box_front_cov") == 0.0
    assert _f(v, "box_front_median") == pytest.approx(0.3)


def test_no_scanner_gives_zeros_and_zero_coverage():
    v = features(_obs(None))
    assert np.all(v[DEM_SLICE] == 0.0) and _f(v, "cov_all") == 0.0
    assert np.isfinite(v).all()


def test_proprioception_by_hand():
    tr = np.zeros((4, len(CHANNELS)))
    tr[:, CHANNELS.index("pitch_rad")] = [0.1, -0.2, 0.1, 0.0]
    tr[:, CHANNELS.index("lateral_speed_mps")] = [-0.02, 0.02, 0.0, 0.0]
    tr[:, CHANNELS.index("limb_torque_nm_RL")] = 10.0
    v = features(_obs(np.zeros((20, 18)), tr, mode="SCULL", t_in_mode=12.5))
    assert _f(v, "pitch_mean_deg") == pytest.approx(np.degrees(0.0))
    assert _f(v, "pitch_absmax_deg") == pytest.approx(np.degrees(0.2))
    assert _f(v, "lateral_speed_abs_mps") == pytest.approx(0.01)
    assert _f(v, "limb_torque_nm_RL") == 10.0
    assert _f(v, "mode_SCULL") == 1.0 and _f(v, "mode_DRIVE") == 0.0 and _f(v, "mode_none") == 0
    assert _f(v, "time_in_mode_s") == 12.5
    t = features(_obs(np.zeros((20, 18)), tr, mode=None))
    assert _f(t, "mode_none") == 1.0


def test_an_empty_trace_and_a_wrong_grid():
    v = features(zero_observation("DRIVE", "DRIVE_STANCE"))
    assert np.isfinite(v).all() and _f(v, "mode_DRIVE") == 1.0
    with pytest.raises(ValueError, match="shape"):
        features(_obs(np.zeros((5, 5))))


@settings(max_examples=40, deadline=None)
@given(
    hnp.arrays(
        np.float64,
        (20, 18),
        elements=st.one_of(st.just(np.nan), st.floats(-2, 2), st.just(np.inf)),
    )
)
def test_always_finite(dem):
    v = features(_obs(dem))
    assert v.shape == (N_FEATURES,) and np.isfinite(v).all()


@settings(max_examples=40, deadline=None)
@given(
    hnp.arrays(
        np.float64,
        st.tuples(st.integers(1, 4), st.just(20), st.just(18)),
        elements=st.floats(-0.5, 0.5, allow_nan=False, allow_infinity=False),
    )
)
def test_the_stacked_terrain_is_the_scalar_terrain_of_each_dem(dems):
    from rstar_exec.learn.features import terrain_stack
    from rstar_exec.learn.precision import N_TERRAIN

    stacked = terrain_stack(dems)
    scalar = np.array([features(_obs(d))[:N_TERRAIN] for d in dems])
    assert stacked.shape == scalar.shape
    np.testing.assert_allclose(stacked, scalar, rtol=0, atol=1e-12)


def test_the_stacked_terrain_refuses_a_missing_cell_and_another_shape():
    from rstar_exec.learn.features import terrain_stack

    dems = np.zeros((2, 20, 18))
    dems[1, 3, 4] = np.nan
    with pytest.raises(ValueError, match="complete"):
        terrain_stack(dems)
    with pytest.raises(ValueError, match="shape"):
        terrain_stack(np.zeros((2, 18, 20)))


def test_the_qpdf_states_of_gibbs_samples_are_the_scalar_states():
    from rstar_exec.learn.precision import state_with_dem, states_with_dems

    rng = np.random.default_rng(3)
    S = rng.normal(size=N_FEATURES)
    dems = rng.normal(0, 0.1, (5, 20, 18))
    one = np.array([state_with_dem(S, d) for d in dems])
    np.testing.assert_allclose(states_with_dems(S, dems), one, rtol=0, atol=1e-12)
    dems[2, 0, 0] = np.nan  # a stack with a missing cell goes DEM by DEM: the same rows
    one = np.array([state_with_dem(S, d) for d in dems])
    np.testing.assert_array_equal(states_with_dems(S, dems), one)
