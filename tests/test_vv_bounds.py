"""Bound verdicts by hand: holds / violated / demonstrated / not-demonstrated, every kind."""

from __future__ import annotations

import numpy as np

from rstar_exec.policy.factory import PolicySpec
from rstar_exec.sim.noise import NoiseLevel
from vv.bounds import evaluate_bounds
from vv.campaign import Bound, Campaign, Leg, PolicyEntry
from vv.loop import RunMetrics
from vv.summary import ChunkSummary, envelope_lines

NAN = np.nan


def _metrics(final_e, completed, leave, ret, final_d) -> RunMetrics:
    n = len(final_e)
    z = np.zeros(n)
    return RunMetrics(
        runs=np.arange(n),
        final_energy_j=np.array(final_e, dtype=float),
        mobility_energy_j=np.array(final_e, dtype=float),
        final_distance_m=np.array(final_d, dtype=float),
        duration_s=z,
        steps=np.zeros(n, dtype=np.int64),
        switches=np.zeros(n, dtype=np.int64),
        completed=np.array(completed),
        stalled=~np.array(completed),
        fault=np.zeros(n, dtype=np.int64),
        leave_m=np.array(leave, dtype=float),
        return_m=np.array(ret, dtype=float),
        mode_distance_m=np.zeros((n, 4)),
        seen_cost_sum=z,
        seen_costs=np.zeros(n, dtype=np.int64),
    )


def _campaign(bounds: list[Bound]) -> Campaign:
    return Campaign(
        campaign="t",
        reference=[Leg(mode="DRIVE", distance_m=1.0)],
        policies=[
            PolicyEntry(label="a", policy=PolicySpec(name="mab", epsilon=0.1)),
            PolicyEntry(label="b", policy=PolicySpec(name="mab", epsilon=0.1)),
        ],
        noise_levels=[NoiseLevel(name="none"), NoiseLevel(name="loud")],
        runs=3,
        master_seed=1,
        bounds=bounds,
    )


def _summary(cell: int, m: RunMetrics, excess=None) -> ChunkSummary:
    ex = {"env": np.array(excess if excess is not None else [-1.0] * len(m.runs))}
    de = {"env": np.full(len(m.runs), -1.0)}
    g = (np.zeros(2), np.zeros(2))
    out = {"env": np.maximum(ex["env"], de["env"]) > 0}
    return ChunkSummary(cell, m, ex, de, out, g, g)


def test_envelope_lines_by_hand() -> None:
    b = Bound(name="env", kind="envelope", policies=["a"], margin_rel=0.1, margin_j=2.0)
    lower, upper = envelope_lines(b, 12.0, 45.0, np.array([0.0, 1.0, -0.5]))
    assert upper.tolist() == [2.0, 1.1 * 45.0 + 2.0, 2.0]
    assert lower.tolist() == [-2.0, 0.9 * 12.0 - 2.0, 0.9 * 12.0 * -0.5 - 2.0]


def test_verdicts_of_every_kind() -> None:
    bounds = [
        Bound(name="env", kind="envelope", policies=["a"]),
        Bound(
            name="env-fail", kind="envelope", policies=["b"], noise_levels=["loud"], expect="fail"
        ),
        Bound(name="energy", kind="final-energy", policies=["a", "b"], max_j=100.0),
        Bound(name="done", kind="completes", policies=["a"]),
        Bound(name="back", kind="return", policies=["b"], noise_levels=["none"], max_m=1.0),
        Bound(name="left", kind="leaves", policies=["b"], noise_levels=["none"]),
        Bound(name="not-shown", kind="envelope", policies=["a"], expect="fail"),
    ]
    c = _campaign(bounds)
    cells = [(p, n) for p in c.policies for n in c.noise_levels]
    ok = _metrics([10, 20, 30], [True] * 3, [NAN] * 3, [NAN] * 3, [1, 1, 1])
    # b/none: run 0 returned after 0.5 m, run 1 after 1.5 m (late), run 2 never left
    b_none = _metrics([10, 20, 150], [True] * 3, [0.2, 0.3, NAN], [0.7, 1.8, NAN], [1, 2, 1])
    summaries = [
        _summary(0, ok),
        _summary(1, ok),
        _summary(2, b_none),
        _summary(3, ok, excess=[-1.0, 3.5, -2.0]),
    ]
    for i, s in enumerate(summaries):
        s.excess["env-fail"] = s.excess["env"]
        s.deficit["env-fail"] = s.deficit["env"]
        s.excess["not-shown"] = s.excess["env"]
        s.outside["env-fail"] = s.outside["not-shown"] = s.outside["env"]
        s.deficit["not-shown"] = s.deficit["env"]
        assert s.cell == i
    verdict = {r.bound.name: r for r in evaluate_bounds(c, cells, summaries)}
    assert verdict["env"].status == "holds" and len(verdict["env"].cells) == 2
    env_fail = verdict["env-fail"]
    assert env_fail.status == "demonstrated" and env_fail.ok
    assert (
        env_fail.cells[0].violating_runs,
        env_fail.cells[0].worst,
        env_fail.cells[0].worst_run,
    ) == (1, 3.5, 1)
    energy = verdict["energy"]
    assert energy.status == "violated" and not energy.ok
    assert [v.violating_runs for v in energy.cells] == [0, 0, 1, 0]
    assert verdict["done"].status == "holds"
    back = verdict["back"]
    assert back.status == "violated" and back.cells[0].violating_runs == 1
    assert back.cells[0].worst == 1.5 and back.cells[0].worst_run == 1
    assert verdict["left"].status == "violated" and verdict["left"].cells[0].violating_runs == 1
    assert verdict["not-shown"].status == "not-demonstrated" and not verdict["not-shown"].ok


