"""The Monte-Carlo runner: batched == scalar, chunking, workers, Dask, reports, the claim."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rstar_exec.policy.factory import PolicySpec
from rstar_exec.sim.noise import NoiseLevel
from rstar_exec.sim.scenario import load_scenario
from vv.campaign import Leg, PolicyEntry, load_campaign
from vv.loop import RunMetrics, traverse_batch, traverse_scalar
from vv.report import build_report, write_report
from vv.runner import run_campaign
from vv.worlds import shipped_graph

RSTAR = str(Path(os.environ.get("VIRTUAL_ENV", "/work/venv")) / "bin" / "rstar")
GRAPH = shipped_graph()
SMOKE = load_campaign("ci-smoke")

POLICIES = [
    PolicySpec(name="rstar", alpha=0.1, delta=3.0, lam=5.0, rho=0.05),
    PolicySpec(name="epsilon-rstar", alpha=0.2, delta=3.0, lam=5.0, rho=0.05, epsilon=0.1),
    PolicySpec(name="mab", epsilon=0.0),
    PolicySpec(name="mab-nonstationary", epsilon=0.1, alpha=0.2),
]
LEVELS = [
    NoiseLevel(name="none"),
    NoiseLevel(
        name="mix",
        components=[
            {"kind": "additive", "magnitude": 20.0},
            {"kind": "multiplicative", "magnitude": 0.2},
            {"kind": "outliers", "magnitude": 30.0, "rate": 0.1},
            {"kind": "dropout", "magnitude": 0.2},
            {"kind": "drift", "magnitude": 1.5},
        ],
    ),
]


def _same(a: RunMetrics, b: RunMetrics) -> None:
    for name in RunMetrics.__dataclass_fields__:
        assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name


@pytest.mark.parametrize("scenario", ["flat", "slip-rope-noisy", "mixed-terrain"])
@pytest.mark.parametrize("spec", POLICIES, ids=lambda s: s.name)
def test_batched_loop_equals_the_plain_scalar_loop(scenario: str, spec: PolicySpec) -> None:
    campaign = SMOKE.campaign
    if scenario != "flat":
        campaign = campaign.model_copy(
            update={
                "reference": (
                    Leg(mode="DRIVE", distance_m=2.5),
                    Leg(mode="INCHWORM", distance_m=1.0),
                    Leg(mode="DRIVE", distance_m=4.0),
                )
            }
        )
    sc = load_scenario(scenario)
    entry = PolicyEntry(label="p", policy=spec)
    for level in LEVELS:
        runs = range(7, 19)
        batch = traverse_batch(campaign, sc, GRAPH, entry, level, runs).metrics
        _same(batch, traverse_scalar(campaign, sc, GRAPH, entry, level, runs))
        assert batch.completed.all()


def test_dropout_everywhere_leaves_the_policy_untouched() -> None:
    # no measurement ever: R* is never updated, so it keeps every reference mode
    level = NoiseLevel(
        name="blind",
        components=[
            {"kind": "additive", "magnitude": 500.0},
            {"kind": "dropout", "magnitude": 1.0},
        ],
    )
    entry = PolicyEntry(label="r", policy=POLICIES[0])
    m = traverse_batch(SMOKE.campaign, SMOKE.scenario, GRAPH, entry, level, range(20)).metrics
    assert m.completed.all() and (m.switches == 0).all() and np.isnan(m.leave_m).all()
    assert (m.mode_distance_m[:, 2:] == 0).all()


def test_r_star_without_noise_follows_its_reference_exactly() -> None:
    entry = PolicyEntry(label="r", policy=POLICIES[0])
    m = traverse_batch(
        SMOKE.campaign, SMOKE.scenario, GRAPH, entry, NoiseLevel(name="none"), range(5)
    ).metrics
    # only the reference's own 9 transitions (5 to inch-worm at 2190 J, 4 back at 1620 J),
    # the rest at the graph's cost levels: 30.8 J/m driving, 2640 J/m inch-worming, nothing else
    assert m.final_energy_j - m.mobility_energy_j == pytest.approx(
        np.full(5, 5 * 2190.0 + 4 * 1620.0)
    )
    drive, inch = m.mode_distance_m[:, 0], m.mode_distance_m[:, 1]
    assert m.mobility_energy_j == pytest.approx(30.8 * drive + 2640 * inch)
    assert (m.mode_distance_m[:, 2:] == 0).all() and (m.switches == 0).all()
    assert inch == pytest.approx(np.full(5, 5 * 0.6))  # each 0.5 m leg: three 0.2 m steps
    assert ((drive > 3.5 - 1e-9) & (drive < 3.5 + 5 * 0.1)).all()


def test_results_do_not_depend_on_chunking_or_workers() -> None:
    a = run_campaign(SMOKE, runs=40, workers=1)
    other = SMOKE.model_copy(
        update={
            "campaign": SMOKE.campaign.model_copy(
                update={"loop": SMOKE.campaign.loop.model_copy(update={"chunk_runs": 7})}
            )
        }
    )
    b = run_campaign(other, runs=40, workers=2)
    ra, rb = build_report(a), build_report(b)
    ra.pop("loop"), rb.pop("loop")
    assert ra == rb


def test_seeded_campaign_writes_the_same_report_twice(tmp_path: Path) -> None:
    for out in ("a", "b"):
        proc = subprocess.run(
            [
                RSTAR,
                "vv",
                "run",
                "ci-smoke",
                "--runs",
                "60",
                "--workers",
                "1",
                "--quiet",
                "--out",
                str(tmp_path / out),
            ],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert proc.returncode == 0, proc.stderr
    one, two = (
        (tmp_path / "a" / "report.json").read_bytes(),
        (tmp_path / "b" / "report.json").read_bytes(),
    )
    assert one == two
    names = {p.name for p in (tmp_path / "a").iterdir()}
    assert {
        "report.json",
        "report.html",
        "energy_vs_distance_mobility.png",
        "final_energy.png",
        "mode_switches.png",
        "bounds.png",
    } <= names
    page = (tmp_path / "a" / "report.html").read_text()
    assert page.count("data:image/png;base64,") == len([n for n in names if n.endswith(".png")])
    assert "src='http" not in page and 'src="http' not in page


def test_ci_smoke_bounds_hold_for_r_star_and_are_shown_to_fail_for_mab(tmp_path: Path) -> None:
    result = run_campaign(SMOKE, workers=1)
    status = {b.bound.name: b.status for b in result.bounds}
    assert status == {
        "rstar-inside-envelope": "holds",
        "rstar-completes": "holds",
        "mab-inside-envelope-without-noise": "holds",
        "mab-leaves-envelope-under-noise": "demonstrated",
    }
    assert result.passed
    rep = build_report(result)
    mab_noisy = next(c for c in rep["cells"] if c["policy"] == "mab" and c["noise"] != "none")
    rstar_noisy = next(c for c in rep["cells"] if c["policy"] == "rstar" and c["noise"] != "none")
    assert mab_noisy["mobility_energy_j"]["max"] > rstar_noisy["mobility_energy_j"]["max"]
    write_report(result, tmp_path / "out")
    assert json.loads((tmp_path / "out" / "report.json").read_text())["passed"] is True


def test_a_violated_bound_exits_1(tmp_path: Path) -> None:
    text = (Path(SMOKE.path)).read_text().replace("expect: fail", "expect: hold")
    p = tmp_path / "strict.yaml"
    p.write_text(text)
    proc = subprocess.run(
        [
            RSTAR,
            "vv",
            "run",
            str(p),
            "--runs",
            "60",
            "--workers",
            "1",
            "--quiet",
            "--out",
            str(tmp_path / "out"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 1, proc.stderr
    assert "violated  mab-leaves-envelope-under-noise" in proc.stdout
    assert json.loads((tmp_path / "out" / "report.json").read_text())["passed"] is False


NOISE_COMPONENT = st.one_of(
    st.builds(lambda m: {"kind": "additive", "magnitude": m}, st.floats(0.0, 60.0)),
    st.builds(lambda m: {"kind": "multiplicative", "magnitude": m}, st.floats(0.0, 1.0)),
    st.builds(
        lambda m, r: {"kind": "outliers", "magnitude": m, "rate": r},
        st.floats(0.0, 100.0),
        st.floats(0.0, 0.5),
    ),
    st.builds(lambda m: {"kind": "dropout", "magnitude": m}, st.floats(0.0, 0.9)),
    st.builds(lambda m: {"kind": "drift", "magnitude": m}, st.floats(-5.0, 5.0)),
)


@settings(max_examples=12, deadline=None)
@given(
    st.sampled_from(POLICIES),
    st.lists(NOISE_COMPONENT, max_size=3),
    st.lists(
        st.tuples(st.sampled_from(["DRIVE", "INCHWORM", "SCULL", "WALK"]), st.floats(0.1, 1.5)),
        min_size=1,
        max_size=3,
    ),
    st.sampled_from(["flat", "slip-rope", "mixed-terrain"]),
    st.integers(0, 2**31),
)
def test_property_batched_equals_scalar_on_random_campaigns(
    spec, comps, legs, scenario, seed
) -> None:
    campaign = SMOKE.campaign.model_copy(
        update={
            "master_seed": seed,
            "reference": tuple(Leg(mode=m, distance_m=d) for m, d in legs),
            "loop": SMOKE.campaign.loop.model_copy(update={"max_steps_per_leg": 60}),
        }
    )
    level = NoiseLevel(name="n", components=comps)
    entry = PolicyEntry(label="p", policy=spec)
    sc = load_scenario(scenario)
    batch = traverse_batch(campaign, sc, GRAPH, entry, level, range(6))
    _same(batch.metrics, traverse_scalar(campaign, sc, GRAPH, entry, level, range(6)))
    # energy never decreases along a trace; mobility energy never exceeds the total
    assert (np.diff(batch.trace_e, axis=0) >= 0).all()
    assert (batch.trace_m <= batch.trace_e + 1e-9).all()


def test_scalar_engine_gives_the_batched_report_exactly() -> None:
    batched = build_report(run_campaign(SMOKE, runs=30, workers=1))
    scalar = build_report(run_campaign(SMOKE, runs=30, workers=1, scalar=True))
    assert json.dumps(batched) == json.dumps(scalar)


def test_campaign_plant_names_are_the_plant_factory() -> None:
    from typing import get_args

    from rstar_exec.sim.plants import plant_names
    from vv.campaign import PlantName

    assert set(get_args(PlantName)) == set(plant_names())


def test_campaign_lower_bounds_replace_the_graph_ones() -> None:
    # C-bar(INCHWORM) stated at 10 J/m: inch-worming measures 2,640, more than delta off its
    # bound, so R* leaves it and spends differently; the envelope is spanned by the stated
    # levels. (The smoke campaign's delta, 5,000 J/m, is above every firm-ground cost of the
    # PyBullet-calibrated graph, so both runs here use R* with delta 1,000 J/m and lambda
    # 250, which releases the latch within the 0.5 m leg: (1 - 0.1)^1 < 2630 / (2630 + 250).)
    lb = {"DRIVE": 29.6, "INCHWORM": 10.0, "SCULL": 1150.0, "WALK": 9230.0}
    first = SMOKE.campaign.policies[0]
    tight = first.model_copy(
        update={"policy": first.policy.model_copy(update={"delta": 1000.0, "lam": 250.0})}
    )
    base = SMOKE.campaign.model_copy(update={"policies": (tight, *SMOKE.campaign.policies[1:])})
    c = base.model_copy(update={"lower_bounds": lb})
    loaded = SMOKE.model_copy(update={"campaign": c})
    result = run_campaign(loaded, runs=8, workers=1)
    assert (result.c_lo, result.c_hi) == (10.0, 29.6)
    rstar = result.summaries[0].metrics  # rstar, no noise
    default = (
        run_campaign(SMOKE.model_copy(update={"campaign": base}), runs=8, workers=1)
        .summaries[0]
        .metrics
    )
    assert not np.array_equal(rstar.final_energy_j, default.final_energy_j)
    assert build_report(result)["lower_bounds"] == lb
