"""DEM sense noise (``terrain.dem_noise``): Gaussian height noise and dropped scans.

Fast: the noise function on constructed DEMs, and the scenario loader's refusals.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_pybullet_terrain import SURF  # the one firm-ground block of these tests

from rstar_exec.errors import InputError
from rstar_exec.sim.pybullet.senses import apply_dem_noise
from rstar_exec.sim.scenario import load_scenario
from rstar_exec.sim.terrain_geometry import DemNoiseSpec, TerrainSpec


def spec(**noise: float) -> TerrainSpec:
    return TerrainSpec(x_max_m=6.0, dem_noise=DemNoiseSpec(**noise))  # type: ignore[arg-type]


def dem_with_holes() -> tuple[np.ndarray, np.ndarray]:
    dem = np.linspace(0.0, 0.2, 20 * 18).reshape(20, 18)
    hidden = np.zeros_like(dem, dtype=bool)
    hidden[15:, :] = True
    dem[hidden] = np.nan
    dem[0, 0] = np.nan  # a real hole (no ray hit)
    return dem, hidden


def test_noise_off_leaves_the_dem_untouched() -> None:
    dem, hidden = dem_with_holes()
    out, h = apply_dem_noise(dem, hidden, spec(), 3)
    assert out is dem and h is hidden


def test_height_noise_is_gaussian_on_visible_cells_only_and_seeded() -> None:
    dem, hidden = dem_with_holes()
    sigma = 0.03
    diffs = []
    for step in range(40):
        out, h = apply_dem_noise(dem, hidden, spec(sigma_m=sigma, seed=5), step)
        assert np.array_equal(np.isnan(out), np.isnan(dem))  # holes stay holes, none made
        assert h is hidden
        diffs.append((out - dem)[np.isfinite(dem)])
        again, _ = apply_dem_noise(dem, hidden, spec(sigma_m=sigma, seed=5), step)
        assert np.array_equal(out, again, equal_nan=True)
    d = np.concatenate(diffs)  # 40 x 269 draws
    assert abs(d.mean()) < 4 * sigma / np.sqrt(d.size)
    assert abs(d.std() / sigma - 1.0) < 0.03
    other, _ = apply_dem_noise(dem, hidden, spec(sigma_m=sigma, seed=6), 0)
    first, _ = apply_dem_noise(dem, hidden, spec(sigma_m=sigma, seed=5), 0)
    assert not np.array_equal(other, first, equal_nan=True)


def test_a_dropped_scan_arrives_all_missing_at_the_stated_rate() -> None:
    dem, hidden = dem_with_holes()
    dropped = 0
    n = 2000
    for step in range(n):
        out, h = apply_dem_noise(dem, hidden, spec(drop_probability=0.25, seed=1), step)
        if np.isnan(out).all():
            assert h.all()
            dropped += 1
        else:
            assert np.array_equal(out, dem, equal_nan=True)  # sigma 0: only drops
    # binomial(2000, 0.25): sd 19.4; 5 sd
    assert abs(dropped - 0.25 * n) < 5 * 19.4
    always, h = apply_dem_noise(dem, hidden, spec(drop_probability=1.0), 0)
    assert np.isnan(always).all() and h.all()


@settings(max_examples=30, deadline=None)
@given(
    sigma=st.floats(0.0, 0.5),
    drop=st.floats(0.0, 1.0),
    seed=st.integers(0, 2**32 - 1),
    step=st.integers(0, 10_000),
)
def test_noise_never_fills_a_hole_nor_changes_the_shape(
    sigma: float, drop: float, seed: int, step: int
) -> None:
    dem, hidden = dem_with_holes()
    out, h = apply_dem_noise(
        dem, hidden, spec(sigma_m=sigma, drop_probability=drop, seed=seed), step
    )
    assert out.shape == dem.shape and h.shape == hidden.shape
    assert np.isnan(out[np.isnan(dem)]).all()
    assert (h | ~hidden).all()  # what was hidden stays hidden


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("sigma_m", -0.01),
        ("sigma_m", 0.6),
        ("drop_probability", 1.5),
        ("seed", -1),
        ("drop_probability", ".nan"),
        ("fog", 1),
    ],
)
def test_the_loader_refuses_out_of_bounds_noise_with_its_line(
    tmp_path: Path, field: str, value: object
) -> None:
    path = tmp_path / "noisy.yaml"
    path.write_text(
        f"scenario: noisy\nlength_m: 5.0\n{SURF}terrain:\n  x_max_m: 6.0\n"
        f"  dem_noise:\n    {field}: {value}\n"
    )
    with pytest.raises(InputError) as exc:
        load_scenario(path)
    (d, *_) = exc.value.diagnostics
    assert d.line == 16, d  # the field's own line
    assert any(w in d.message for w in ("dem_noise", field, "finite"))


def test_the_loader_takes_noise_in_bounds(tmp_path: Path) -> None:
    path = tmp_path / "noisy.yaml"
    path.write_text(
        f"scenario: noisy\nlength_m: 5.0\n{SURF}terrain:\n  x_max_m: 6.0\n"
        "  dem_noise: {sigma_m: 0.02, drop_probability: 0.1, seed: 9}\n"
    )
    sc = load_scenario(path)
    assert sc.terrain is not None
    assert sc.terrain.dem_noise == DemNoiseSpec(sigma_m=0.02, drop_probability=0.1, seed=9)
