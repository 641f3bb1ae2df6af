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


def test_restore_puts_back_both_the_world_and_the_python_side() -> None:
    pl = _walked()
    cp = cf.checkpoint(pl)
    before = _fingerprint(pl)
    cf.restore(pl, cp)
    cf.decide(pl, GRAPH, "SCULL", CFG)  # a transition and a step: every part moves
    assert _fingerprint(pl) != before
    cf.restore(pl, cp)
    assert _fingerprint(pl) == before
    cf.release(pl, cp)


def test_two_rollouts_from_one_state_agree_bit_for_bit_with_another_between() -> None:
    sc = load_scenario("test-ditch", plant="pybullet")
    plan = plan_course(sc, GRAPH)
    pl = _walked()
    cp = cf.checkpoint(pl)
    runs = []
    for mode in ("DRIVE", "SCULL", "DRIVE"):
        cf.restore(pl, cp)
        r = cf.rollout(pl, GRAPH, mode, plan, CFG, horizon=1)
        runs.append((r, pl.position_m, tuple(pl.world.full_state()["base"])))
    cf.release(pl, cp)
    (a, xa, ba), (b, _, _), (c, xc, bc) = runs
    assert a.steps and c.steps
    assert [s.components for s in a.steps] == [s.components for s in c.steps]
    assert (xa, ba) == (xc, bc)
    assert a.discounted_reward == c.discounted_reward
    assert b.steps[0].components != a.steps[0].components  # the other mode did differ
    assert a.permitted == (not a.fault and a.discounted_reward > 0)


@pytest.mark.slow
def test_every_mode_rolls_out_twice_identically_on_rough_ground() -> None:
    sc = load_scenario("test-rock-field", plant="pybullet")
    plan = plan_course(sc, GRAPH)
    pl = _walked("test-rock-field", steps=8)
    cp = cf.checkpoint(pl)
    for mode in GRAPH.modes:
        seen = []
        for _ in range(2):
            cf.restore(pl, cp)
            r = cf.rollout(pl, GRAPH, mode, plan, CFG, horizon=2)
            seen.append(([s.components for s in r.steps], r.fault, pl.position_m))
        assert seen[0] == seen[1], mode
    cf.release(pl, cp)
    assert np.isfinite(pl.position_m)
