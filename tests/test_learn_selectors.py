"""The selectors: the perturbed expert never picks a mode the expert marks dangerous."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rstar_exec.dictionary import load_dictionary
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.learn.episode import Decision
from rstar_exec.learn.expert import ExpertPlan, Figures, Piece, plan_course
from rstar_exec.learn.features import zero_observation
from rstar_exec.learn.selectors import ExpertSelector, GreedyQ, PerturbedExpert, RStarSelector
from rstar_exec.sim.scenario import load_scenario

MODES = ("DRIVE", "INCHWORM", "SCULL", "WALK")
OBS = zero_observation("DRIVE", "DRIVE_STANCE")
F0 = Figures(0, 0, 0, 0)


def _at(x: float, cost: float | None = None) -> Decision:
    return Decision(np.zeros(3), 0, OBS, x, cost)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.sets(st.sampled_from(MODES)), min_size=1, max_size=12),
    st.lists(st.floats(-1.0, 5.0), min_size=1, max_size=30),
    st.integers(0, 2**31),
    st.floats(0.0, 1.0),
)
def test_the_perturbed_expert_stays_within_what_the_plan_permits(permits, xs, seed, p):
    pieces = []
    for k, ok in enumerate(permits):
        ordered = tuple(m for m in MODES if m in ok)
        pieces.append(Piece(0.2 * k, 0.2 * (k + 1), F0, ordered, ordered[0] if ordered else "WALK"))
    plan = ExpertPlan("x", MODES, tuple(pieces))
    sel = PerturbedExpert(plan, p, np.random.default_rng(seed))
    for x in xs:
        mode = MODES[sel.choose(_at(x))]
        piece = plan.piece_at(x)
        assert mode == piece.mode or mode in piece.permitted
        assert not plan.dangerous(x, mode) or mode == piece.mode  # only where nothing is safe


def test_p_zero_is_the_expert_and_p_one_takes_the_others_in_turn():
    plan = plan_course(load_scenario("train-shoal"), load_graph())
    expert = ExpertSelector(plan)
    never = PerturbedExpert(plan, 0.0, np.random.default_rng(0))
    assert all(never.choose(_at(x)) == expert.choose(_at(x)) for x in np.linspace(0, 4.4, 23))
    firsts = {
        MODES[PerturbedExpert(plan, 1.0, np.random.default_rng(0), offset=k).choose(_at(0.0))]
        for k in range(3)
    }
    assert firsts == {"INCHWORM", "SCULL", "WALK"}


def test_greedy_q_and_rstar():
    class Q:
        def q(self, S):
            return np.tile([0.0, 2.0, 1.0, 2.0], (len(S), 1))

    assert GreedyQ(Q()).choose(_at(0.0)) == 1  # ties to the lowest index
    r = RStarSelector(load_graph(), load_dictionary())
    assert r.choose(_at(0.0)) == 0  # starts in its reference, DRIVE
    assert r.choose(_at(0.1, 30.0)) in range(4)
