"""A noise cell must change what the policy sees, on every plant; runs must be distinct worlds.

The PyBullet campaign once had a 5 % multiplicative cell (1.5 J/m on a 29.6 J/m drive cost,
against delta = 5,000 J/m) that changed no decision, on a scenario without plant noise,
so every run and both cells repeated one result.
"""

from __future__ import annotations

import numpy as np
import pytest

from vv.campaign import Leg, load_campaign
from vv.loop import traverse_batch, traverse_scalar
from vv.worlds import shipped_graph

PB = load_campaign("pybullet-slip-rope")
GRAPH = shipped_graph()
ENTRY = PB.campaign.policies[0]
NONE, NOISY = PB.campaign.noise_levels


def test_the_shipped_pybullet_campaign_has_noise_on_the_scale_of_delta_and_noisy_worlds() -> None:
    delta = ENTRY.policy.delta
    assert delta is not None
    assert NONE.components == () or not NONE.components
    assert all(c.kind == "additive" and c.magnitude >= 0.2 * delta for c in NOISY.components)
    noise = PB.scenario.noise
    assert noise.odometry_rel > 0 and noise.energy_rel > 0  # each run its own world
    assert PB.campaign.loop.chunk_runs * 2 <= PB.campaign.runs  # >= 2 tasks for 2 workers


@pytest.mark.parametrize("engine", ["batched", "scalar"])
def test_a_noise_cell_changes_the_costs_r_star_sees_on_the_surrogate(engine: str) -> None:
    runs = range(12)
    go = traverse_batch if engine == "batched" else traverse_scalar
    clean = go(PB.campaign, PB.scenario, GRAPH, ENTRY, NONE, runs)
    noisy = go(PB.campaign, PB.scenario, GRAPH, ENTRY, NOISY, runs)
    clean = clean.metrics if engine == "batched" else clean
    noisy = noisy.metrics if engine == "batched" else noisy
    assert (clean.seen_costs > 0).all() and (noisy.seen_costs > 0).all()
    assert (clean.seen_cost_sum != noisy.seen_cost_sum).all()  # every run, not on average
    assert (clean.switches != noisy.switches).any()  # and it is large enough to change R*
    # and the noise-free runs are distinct worlds (plant noise), not one run repeated
    assert len(set(clean.final_energy_j.tolist())) == len(runs)


def test_a_noise_cell_changes_the_costs_r_star_sees_on_pybullet() -> None:
    pytest.importorskip("pybullet")
    short = PB.campaign.model_copy(update={"reference": (Leg(mode="DRIVE", distance_m=0.25),)})
    runs = range(2)
    clean = traverse_scalar(short, PB.scenario, GRAPH, ENTRY, NONE, runs, "pybullet")
    noisy = traverse_scalar(short, PB.scenario, GRAPH, ENTRY, NOISY, runs, "pybullet")
    assert (clean.seen_costs > 0).all()
    assert (clean.seen_cost_sum != noisy.seen_cost_sum).all()
    assert clean.final_distance_m[0] != clean.final_distance_m[1]  # seeded odometry noise
    assert np.isfinite(noisy.seen_cost_sum).all()
