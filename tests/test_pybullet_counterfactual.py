"""Counterfactual rollouts from a saved plant state (seed 001 Fig. 5's ground truth)."""

from __future__ import annotations

import numpy as np
import pytest

from rstar_exec.feasibility_graph import load_graph
from rstar_exec.learn import counterfactual as cf
from rstar_exec.learn.expert import plan_course
from rstar_exec.learn.reward import load_reward_config
from rstar_exec.sim.pybullet.plant import PybulletPlant
from rstar_exec.sim.scenario import load_scenario

GRAPH = load_graph()
CFG = load_reward_config()


def _fingerprint(pl: PybulletPlant) -> tuple:
    """What a next step depends on, from both sides of the plant."""
    w = pl.world
    full = w.full_state()
    return (
        tuple(full["base"]),
        tuple(full["q"]),
        tuple(full["qd"]),
        tuple(w.integral.tolist()),
        pl.posture,
        pl.steps,
        pl.time_s,
        pl._mode_time_s,
        len(pl._ground),
        len(pl._senses._scans),
        float(pl._rng.random()),  # consumes a draw: compare fingerprints, then restore
        float(pl._senses._rng.random()),
        w.friction,
        w.slope_deg,
    )


def _walked(scenario: str = "test-ditch", steps: int = 2) -> PybulletPlant:
    pl = PybulletPlant(load_scenario(scenario, plant="pybullet"), GRAPH, 0, posture="DRIVE_STANCE")
    for _ in range(steps):
        cf.decide(pl, GRAPH, "DRIVE", CFG)
    return pl


def test_restore_gives_back_every_part_and_rollouts_repeat_bit_for_bit() -> None:
    sc = load_scenario("test-ditch", plant="pybullet")
    plan = plan_course(sc, GRAPH)
    pl = _walked()
    cp = cf.checkpoint(pl)
    before = _fingerprint(pl)
    runs = []
    for horizon in (1, 2, 1):  # the middle rollout moves every part further
        cf.restore(pl, cp)
        r = cf.rollout(pl, GRAPH, "DRIVE", plan, CFG, horizon=horizon)
        runs.append((r, pl.position_m, tuple(pl.world.full_state()["base"]), _fingerprint(pl)))
    cf.restore(pl, cp)
    assert _fingerprint(pl) == before
    cf.release(pl, cp)
    (a, xa, ba, fa), (b, _, _, fb), (c, xc, bc, fc) = runs
    assert len(a.steps) == 1 and len(b.steps) == 2
    assert fb != fa and fa == fc != before
    assert [s.components for s in a.steps] == [s.components for s in c.steps]
    assert (xa, ba) == (xc, bc)
    assert a.discounted_reward == c.discounted_reward
    assert a.permitted == (not a.fault and a.discounted_reward > 0)


@pytest.mark.slow
def test_every_mode_rolls_out_twice_identically_on_rough_ground() -> None:
    sc = load_scenario("test-rock-field", plant="pybullet")
    plan = plan_course(sc, GRAPH)
    pl = _walked("test-rock-field", steps=8)
    cp = cf.checkpoint(pl)
    before = _fingerprint(pl)
    cf.restore(pl, cp)
    for mode in GRAPH.modes:
        seen = []
        for _ in range(2):
            cf.restore(pl, cp)
            r = cf.rollout(pl, GRAPH, mode, plan, CFG, horizon=2)
            seen.append(([s.components for s in r.steps], r.fault, pl.position_m))
        assert seen[0] == seen[1], mode
    cf.restore(pl, cp)
    assert _fingerprint(pl) == before  # the posture too, after every mode
    cf.release(pl, cp)
    assert np.isfinite(pl.position_m)
