"""Seed 000's table figures on tiny hand-computed episodes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rstar_exec.learn.evaluation import Window, evaluate, run_metrics, spread
from rstar_exec.learn.transitions import EpisodeSteps


def episode(
    selector: str = "AC",
    seed: int = 0,
    *,
    x=(0.1, 0.3, 0.5, 0.7, 0.9),
    duration=(1.0, 2.0, 1.0, 2.0, 1.0),
    modes=("DRIVE", "DRIVE", "", "WALK", "WALK"),
    pitch=(1.0, 2.0, 4.0, 6.0, 100.0),
    fault=None,
    completed: bool = True,
    scenario: str = "step",
) -> EpisodeSteps:
    n = len(x)
    return EpisodeSteps.build(
        scenario,
        seed,
        "autonomous",
        selector,
        completed,
        x_m=x,
        time_s=np.cumsum(duration),
        duration_s=duration,
        energy_j=[10.0, 20.0, 30.0, 40.0, 50.0][:n],
        mode=modes,
        abs_pitch_deg=pitch,
        abs_roll_deg=np.array(pitch) / 2,
        abs_torque_nm=[5.0] * n,
        fault=fault or [""] * n,
    )


W = Window(0.25, 0.65)


def test_the_golden_episode() -> None:
    # i0 = 1 (x 0.3 ≥ 0.25), i1 = 3 (x 0.7 ≥ 0.65); times 1, 3, 4, 6, 7.
    # traversal: 6 − (3 − 2) = 5 s; |pitch|: (2·2 + 4·1 + 6·2) / 5 = 4.0°;
    # energy 20 + 30 + 40 = 90 J; modes DRIVE (arrived in) DRIVE '' WALK: 1 change.
    m = run_metrics(episode(), W)
    assert m.entered and m.crossed and m.completed and m.faults == 0
    assert m.values == {
        "abs_pitch_deg": 4.0,
        "abs_roll_deg": 2.0,
        "traversal_s": 5.0,
        "abs_torque_nm": 5.0,
        "mode_changes": 1.0,
        "energy_j": 90.0,
    }


def test_a_switch_at_the_window_start_counts_for_the_obstacle() -> None:
    m = run_metrics(episode(modes=("DRIVE", "WALK", "WALK", "WALK", "DRIVE")), W)
    assert m.values["mode_changes"] == 1.0  # DRIVE → WALK at step 1; the last step is outside


def test_a_run_that_never_reaches_the_end_has_no_traversal_time() -> None:
    m = run_metrics(
        episode(x=(0.1, 0.3, 0.4, 0.45, 0.45), fault=["", "", "", "", "stuck"], completed=False),
        W,
    )
    assert m.entered and not m.crossed and not m.completed and m.faults == 1
    assert math.isnan(m.values["traversal_s"])
    assert m.values["energy_j"] == 20.0 + 30.0 + 40.0 + 50.0  # steps 1..4


def test_a_run_that_never_reaches_the_obstacle_has_no_figures() -> None:
    m = run_metrics(episode(x=(0.0, 0.1, 0.1, 0.2, 0.2)), W)
    assert not m.entered and all(math.isnan(v) for v in m.values.values())


def test_cells_summarise_seeds_with_mean_and_sample_spread() -> None:
    eps = [
        episode("MC", 0),
        episode("AC", 0),
        episode("AC", 1, duration=(1.0, 4.0, 1.0, 2.0, 1.0)),  # traversal 7 s
        episode("AC", 2, x=(0.1, 0.3, 0.4, 0.5, 0.6), completed=False),  # never crossed
    ]
    ev = evaluate(eps, {"step": W, "unused": Window(0, 1)})
    assert list(ev.windows) == ["step"]
    ac, mc = ev.cells
    assert (ac.selector, mc.selector) == ("AC", "MC")
    assert ac.runs == 3 and ac.completed == 2 and mc.runs == 1
    t = ac.metrics["traversal_s"]
    assert (t.mean, t.n) == (6.0, 2) and t.std == pytest.approx(math.sqrt(2.0))
    assert mc.metrics["traversal_s"].std == 0.0


def test_a_scenario_without_window_is_refused() -> None:
    with pytest.raises(ValueError, match="no obstacle window for scenario.*step"):
        evaluate([episode()], {})
    with pytest.raises(ValueError, match="must be past"):
        Window(1.0, 1.0)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-1e6, 1e6), min_size=1, max_size=20))
def test_spread_is_numpys_mean_and_sample_std(values: list[float]) -> None:
    s = spread([*values, math.nan])
    assert s.n == len(values)
    assert s.mean == pytest.approx(np.mean(values), abs=1e-6)
    assert s.std == pytest.approx(np.std(values, ddof=1) if len(values) > 1 else 0.0, abs=1e-6)
