"""Terrain sections: height-map composition by hand, located refusals, hostile height files."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rstar_exec.errors import InputError
from rstar_exec.sim.scenario import (
    TEST_OBSTACLES,
    TRAINING_OBSTACLES,
    load_scenario,
    shipped_scenarios,
)
from rstar_exec.sim.terrain import resolve

HEAD = """scenario: {name}
length_m: 5.0
surfaces:
  firm:
    friction: 0.8
    modes: &m
      DRIVE: {{cost_factor: 1.0, speed_factor: 1.0}}
      INCHWORM: {{cost_factor: 1.0, speed_factor: 1.0}}
      SCULL: {{cost_factor: 1.0, speed_factor: 1.0}}
      WALK: {{cost_factor: 1.0, speed_factor: 1.0}}
  wood:
    friction: 0.5
    modes:
      DRIVE: {{cost_factor: 1.0, speed_factor: 1.0}}
      INCHWORM: {{cost_factor: 1.0, speed_factor: 1.0}}
      SCULL: {{cost_factor: 1.0, speed_factor: 1.0}}
      WALK: {{cost_factor: 1.0, speed_factor: 1.0}}
segments:
  - {{from_m: 0.0, surface: firm}}
terrain:
  resolution_m: {res}
  x_max_m: 6.0
  features:
