"""The surrogate plant: golden steps by hand, slips, faults, scalar == vectorised."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rstar_exec.errors import PlantError
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.plant import Plant
from rstar_exec.sim.plants import make_plant, plant_names
from rstar_exec.sim.scenario import MODES, load_scenario
from rstar_exec.sim.surrogate import BatchSurrogate, SurrogatePlant
from rstar_exec.sim.terrain import FAULT_CODES

GRAPH = load_graph()
FLAT = load_scenario("flat")
SCEN_DIR = Path(load_scenario.__code__.co_filename).with_name("scenarios")


def _plant(scenario=FLAT, mode: str = "DRIVE", seed: int = 0) -> SurrogatePlant:
    return SurrogatePlant(
        scenario, GRAPH, np.random.default_rng(seed), posture=GRAPH.mode_posture(mode)
    )


def test_drive_step_on_flat_is_the_graph_primitive() -> None:
    p = _plant()
    out = p.execute(GRAPH.mobility_primitive("DRIVE"))
    assert (out.distance_m, out.duration_s, out.fault) == (0.1, 2.084, None)
    assert out.energy_j == pytest.approx(3.08, rel=1e-15)  # 30.8 J/m x 0.1 m
    assert p.position_m == 0.1 and p.time_s == 2.084 and p.posture == "DRIVE_STANCE"
    assert isinstance(p, Plant)


def test_transition_moves_nothing_and_changes_posture() -> None:
    p = _plant()
    (prim,) = GRAPH.shortest_path("DRIVE_STANCE", "INCHWORM_STANCE").primitives
    out = p.execute(prim)
    assert (out.distance_m, out.energy_j, out.duration_s) == (0.0, prim.energy_j, prim.duration_s)
    assert p.posture == "INCHWORM_STANCE" and p.position_m == 0.0
    step = p.execute(GRAPH.mobility_primitive("INCHWORM"))
    assert step.distance_m == 0.2 and step.energy_j == pytest.approx(528.0, rel=1e-15)  # 2640 x 0.2


def test_wrong_start_posture_is_a_fault_and_changes_nothing() -> None:
    p = _plant()
    out = p.execute(GRAPH.mobility_primitive("WALK"))
    assert out.fault == "posture-mismatch" and out.distance_m == 0.0
    assert p.position_m == 0.0 and p.time_s == 0.0 and p.posture == "DRIVE_STANCE"


def _pull_scenario(tmp_path: Path) -> Path:
    text = (SCEN_DIR / "flat.yaml").read_text()
    text += (
        "slips:\n  - {kind: pull, at_m: 0.05, force_n: 300.0, duration_s: 3.0, progress: "
        "{DRIVE: -0.6, INCHWORM: 0.7, SCULL: 0.4, WALK: 0.8}}\n"
    )
    path = tmp_path / "pull.yaml"
    path.write_text(text)
    return path


def test_a_pull_drags_driving_back_over_the_overlapping_time(tmp_path: Path) -> None:
    p = _plant(load_scenario(_pull_scenario(tmp_path)))
    drive = GRAPH.mobility_primitive("DRIVE")
    first = p.execute(drive)  # starts at x = 0 < 0.05: no pull yet
    assert first.distance_m == 0.1
    second = p.execute(drive)  # armed at t = 2.084, lasts 3 s: whole step pulled
    assert second.distance_m == pytest.approx(0.1 * -0.6)
    third = p.execute(drive)  # [4.168, 6.252] overlaps the pull until 5.084
    f = (5.084 - 4.168) / 2.084
    assert third.distance_m == pytest.approx(0.1 * (1 + f * (-0.6 - 1)))
    # no energy_factor stated: power stays nominal, the slip shows only in the distance
    assert all(o.energy_j == pytest.approx(3.08) for o in (first, second, third))


def test_a_pull_with_an_energy_factor_raises_the_energy_over_the_overlapping_time(
    tmp_path: Path,
) -> None:
    text = (
        _pull_scenario(tmp_path)
        .read_text()
        .replace(
            "WALK: 0.8}}",
            "WALK: 0.8}, energy_factor: {DRIVE: 16.5, INCHWORM: 1.05, SCULL: 0.7, WALK: 3.88}}",
        )
    )
    path = tmp_path / "pull-energy.yaml"
    path.write_text(text)
    p = _plant(load_scenario(path))
    drive = GRAPH.mobility_primitive("DRIVE")
    first, second, third = (p.execute(drive) for _ in range(3))
    assert first.energy_j == pytest.approx(3.08)  # not pulled yet
    assert second.energy_j == pytest.approx(3.08 * 16.5)  # the whole step pulled
    f = (5.084 - 4.168) / 2.084
    assert third.energy_j == pytest.approx(3.08 * (1 + f * (16.5 - 1)))
    assert second.distance_m == pytest.approx(0.1 * -0.6)  # progress as without it
    # R* sees C = E / max(xi, xi_min): a pulled drive step at 16.5 x its energy, dragged back
    assert second.energy_j / 0.005 == pytest.approx(10164.0)


def test_inchworming_keeps_progressing_under_the_same_pull(tmp_path: Path) -> None:
    p = _plant(load_scenario(_pull_scenario(tmp_path)), mode="INCHWORM")
    inch = GRAPH.mobility_primitive("INCHWORM")
    assert p.execute(inch).distance_m == 0.2
    # armed at t = 5.882; the 3 s pull covers 3/5.882 of the next step
    assert p.execute(inch).distance_m == pytest.approx(0.2 * (1 + (3.0 / 5.882) * (0.7 - 1)))


def test_faults_from_the_scenario() -> None:
    sc = load_scenario("locked-wheel")
    p = _plant(sc)
    drive = GRAPH.mobility_primitive("DRIVE")
    outs = [p.execute(drive) for _ in range(12)]
    nan_steps = [i for i, o in enumerate(outs) if math.isnan(o.distance_m)]
    assert nan_steps == [5]  # once, on the step starting at 0.5 m
    locked = [i for i, o in enumerate(outs) if o.fault == "locked-wheel"]
    # ten 0.1 m steps sum to 0.9999999999999999 m in floats: the 12th step is the first at >= 1 m
    assert locked == [11]
    assert outs[-1].distance_m == 0.0 and outs[-1].energy_j == pytest.approx(3.08)
    stuck_at = p.position_m
    assert p.execute(drive).fault == "locked-wheel" and p.position_m == stuck_at


def test_plant_noise_is_seeded_and_sized_as_stated() -> None:
    sc = load_scenario("slip-rope-noisy")
    a, b = _plant(sc, seed=7), _plant(sc, seed=7)
    drive = GRAPH.mobility_primitive("DRIVE")
    da = np.array([a.execute(drive).distance_m for _ in range(8)])
    db = np.array([b.execute(drive).distance_m for _ in range(8)])
    assert np.array_equal(da, db)
    c = _plant(sc, seed=1)
    dist = np.array([c.execute(drive).distance_m for _ in range(8)])  # before the pulls
    sigma = math.hypot(0.02 * 0.1, 0.0005)
    assert 0.2 * sigma < np.std(dist - 0.1) < 3 * sigma


@settings(max_examples=25, deadline=None)
@given(
    st.sampled_from(["flat", "slip-rope", "slip-rope-noisy", "mixed-terrain", "locked-wheel"]),
    st.integers(0, 2**32 - 1),
    st.integers(1, 6),
    st.integers(1, 9),
)
def test_batch_equals_scalar_replica_by_replica(name: str, seed: int, n: int, block: int) -> None:
    sc = load_scenario(name)
    ctl = np.random.default_rng(seed)
    batch = BatchSurrogate(
        sc, GRAPH, [np.random.default_rng([seed, i]) for i in range(n)], block=block
    )
    plants = [SurrogatePlant(sc, GRAPH, np.random.default_rng([seed, i])) for i in range(n)]
    for _ in range(40):
        modes = ctl.integers(0, len(MODES), n)
        active = ctl.random(n) < 0.8
        if ctl.random() < 0.2:  # a transition: time passes, nothing moves
            dur = ctl.random(n) * 5
            batch.advance_time(dur, active)
            for i in np.flatnonzero(active):
                plants[i].time_s += dur[i]
            continue
        out = batch.mobility(modes, active)
        for i in np.flatnonzero(active):
            prim = GRAPH.mobility_primitive(MODES[modes[i]])
            plants[i].posture = prim.from_posture
            o = plants[i].execute(prim)
            assert np.array_equal(
                [o.distance_m, o.energy_j, o.duration_s],
                [out.distance_m[i], out.energy_j[i], out.duration_s[i]],
                equal_nan=True,
            )
            assert o.fault == FAULT_CODES[out.fault[i]]
    assert np.array_equal(batch.position_m, [p.position_m for p in plants])
    assert np.array_equal(batch.time_s, [p.time_s for p in plants])


def test_make_plant_is_a_closed_factory() -> None:
    assert "surrogate" in plant_names()
    p = make_plant("surrogate", FLAT, GRAPH, 3, posture="DRIVE_STANCE")
    assert isinstance(p, SurrogatePlant) and p.posture == "DRIVE_STANCE"
    with pytest.raises(PlantError, match="unknown plant"):
        make_plant("__import__", FLAT, GRAPH, 3)
    with pytest.raises(PlantError):
        make_plant("surrogate", FLAT, GRAPH, 3, wheels=5)


def test_snapshot_restore_resumes_mid_pull(tmp_path: Path) -> None:
    sc = load_scenario(_pull_scenario(tmp_path))
    drive = GRAPH.mobility_primitive("DRIVE")
    a = _plant(sc, seed=4)
    a.execute(drive)
    a.execute(drive)  # the pull is armed now
    snap = a.snapshot()
    b = _plant(sc, seed=99)
    b.restore(snap)
    a.reseed(np.random.default_rng(1))
    b.reseed(np.random.default_rng(1))
    assert [a.execute(drive).distance_m for _ in range(3)] == [
        b.execute(drive).distance_m for _ in range(3)
    ]
    with pytest.raises(ValueError):
        b.restore({**snap, "armed": []})
    with pytest.raises(ValueError):
        b.restore({"posture": "DRIVE_STANCE"})
