"""PyBullet terrain, scanner, DEM and proprioception: short real runs on shaped ground."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pybullet as p
import pytest

from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim import dem as demlib
from rstar_exec.sim.observation import CHANNELS
from rstar_exec.sim.pybullet.plant import PybulletPlant
from rstar_exec.sim.pybullet.terrain_body import STATIC_GROUP
from rstar_exec.sim.scenario import load_scenario

GRAPH = load_graph()
FLAT = load_scenario("flat")
DRIVE = GRAPH.mobility_primitive("DRIVE")
SURF = """surfaces:
  firm:
    friction: 0.8
    modes:
      DRIVE: {cost_factor: 1.0, speed_factor: 1.0}
      INCHWORM: {cost_factor: 1.0, speed_factor: 1.0}
      SCULL: {cost_factor: 1.0, speed_factor: 1.0}
      WALK: {cost_factor: 1.0, speed_factor: 1.0}
segments:
  - {from_m: 0.0, surface: firm}
"""


def terrain(tmp: Path, name: str, features: list[str], extra: str = "") -> object:
    body = "".join(f"    - {f}\n" for f in features)
    path = tmp / f"{name}.yaml"
    path.write_text(
        f"scenario: {name}\nlength_m: 5.0\n{SURF}terrain:\n  x_max_m: 6.0\n{extra}"
        f"  features:\n{body}"
    )
    return load_scenario(path)


def plant(scenario, posture: str = "DRIVE_STANCE", seed: int = 0) -> PybulletPlant:
    return PybulletPlant(scenario, GRAPH, seed, posture=posture)


def test_heightfield_matches_the_map_and_is_rebuilt_not_the_robot(tmp_path: Path) -> None:
    flat_before = plant(FLAT).execute(DRIVE)
    sc = terrain(
        tmp_path,
        "hf",
        [
            "{kind: box, at_m: 1.5, length_m: 1.2, width_m: 0.8, height_m: 0.144}",
            "{kind: ditch, at_m: 3.5, width_m: 0.4, depth_m: 0.3}",
            "{kind: mound, at_m: 5.0, radius_m: 0.6, height_m: 0.25}",
        ],
    )
    pl = plant(sc)
    w = pl.world
    robot, digest = w.robot, w.terrain.digest
    h = sc.terrain.height_map()
    rng = np.random.default_rng(1)
    i = rng.integers(1, h.heights.shape[1] - 1, 400)  # inside the map's border
    j = rng.integers(1, h.heights.shape[0] - 1, 400)
    xs, ys = h.x_min + i * h.resolution, h.y_min + j * h.resolution
    fr = np.stack([xs, ys, np.full(400, 3.0)], 1)
    to = fr.copy()
    to[:, 2] = -3.0
    res = p.rayTestBatch(
        fr.tolist(), to.tolist(), collisionFilterMask=STATIC_GROUP, physicsClientId=w.cid
    )
    assert all(r[0] == w.terrain.body for r in res)  # (min + max) / 2 centring handled: z = the map
    assert np.abs(np.array([r[3][2] for r in res]) - h.heights[j, i]).max() < 1e-6
    # another geometry: the terrain body is rebuilt, the robot is the same body
    sc2 = terrain(tmp_path, "hf2", ["{kind: step, at_m: 2.0, height_m: 0.2}"])
    pl2 = plant(sc2)
    assert pl2.world is w and w.robot == robot and w.terrain.digest not in (None, digest)
    fr[:, 0], fr[:, 1] = 3.0, 0.0
    r = p.rayTestBatch(
        fr[:1].tolist(), to[:1].tolist(), collisionFilterMask=STATIC_GROUP, physicsClientId=w.cid
    )[0]
    assert r[3][2] == pytest.approx(0.2, abs=1e-6)
    # back to a plane: old scenarios' figures are bit for bit what they were
    flat_after = plant(FLAT).execute(DRIVE)
    assert flat_after.distance_m == flat_before.distance_m
    assert flat_after.energy_j == flat_before.energy_j
    assert flat_after.observation is not None and flat_after.observation.dem is None


def test_dem_of_a_pallet_equals_its_height(tmp_path: Path) -> None:
    sc = terrain(
        tmp_path, "pallet", ["{kind: box, at_m: 1.2, length_m: 1.2, width_m: 0.8, height_m: 0.144}"]
    )
    out = plant(sc).execute(DRIVE)
    ob = out.observation
    assert ob is not None and ob.dem is not None and ob.dem.shape == demlib.GRID.shape
    # cells wholly on the pallet, in the heading frame (the body moved ~0.1 m)
    x0 = 1.2 - (out.telemetry["position_m"] + 0.04)
    g = demlib.GRID
    lo = g.x0_m + np.arange(g.rows) * g.cell_m
    rows = (lo >= x0 + 0.05) & (lo + g.cell_m <= x0 + 1.2 - 0.05)
    ylo = g.y0_m + np.arange(g.cols) * g.cell_m
    cols = (ylo >= -0.35) & (ylo + g.cell_m <= 0.35)
    on = ob.dem[np.ix_(rows, cols)]
    assert rows.sum() >= 8 and cols.sum() >= 6
    seen = on[np.isfinite(on)]
    assert seen.size >= 0.8 * on.size
    assert np.abs(seen - 0.144).max() < 0.01
    assert np.abs(ob.dem_truth[np.ix_(rows, cols)] - 0.144).max() < 0.01
    # the ground before the pallet reads flat
    before = ob.dem[: max(int((x0 - 0.05 - g.x0_m) / g.cell_m), 1), :]
    assert np.nanmax(np.abs(before)) < 0.01


def test_the_shadow_behind_a_step_down_is_missing_where_the_geometry_says(tmp_path: Path):
    edge, drop = 1.3, 0.6
    sc = terrain(
        tmp_path,
        "shadow",
        [f"{{kind: step, at_m: {edge}, height_m: -{drop}}}"],
        "  scanner: {resolution_deg: 0.75}\n",
    )
    pl = plant(sc)
    out = pl.execute(DRIVE)
    ob = out.observation
    origin, rot = pl._senses._torso_frame()
    sensor = origin + rot @ np.array(sc.terrain.scanner.mount_m)
    body_x = float(pl.world.base_pose()[0][0])
    # a ray grazing the edge meets the lower ground at x_s + (edge - x_s)(H + d) / H; the
    # heightfield's edge is the last upper sample, one grid spacing before at_m
    height = sensor[2]
    corner = edge - sc.terrain.resolution_m
    end = sensor[0] + (corner - sensor[0]) * (height + drop) / height
    g = demlib.GRID
    lo = body_x + g.x0_m + np.arange(g.rows) * g.cell_m  # world x of each row's near edge
    hidden = (lo >= edge + 0.01) & (lo + g.cell_m <= end - 0.03)
    visible = lo >= end + 0.05
    assert hidden.sum() >= 2 and visible.sum() >= 3
    central = slice(3, g.cols - 3)
    assert np.isnan(ob.dem[hidden][:, central]).all()
    beyond = ob.dem[visible][:, central]
    assert np.isfinite(beyond).mean() > 0.9
    assert np.nanmax(np.abs(beyond + drop)) < 0.01  # the lower ground, 0.6 m down
    assert np.isfinite(ob.dem_truth).all()  # the truth has no shadow


def test_synthetic_occlusion_hides_what_it_says(tmp_path: Path) -> None:
    g = demlib.GRID
    rng = np.random.default_rng(0)
    far = demlib.occlusion_mask("far", 0.25, rng)
    assert far[g.rows - 5 :].all() and not far[: g.rows - 5].any()
    assert demlib.occlusion_mask("far", 1.0, rng).all()
    assert not demlib.occlusion_mask("far", 0.0, rng).any()
    r1 = demlib.occlusion_mask("random", 0.3, np.random.default_rng(7))
    r2 = demlib.occlusion_mask("random", 0.3, np.random.default_rng(7))
    assert r1.sum() == round(0.3 * g.rows * g.cols) and np.array_equal(r1, r2)
    assert demlib.occlusion_mask("all", 0.0, rng).all()
    with pytest.raises(ValueError):
        demlib.occlusion_mask("fog", 0.1, rng)
    # on the robot: the hidden cells are missing, the others as scanned without the mask
    feats = ["{kind: box, at_m: 1.2, length_m: 1.2, width_m: 0.8, height_m: 0.144}"]
    clear = plant(terrain(tmp_path, "clear", feats)).execute(DRIVE).observation
    occl = terrain(tmp_path, "occl", feats, "  occlusion: {kind: far, fraction: 0.25}\n")
    masked = plant(occl).execute(DRIVE).observation
    assert masked.dem_hidden.sum() == 5 * g.cols
    assert np.isnan(masked.dem[masked.dem_hidden]).all()
    keep = ~masked.dem_hidden
    assert np.array_equal(np.isnan(masked.dem[keep]), np.isnan(clear.dem[keep]))
    # two plants on terrain start from a reset, not a restore: equal within a millimetre
    assert np.nanmax(np.abs(masked.dem[keep] - clear.dem[keep])) < 1e-3


def _place_on(pl: PybulletPlant, x: float, z: float, pitch: float, roll: float) -> None:
    state = pl.world.full_state()
    orn = p.getQuaternionFromEuler((roll, -pitch, 0.0))  # PyBullet pitch is nose-down
    state["base"][0:3] = [x, 0.0, z]
    state["base"][3:7] = list(orn)
    state["base"][7:13] = [0.0] * 6
    pl.world.set_full_state(state)


def test_proprioception_reads_the_tilt_of_a_known_ramp_and_side_slope(tmp_path: Path) -> None:
    deg = 8.0
    t = math.tan(math.radians(deg))
    ramp = terrain(
        tmp_path, "ramp", [f"{{kind: ramp, at_m: 1.0, length_m: 4.5, angle_deg: {deg}}}"]
    )
    pl = plant(ramp)
    stance = pl.world.base_pose()[0][2]
    _place_on(
        pl,
        3.0,
        (3.0 - 1.0) * t + stance / math.cos(math.radians(deg)) + 0.01,
        math.radians(deg),
        0.0,
    )
    ob = pl.execute(DRIVE).observation
    pitch, roll = ob.channel("pitch_rad"), ob.channel("roll_rad")
    assert ob.names == CHANNELS and len(pitch) >= 20  # a 10 Hz trace over ~2 s
    assert np.mean(pitch[5:]) == pytest.approx(math.radians(deg), abs=math.radians(1.0))
    assert abs(np.mean(roll[5:])) < math.radians(1.0)
    side = terrain(
        tmp_path,
        "side",
        [f"{{kind: side-slope, at_m: 1.0, length_m: 4.5, angle_deg: {deg}, transition_m: 0.2}}"],
        "  imu_noise_rad: 0.002\n",
    )
    pl = plant(side)
    _place_on(pl, 3.0, stance / math.cos(math.radians(deg)) + 0.01, 0.0, math.radians(deg))
    ob = pl.execute(DRIVE).observation
    assert np.mean(ob.channel("roll_rad")[5:]) == pytest.approx(math.radians(deg), abs=0.02)
    assert np.std(np.diff(ob.channel("roll_rad")[5:])) > 0.001  # the IMU noise is there
    s = pl.execute(DRIVE).telemetry
    assert s["obs_speed_cmd_mps_mean"] == pytest.approx(DRIVE.distance_m / DRIVE.duration_s)
    assert s["obs_limb_torque_nm_max_FR"] >= s["obs_limb_torque_nm_mean_FR"] > 0.0
    assert 0.0 < s["obs_dem_coverage"] <= 1.0


def test_surrogate_cannot_see() -> None:
    from rstar_exec.sim.plants import make_plant

    out = make_plant("surrogate", FLAT, GRAPH, 0, posture="DRIVE_STANCE").execute(DRIVE)
    assert out.observation is None
