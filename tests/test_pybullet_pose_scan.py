"""Scans from placed poses (seed 001's DEM corpus): the real scanner sees the height map."""

from __future__ import annotations

import numpy as np

from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.pybullet.plant import PybulletPlant
from rstar_exec.sim.pybullet.pose_scan import scan_course
from rstar_exec.sim.scenario import load_scenario


def test_placed_scans_of_the_pallet_match_the_height_map_and_remember_four_scans():
    graph = load_graph()
    prim = graph.mobility_primitive("DRIVE")
    q0 = np.array(graph.postures[prim.from_posture].joints)
    plant = PybulletPlant(load_scenario("train-pallet"), graph, 0, posture=prim.from_posture)
    poses = [(0.1 * k, 0.0, 0.0) for k in range(6)]
    out = scan_course(plant, q0, poses)
    first, last = out[0], out[-1]
    assert abs(first.pitch_deg) < 1e-6 and abs(first.roll_deg) < 1e-6  # flat start
    coverage = [float((~np.isnan(s.dem)).mean()) for s in out]
    assert 0.7 < coverage[0] < coverage[3] and min(coverage[3:]) > 0.85  # four scans kept
    for s in out:
        seen = ~np.isnan(s.dem)
        # the scanned cells are the map's heights, but at the pallet's edges (shadows, ramps)
        err = np.abs(s.dem[seen] - s.truth_max[seen])
        assert err.mean() < 0.01 and np.median(err) < 0.001
    # the pallet (0.144 m, under the left track from 1.5 m) is in view from x = 0.5 m on
    assert np.nanmax(last.dem[:, 12:]) > 0.12 and np.nanmax(last.dem[:, :6]) < 0.02
    # memory: the near rows, out of the scanner's view now, come from the earlier scans
    assert np.isnan(first.dem[0]).sum() > np.isnan(out[3].dem[0]).sum()