"""
FEATURE_LINE = HEAD.count("\n") + 1


def write(tmp: Path, features: list[str], name: str = "t", res: float = 0.02) -> Path:
    text = HEAD.format(name=name, res=res).replace("modes: &m", "modes:")
    body = "".join(f"    - {f}\n" for f in features) or "    []\n"
    path = tmp / f"{name}.yaml"
    path.write_text(text + body)
    return path


def hmap_of(tmp: Path, features: list[str], res: float = 0.02):
    return load_scenario(write(tmp, features, res=res)).terrain.height_map()


def refused(path: Path) -> list[str]:
    with pytest.raises(InputError) as ei:
        load_scenario(path)
    return [d.format() for d in ei.value.diagnostics]


def test_old_scenarios_have_no_terrain_and_unchanged_tables() -> None:
    from rstar_exec.feasibility_graph import load_graph

    graph = load_graph()
    for name in shipped_scenarios():
        sc = load_scenario(name)
        if sc.terrain is not None:
            continue
        assert "terrain" not in sc.model_dump(exclude_none=True)
        tables = resolve(sc, graph)
        assert tables.cost_j_per_m.shape == (len(sc.segments), 4)


def test_box_is_a_pallet_with_its_surface(tmp_path: Path) -> None:
    h = hmap_of(
        tmp_path,
        [
            "{kind: box, at_m: 1.0, y_m: 0.2, length_m: 1.2, width_m: 0.8, "
            "height_m: 0.144, surface: wood}"
        ],
    )
    assert h.height_at(1.6, 0.2) == pytest.approx(0.144)
    assert h.height_at(2.19, 0.59) == pytest.approx(0.144)
    assert h.height_at(2.21, 0.2) == 0.0 and h.height_at(1.6, 0.63) == 0.0
    assert h.height_at(0.98, 0.2) == 0.0
    assert h.surface_at(1.6, 0.2) == "wood" and h.surface_at(3.0, 0.0) is None
    # footprint area at 2 cm: 60 x 40 samples
    assert int((h.heights > 0).sum()) == 60 * 40


def test_stairs_step_ramp_ditch_by_hand(tmp_path: Path) -> None:
    h = hmap_of(tmp_path, ["{kind: stairs, at_m: 1.0, count: 3, rise_m: 0.1, run_m: 0.3}"])
    for x, z in ((0.98, 0.0), (1.0, 0.1), (1.28, 0.1), (1.3, 0.2), (1.6, 0.3), (5.0, 0.3)):
        assert h.height_at(x, 0.0) == pytest.approx(z), x
    h = hmap_of(tmp_path, ["{kind: ramp, at_m: 1.0, length_m: 2.0, angle_deg: 10.0}"])
    assert h.height_at(2.0, 0.0) == pytest.approx(math.tan(math.radians(10)))
    assert h.height_at(4.0, 1.0) == pytest.approx(2 * math.tan(math.radians(10)))
    h = hmap_of(tmp_path, ["{kind: step, at_m: 2.0, height_m: -0.25}"])
    assert h.height_at(1.98, 0.0) == 0.0 and h.height_at(2.0, 0.0) == -0.25
    h = hmap_of(tmp_path, ["{kind: ditch, at_m: 2.0, width_m: 0.5, depth_m: 0.3}"])
    assert h.height_at(2.2, -1.0) == -0.3 and h.height_at(2.5, 0.0) == 0.0


def test_log_mound_side_slope_by_hand(tmp_path: Path) -> None:
    h = hmap_of(tmp_path, ["{kind: log, at_m: 2.0, diameter_m: 0.3}"])
    assert h.height_at(2.0, 0.7) == pytest.approx(0.3)
    assert h.height_at(2.1, 0.0) == pytest.approx(0.15 + math.sqrt(0.15**2 - 0.1**2))
    assert h.height_at(2.2, 0.0) == 0.0
    h = hmap_of(tmp_path, ["{kind: mound, at_m: 3.0, y_m: 0.4, radius_m: 0.6, height_m: 0.2}"])
    assert h.height_at(3.0, 0.4) == pytest.approx(0.2)
    assert h.height_at(3.3, 0.4) == pytest.approx(0.1)  # the cosine bell's half-way
    assert h.height_at(3.0, -0.3) == 0.0
    h = hmap_of(
        tmp_path,
        ["{kind: side-slope, at_m: 1.0, length_m: 2.0, angle_deg: 15.0, transition_m: 0.5}"],
    )
    t15 = math.tan(math.radians(15))
    assert h.height_at(2.0, 1.0) == pytest.approx(t15)
    assert h.height_at(2.0, -1.0) == pytest.approx(-t15)
    assert h.height_at(1.24, 1.0) == pytest.approx(0.48 * t15)  # half-blended
    assert h.height_at(3.2, 1.0) == 0.0


def test_rubble_is_seeded_and_bounded(tmp_path: Path) -> None:
    rock = (
        "{kind: rubble, at_m: 1.5, length_m: 2.0, width_m: 1.0, density_per_m2: 8, "
        "size_min_m: 0.1, size_max_m: 0.3, seed: SEED}"
    )
    a = hmap_of(tmp_path, [rock.replace("SEED", "4")]).heights
    b = hmap_of(tmp_path, [rock.replace("SEED", "4")]).heights
    c = hmap_of(tmp_path, [rock.replace("SEED", "5")]).heights
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert 0.05 <= a.max() <= 0.15 + 1e-12 and a.min() == 0.0
    h = hmap_of(tmp_path, [rock.replace("SEED", "4")])
    x = h.x_min + np.arange(h.heights.shape[1]) * h.resolution
    y = h.y_min + np.arange(h.heights.shape[0]) * h.resolution
    inside = (x[None, :] >= 1.5) & (x[None, :] <= 3.5) & (np.abs(y[:, None]) <= 0.5)
    assert (h.heights[~inside] == 0).all()


def test_dem_file_npy_and_csv_placed_at_their_origin(tmp_path: Path) -> None:
    grid = np.arange(12, dtype=float).reshape(3, 4) / 100.0  # rows y, columns x
    np.save(tmp_path / "g.npy", grid)
    (tmp_path / "g.csv").write_text("\n".join(",".join(str(v) for v in r) for r in grid))
    for name in ("g.npy", "g.csv"):
        h = hmap_of(
            tmp_path,
            [f"{{kind: dem, path: {name}, resolution_m: 0.1, origin_x_m: 2.0, origin_y_m: -0.1}}"],
        )
        assert h.height_at(2.0, -0.1) == pytest.approx(0.0)
        assert h.height_at(2.3, -0.1) == pytest.approx(0.03)
        assert h.height_at(2.3, 0.1) == pytest.approx(0.11)
        assert h.height_at(2.5, 0.0) == 0.0


@pytest.mark.parametrize(
    ("feature", "rule"),
    [
        ("{kind: box, at_m: 0.5, length_m: 1.0, width_m: 0.5, height_m: 0.1}", "terrain-outside"),
        ("{kind: box, at_m: 5.5, length_m: 1.0, width_m: 0.5, height_m: 0.1}", "terrain-outside"),
        (
            "{kind: box, at_m: 2.0, y_m: 1.4, length_m: 1.0, width_m: 0.5, height_m: 0.1}",
            "terrain-outside",
        ),
        ("{kind: step, at_m: 2.0, height_m: 0.1, surface: ice}", "scenario-unknown-surface"),
        ("{kind: stairs, at_m: 2.0, count: 60, rise_m: 0.1, run_m: 0.3}", "scenario-schema"),
        ("{kind: box, at_m: 2.0, length_m: 1.0, width_m: 0.5, height_m: 2.5}", "scenario-schema"),
        ("{kind: step, at_m: 2.0, height_m: .nan}", "yaml"),
        ("{kind: cliff, at_m: 2.0}", "scenario-schema"),
        (
            "{kind: rubble, at_m: 2.0, length_m: 1.0, density_per_m2: 5, size_min_m: 0.3, "
            "size_max_m: 0.1}",
            "terrain-feature",
        ),
        (
            "{kind: step, at_m: 2.0, height_m: 1.5}\n    - {kind: step, at_m: 3.0, height_m: 1.0}",
            "terrain-height",
        ),
    ],
)
def test_bad_features_are_refused_at_their_line(tmp_path: Path, feature: str, rule: str) -> None:
    path = write(tmp_path, [feature])
    out = refused(path)
    assert any(rule in d for d in out), out
    line = out[0].split(":")[1]
    assert int(line) >= 24  # located in the features list, not at the top of the file


def test_too_many_cells_is_refused(tmp_path: Path) -> None:
    path = write(tmp_path, [], res=0.02)
    path.write_text(path.read_text().replace("x_max_m: 6.0", "x_max_m: 900.0"))
    assert any("terrain-too-large" in d for d in refused(path))


def test_terrain_refuses_a_sloped_segment(tmp_path: Path) -> None:
    path = write(tmp_path, [])
    path.write_text(path.read_text().replace("surface: firm}", "surface: firm, slope_deg: 5}"))
    assert any("terrain-slope-conflict" in d for d in refused(path))


def _dem(tmp: Path, name: str) -> Path:
    return write(
        tmp, [f"{{kind: dem, path: {name}, resolution_m: 0.1, origin_x_m: 2.0, origin_y_m: 0.0}}"]
    )


def test_hostile_height_files_are_refused(tmp_path: Path) -> None:
    cases: dict[str, str] = {}
    # a pickled object array: refused before numpy could unpickle anything
    np.save(
        tmp_path / "obj.npy", np.array([[{"a": 1}, 2], [3, 4]], dtype=object), allow_pickle=True
    )
    cases["obj.npy"] = "dem-format"
    # a header that promises more than the file holds (a huge allocation if trusted)
    good = tmp_path / "lie.npy"
    np.save(good, np.zeros((2, 2)))
    raw = good.read_bytes().replace(b"(2, 2)", b"(9999, 99)")
    good.write_bytes(raw)
    cases["lie.npy"] = "dem-"
    (tmp_path / "nan.csv").write_text("0,0\n0,nan\n")
    cases["nan.csv"] = "dem-values"
    (tmp_path / "tall.csv").write_text("0,0\n0,5.0\n")
    cases["tall.csv"] = "dem-values"
    (tmp_path / "ragged.csv").write_text("0,0,0\n0,0\n")
    cases["ragged.csv"] = "dem-format"
    (tmp_path / "text.csv").write_text("a,b\nc,d\n")
    cases["text.csv"] = "dem-format"
    (tmp_path / "bin.csv").write_bytes(b"\xff\xfe\x00\x01")
    cases["bin.csv"] = "dem-format"
    (tmp_path / "one.npy").write_bytes(b"")
    cases["one.npy"] = "dem-format"
    (tmp_path / "d.npy").mkdir()
    cases["d.npy"] = "dem-unreadable"
    os.mkfifo(tmp_path / "fifo.csv")  # would block a plain open(): refused without reading
    cases["fifo.csv"] = "dem-unreadable"
    (tmp_path / "zero.npy").symlink_to("/dev/zero")  # endless: refused, not read
    cases["zero.npy"] = "dem-unreadable"
    with open(tmp_path / "huge.csv", "wb") as fh:
        fh.truncate(17 * 1024 * 1024)  # sparse: costs no disk
    cases["huge.csv"] = "dem-too-large"
    cases["missing.csv"] = "dem-unreadable"
    (tmp_path / "x.txt").write_text("0,0\n0,0\n")
    cases["x.txt"] = "dem-format"
    for name, rule in cases.items():
        out = refused(_dem(tmp_path, name))
        assert len(out) == 1 and rule in out[0] and f":{FEATURE_LINE}:" in out[0], (name, out)


def test_cli_refuses_a_bad_terrain_with_exit_1_and_writes_nothing(tmp_path: Path) -> None:
    sc = write(tmp_path, ["{kind: box, at_m: 0.2, length_m: 1.0, width_m: 0.5, height_m: 0.1}"])
    out = tmp_path / "out"
    seq = Path(__file__).parents[1] / "sequences" / "sol-0001-drive.yaml"
    r = subprocess.run(
        [
            str(Path(sys.executable).with_name("rstar")),
            "uplink",
            str(seq),
            "--scenario",
            str(sc),
            "--out",
            str(out),
            "--no-plot",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 1, r.stderr
    assert "terrain-outside" in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()


@settings(max_examples=25, deadline=None)
@given(
    at=st.floats(0.8, 4.0),
    length=st.floats(0.05, 1.5),
    width=st.floats(0.05, 2.0),
    height=st.floats(0.01, 1.0),
)
def test_box_volume_matches_its_footprint(at: float, length: float, width: float, height: float):
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        f = (
            f"{{kind: box, at_m: {at!r}, length_m: {length!r}, "
            f"width_m: {width!r}, height_m: {height!r}}}"
        )
        try:
            h = hmap_of(Path(d), [f], res=0.05)
        except InputError:
            assert at + length > 6.0 or width / 2 > 1.5
            return
    vol = float(h.heights.sum()) * h.resolution**2
    # a half-open sample footprint: within one sample row/column of the true area
    err = (length + width + 2 * h.resolution) * h.resolution * height
    assert abs(vol - length * width * height) <= err + 1e-9


def test_shipped_training_and_test_obstacles_share_no_feature_kind() -> None:
    train = {n for n in shipped_scenarios() if n.startswith("train-")}
    test = {n for n in shipped_scenarios() if n.startswith("test-")}
    assert train == set(TRAINING_OBSTACLES)
    assert train == {"train-pallet", "train-pallet-stairs", "train-shoal"}
    assert (
        test
        == {
            "test-logs",
            "test-rock-field",
            "test-mound-side-slope",
            "test-ditch",
            "test-parallel-logs",
        }
        == set(TEST_OBSTACLES)
    )

    def kinds(names: set[str]) -> set[str]:
        return {f.kind for n in names for f in load_scenario(n).terrain.features}

    assert kinds(train) & kinds(test) == set()
    stairs = load_scenario("train-pallet-stairs").terrain.height_map()
    assert stairs.height_at(3.5, 0.0) == pytest.approx(3 * 0.144)
    logs = load_scenario("test-parallel-logs").terrain.features
    assert logs[1].at_m - logs[0].at_m == pytest.approx(0.926 + 0.24, abs=0.01)


def test_observation_summaries_are_frozen_values() -> None:
    from rstar_exec.dictionary import load_dictionary
    from rstar_exec.sim.observation import CHANNELS, Observation, summary_channels

    trace = np.arange(3 * len(CHANNELS), dtype=float).reshape(3, len(CHANNELS))
    ob = Observation.build(
        np.array([0.0, 0.1, 0.2]), trace, mode="DRIVE", posture="DRIVE_STANCE", time_in_mode_s=2.0
    )
    s = ob.summary()
    assert s["obs_pitch_rad_mean"] == trace[:, 0].mean() and s["obs_pitch_rad_max"] == trace[2, 0]
    assert s["obs_wheel_torque_nm_max_FL"] == trace[2, -1]
    assert "obs_dem_coverage" not in s  # no scanner, no coverage
    with pytest.raises(ValueError):
        ob.trace[0, 0] = 1.0  # read-only
    again = Observation.build(
        np.array([0.0, 0.1, 0.2]), trace, mode="DRIVE", posture="DRIVE_STANCE", time_in_mode_s=2.0
    )
    assert ob == again and ob != Observation.build(
        np.zeros(3), trace, mode="DRIVE", posture="DRIVE_STANCE", time_in_mode_s=2.0
    )
    # every summary channel is declared in the dictionary (telemetry needs declared names)
    assert set(summary_channels()) <= set(load_dictionary().telemetry)


def test_shipped_terrain_maps_reach_past_what_the_robot_senses_at_its_goal() -> None:
    # at the goal the body centre is near length_m (the odometer starts at x = 0; a gait's
    # last unit step and stance can carry it up to ~1 m further: the inch-worm's front
    # wheels reached 6.25 m on a 4.5 m course); the DEM reaches GRID.x0_m + rows * cell_m
    # ahead of it. A map that ended sooner would show the robot its own edge (a drop to
    # the plane below) as the last obstacle of the course.
    from rstar_exec.sim.dem import GRID

    reach = GRID.x0_m + GRID.rows * GRID.cell_m
    checked = 0
    for name in shipped_scenarios():
        sc = load_scenario(name)
        if sc.terrain is None:
            continue
        checked += 1
        assert sc.terrain.x_max_m >= sc.length_m + reach + 1.0, name
    assert checked >= 8
