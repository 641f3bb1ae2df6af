"""The dictionary's R* parameter limits keep the latch property that docs/algorithms.md promises."""

from __future__ import annotations

import pytest

from rstar_exec.dictionary import load_dictionary
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.policy import RStar, RStarConfig


def _alpha_max() -> float:
    arg = load_dictionary().command("RSTAR_SET_PARAMS").args["alpha"]
    return float(arg.max)


@pytest.mark.parametrize("reference", ["DRIVE", "INCHWORM", "SCULL", "WALK"])
def test_in_band_costs_keep_the_latch_at_the_largest_uplinkable_alpha(reference: str) -> None:
    # docs/algorithms.md: under costs within delta of the bounds the reference is kept forever. With
    # alpha > 0.5, q(a') underflows to exactly 0 and a cheaper mode wins the tie (the
    # policy tests pin that); the dictionary's cap is what makes the property hold on board.
    k = load_dictionary().constants
    bounds = load_graph().lower_bounds()
    agent = RStar(
        lower_bounds=bounds,
        reference=reference,
        config=RStarConfig(alpha=_alpha_max(), delta=k.delta, lam=k.lam, rho=k.rho),
    )
    for _ in range(5000):  # far past the ~1,100 steps q(a') needs to reach float resolution
        assert agent.update(bounds[reference] + 0.5 * k.delta) == reference
    assert agent.q[reference] < 0.0


def test_the_cap_is_tighter_than_eq_11() -> None:
    assert 0.0 < _alpha_max() <= 0.5