def test_summarise_checks_the_stated_energy_and_samples_the_grid_by_hand() -> None:
    from vv.loop import BatchResult
    from vv.summary import summarise

    m = _metrics([50.0, 20.0], [True, True], [NAN, NAN], [NAN, NAN], [1.0, 0.5])
    d = np.array([[0.0, 0.0], [0.5, 0.25], [1.0, 0.5], [1.0, 0.5]])  # (T, n); last row idle
    e = np.array([[0.0, 0.0], [30.0, 5.0], [50.0, 20.0], [50.0, 20.0]])
    mob = np.array([[0.0, 0.0], [6.0, 5.0], [40.0, 20.0], [40.0, 20.0]])
    total = Bound(name="tot", kind="envelope", policies=["a"], energy="total")
    mobility = Bound(name="mob", kind="envelope", policies=["a"], energy="mobility", margin_j=1.0)
    s = summarise(
        0,
        BatchResult(m, d, e, mob),
        [total, mobility],
        12.0,
        45.0,
        np.array([0.0, 0.5, 1.0]),
        trace_runs=1,
    )
    # total: at d = 0.5, 30 J against 45 x 0.5 = 22.5 J: 7.5 J out; mobility, margin 1 J:
    # run 0 at d = 1 has 40 J against 46 J; run 1 at d = 0.5 has 20 J against 23.5 J
    assert s.excess["tot"].tolist() == [7.5, 0.0]
    assert s.excess["mob"].tolist() == [-1.0, -1.0]
    assert s.deficit["mob"].tolist() == [-1.0, -1.0]  # 12 J/m x d - 1 J stays below both
    # grid: energy when each run first reached 0, 0.5, 1.0 m (run 1 never reaches 1.0)
    assert s.grid_total[0].tolist() == [0.0, 30.0, 50.0]
    assert s.grid_total[1].tolist() == [0.0, 20.0, 50.0]
    assert [t["run"] for t in s.samples] == [0]
    assert s.samples[0]["d"] == [0.0, 0.5, 1.0]  # the idle repeat is dropped
    assert s.worst["total"]["run"] == 0 and s.worst["total"]["value"] == 50.0


def test_noise_free_r_star_on_a_margin_0_envelope_holds_despite_round_off() -> None:
    # R* driving without noise spends 29.6 J/m x d, the envelope's lower line, up to float
    # round-off (1.8e-15 J here): inside the stated tolerance, so the bound holds.
    from vv.campaign import load_campaign
    from vv.runner import run_campaign

    smoke = load_campaign("ci-smoke")
    tight = Bound(
        name="tight", kind="envelope", policies=["rstar"], noise_levels=["none"], margin_j=0.0
    )
    c = smoke.campaign.model_copy(update={"bounds": (tight,)})
    result = run_campaign(smoke.model_copy(update={"campaign": c}), runs=20, workers=1)
    (verdict,) = result.bounds
    worst = verdict.cells[0].worst
    assert worst is not None and 0.0 < worst < 1e-12  # the round-off is really there
    assert verdict.status == "holds" and verdict.cells[0].violating_runs == 0


def test_an_excess_of_a_micro_joule_still_violates() -> None:
    from vv.loop import BatchResult
    from vv.summary import summarise

    m = _metrics([0.0, 0.0, 0.0], [True] * 3, [NAN] * 3, [NAN] * 3, [1.0] * 3)
    d = np.array([[0.0] * 3, [0.5] * 3, [1.0] * 3])
    upper = 45.0 * d  # the envelope's upper line, margin 0
    e = upper.copy()
    e[1, 0] += 1e-6  # run 0: a real excess of 1e-6 J
    e[2, 1] = e[2, 1] * (1.0 + 4e-16)  # run 1: one ulp of round-off
    e[:, 2] = 12.0 * d[:, 2] - 1e-6  # run 2: 1e-6 J under the lower line
    env = Bound(name="env", kind="envelope", policies=["a"], energy="total")
    s = summarise(0, BatchResult(m, d, e, e), [env], 12.0, 45.0, np.array([0.0, 1.0]), 0)
    assert s.outside["env"].tolist() == [True, False, True]
    c = _campaign([env, Bound(name="fe", kind="final-energy", policies=["a"], max_j=45.0)])
    s.metrics.final_energy_j[:] = [45.0 + 1e-6, 45.0 * (1 + 4e-16), 45.0]
    verdict = {
        r.bound.name: r for r in evaluate_bounds(c, [(c.policies[0], c.noise_levels[0])], [s])
    }
    assert verdict["env"].status == "violated" and verdict["env"].cells[0].violating_runs == 2
    assert verdict["fe"].cells[0].violating_runs == 1 and verdict["fe"].cells[0].worst_run == 0
