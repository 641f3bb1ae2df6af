"""Golden R* traces computed by hand from docs/algorithms.md (the arithmetic is in the comments).

All numbers are dyadic fractions, so every float below is exact and compared with ==.
Unless a test says otherwise: α = 0.5, δ = 1, λ = 4, ρ = 0.5 and
C̄_0 = DRIVE 10, INCHWORM 20, SCULL 30, WALK 40, reference DRIVE.
"""

from __future__ import annotations

import pytest

from rstar_exec.policy import RStar, RStarConfig

BOUNDS = {"DRIVE": 10.0, "INCHWORM": 20.0, "SCULL": 30.0, "WALK": 40.0}
CFG = RStarConfig(alpha=0.5, delta=1.0, lam=4.0, rho=0.5)


def agent(
    bounds: dict[str, float] = BOUNDS,
    reference: str = "DRIVE",
    cfg: RStarConfig = CFG,
    actions: tuple[str, ...] | None = None,
) -> RStar:
    return RStar(lower_bounds=bounds, reference=reference, config=cfg, actions=actions)


def test_initialisation_eq15() -> None:
    a = agent()
    assert a.action == "DRIVE"
    assert a.actions == ("DRIVE", "INCHWORM", "SCULL", "WALK")
    assert a.reference == "DRIVE"
    assert dict(a.q) == {"DRIVE": -4.0, "INCHWORM": 0.0, "SCULL": 0.0, "WALK": 0.0}
    assert dict(a.lower_bounds) == BOUNDS


def test_latch_held_in_the_dead_band() -> None:
    a = agent()
    # C=10.5: dev = 0.5, |0.5| <= δ -> c = 0; q_D = -4 + 0.5(0 + 4) = -2.
    # Active set {a: C̄ <= 10.5} ∪ {D} = {D}. -> DRIVE.
    info = a.step(10.5)
    assert (info.action, info.switched, info.latch_released) == ("DRIVE", False, False)
    assert a.q["DRIVE"] == -2.0 and info.previous_bound is None and info.new_bound == 10.0
    # C=11: dev = 1 is not > δ = 1 (the dead-band is closed) -> c = 0; q_D = -2 + 0.5(2) = -1.
    assert a.update(11.0) == "DRIVE" and a.q["DRIVE"] == -1.0
    # C=9: dev = -1 -> c = 0, but eq. 19 lowers the bound: 10 - 0.5 (10 - 9) = 9.5;
    # q_D = -1 + 0.5(0 + 1) = -0.5.
    info = a.step(9.0)
    assert info.action == "DRIVE" and a.q["DRIVE"] == -0.5
    assert (info.previous_bound, info.new_bound) == (10.0, 9.5)
    assert dict(a.lower_bounds) == {**BOUNDS, "DRIVE": 9.5}
    # The other actions were never taken and are not a': c = 0 keeps them at 0.
    assert [a.q[m] for m in ("INCHWORM", "SCULL", "WALK")] == [0.0, 0.0, 0.0]


def test_release_on_a_slip_then_return() -> None:
    a = agent()
    # Slip: C=30 on DRIVE, dev = 20 > δ -> c = 20; q_D = -4 + 0.5(20 + 4) = 8.
    # Active: C̄ <= 30 -> D(10), I(20), S(30, equality counts); W(40) out.
    # argmin q: I = S = 0 -> tie, lower C̄ wins -> INCHWORM (closed form: 0.5^1 < 20/24, k = 1).
    info = a.step(30.0)
    assert (info.action, info.latch_released, info.switched) == ("INCHWORM", True, True)
    assert dict(a.q) == {"DRIVE": 8.0, "INCHWORM": 0.0, "SCULL": 0.0, "WALK": 0.0}
    # INCHWORM at C=22: dev = 2 -> c = 2; q_I = 0 + 0.5(2) = 1; q_D = 8 + 0.5(-4 - 8) = 2.
    # Active: D(10), I(20). argmin(D=2, I=1) -> INCHWORM.
    assert a.update(22.0) == "INCHWORM"
    assert (a.q["DRIVE"], a.q["INCHWORM"]) == (2.0, 1.0)
    # Again: q_I = 1 + 0.5(2 - 1) = 1.5; q_D = 2 + 0.5(-4 - 2) = -1 -> DRIVE.
    info = a.step(22.0)
    assert (info.action, info.returned_to_reference, info.latch_released) == ("DRIVE", True, False)
    assert (a.q["DRIVE"], a.q["INCHWORM"]) == (-1.0, 1.5)
    # DRIVE at nominal C=10: q_D = -1 + 0.5(0 + 1) = -0.5; q_I = 1.5 + 0.5(0 - 1.5) = 0.75.
    assert a.update(10.0) == "DRIVE"
    assert (a.q["DRIVE"], a.q["INCHWORM"]) == (-0.5, 0.75)


def test_return_after_the_forgetting_steps() -> None:
    a = agent(cfg=RStarConfig(alpha=0.25, delta=1.0, lam=4.0, rho=0.5))
    # Slip C=70: dev 60 -> q_D = -4 + 0.25(60 + 4) = 12 > 0. All four active (C̄ <= 70);
    # I, S, W tie at q = 0, lower C̄ -> INCHWORM.
    assert a.update(70.0) == "INCHWORM"
    # INCHWORM at its bound C=20: c = 0 keeps q_I = 0; q_D decays toward -λ = -4:
    # q_D = 12 + 0.25(-4 - 12) = 8; 8 + 0.25(-12) = 5; 5 + 0.25(-9) = 2.75;
    # 2.75 + 0.25(-6.75) = 1.0625; 1.0625 + 0.25(-5.0625) = -0.203125 < 0 -> DRIVE.
    # Closed form: q_D + 4 = 16 (0.75)^m < 4  <=>  0.75^m < 0.25  ->  m = 5 steps away.
    expected = [8.0, 5.0, 2.75, 1.0625]
    for q_d in expected:
        assert a.update(20.0) == "INCHWORM"
        assert a.q["DRIVE"] == q_d and a.q["INCHWORM"] == 0.0
    info = a.step(20.0)
    assert info.action == "DRIVE" and info.returned_to_reference
    assert a.q["DRIVE"] == -0.203125


def test_lower_bound_learning_eq19() -> None:
    a = agent()
    # C=6 < C̄_D = 10: dev = -4 -> c = -4; C̄_D = 10 - 0.5(10 - 6) = 8; q_D = -4 + 0.5(0) = -4.
    info = a.step(6.0)
    assert (info.previous_bound, info.new_bound, a.q["DRIVE"]) == (10.0, 8.0, -4.0)
    # C=6: dev = 6 - 8 = -2 (against C̄_t, before eq. 19) -> c = -2; C̄_D = 8 - 0.5(2) = 7;
    # q_D = -4 + 0.5(-2 + 4) = -3.
    info = a.step(6.0)
    assert (info.previous_bound, info.new_bound, a.q["DRIVE"]) == (8.0, 7.0, -3.0)
    # C=6: dev = -1, in the band -> c = 0; C̄_D = 7 - 0.5 = 6.5; q_D = -3 + 0.5(3) = -1.5.
    info = a.step(6.0)
    assert (info.previous_bound, info.new_bound, a.q["DRIVE"]) == (7.0, 6.5, -1.5)
    # A cost above the bound never raises it.
    info = a.step(9.0)
    assert info.previous_bound is None and a.lower_bounds["DRIVE"] == 6.5
    assert [a.lower_bounds[m] for m in ("INCHWORM", "SCULL", "WALK")] == [20.0, 30.0, 40.0]


def test_lower_bound_of_a_deviation_mode() -> None:
    a = agent()
    assert a.update(30.0) == "INCHWORM"  # as in the slip trace: q_D = 8
    # INCHWORM at C=15 < 20: C̄_I = 20 - 0.5(5) = 17.5; dev = -5 -> q_I = 0.5(-5) = -2.5.
    # Active set uses C̄_{t+1}: {a: C̄ <= 15} ∪ {D} = {D} (17.5 > 15), so R* must leave
    # INCHWORM for DRIVE although q_I < q_D = 8 + 0.5(-12) = 2.
    info = a.step(15.0)
    assert (info.previous_bound, info.new_bound) == (20.0, 17.5)
    assert a.q["INCHWORM"] == -2.5 and a.q["DRIVE"] == 2.0
    assert info.action == "DRIVE" and info.returned_to_reference


def test_tie_level_1_lower_bound_wins() -> None:
    # Slip C=30 (q_D = 8): I and S tie at q = 0; C̄_I = 20 < C̄_S = 30. With SCULL put
    # before INCHWORM in A, INCHWORM still wins: the bound is looked at before the order.
    a = agent(actions=("DRIVE", "SCULL", "INCHWORM", "WALK"))
    assert a.update(30.0) == "INCHWORM"


def test_tie_level_1_with_alpha_one_leaves_the_reference() -> None:
    # α = 1: q_{t+1} = c. Reference INCHWORM in-band (C = 20 = C̄_I): q_I = 0 = q_D, and
    # DRIVE is active (10 <= 20) with the lower bound -> the tie goes to DRIVE. The paper's
    # "kept forever" needs q(a') < 0, i.e. α < 1 (see test_policy_properties).
    a = agent(reference="INCHWORM", cfg=RStarConfig(alpha=1.0, delta=1.0, lam=4.0, rho=0.5))
    info = a.step(20.0)
    assert dict(a.q) == {"DRIVE": 0.0, "INCHWORM": 0.0, "SCULL": 0.0, "WALK": 0.0}
    assert info.action == "DRIVE" and info.latch_released


def test_tie_level_2_keeps_the_current_action() -> None:
    # Same as above with C̄_D = C̄_I = 20: q ties (0 = 0), C̄ ties (20 = 20) -> keep the
    # current INCHWORM, though DRIVE comes first in A.
    bounds = {"DRIVE": 20.0, "INCHWORM": 20.0, "SCULL": 30.0, "WALK": 40.0}
    a = agent(bounds, reference="INCHWORM", cfg=RStarConfig(alpha=1.0, delta=1.0, lam=4.0, rho=0.5))
    assert a.update(20.0) == "INCHWORM"
    assert a.q["DRIVE"] == 0.0 and a.q["INCHWORM"] == 0.0


def test_tie_level_3_order_of_actions() -> None:
    # C̄_I = C̄_S = 20; DRIVE slips (C=30, q_D = 8): I and S tie on q (0) and on C̄ (20),
    # neither is the current action -> the first in A.
    bounds = {"DRIVE": 10.0, "INCHWORM": 20.0, "SCULL": 20.0, "WALK": 40.0}
    assert agent(bounds).update(30.0) == "INCHWORM"
    assert agent(bounds, actions=("DRIVE", "SCULL", "INCHWORM", "WALK")).update(30.0) == "SCULL"


def test_walk_reference_never_tries_a_dearer_mode() -> None:
    # Reference WALK (the dearest) at C = 100: dev = 60 -> q_W = -4 + 0.5(60 + 4) = 28;
    # active {D, I, S, W} (all C̄ <= 100) -> D, I, S tie at 0 -> lowest C̄ -> DRIVE.
    a = agent(reference="WALK")
    assert a.update(100.0) == "DRIVE"
    # DRIVE at C = 15: c = 5 -> q_D = 2.5; q_W = 28 + 0.5(-4 - 28) = 12; active: C̄ <= 15
    # -> {D} ∪ {W}: I and S (20, 30) are dearer than what DRIVE gives and are not tried.
    assert a.update(15.0) == "DRIVE"
    assert (a.q["DRIVE"], a.q["WALK"]) == (2.5, 12.0)


@pytest.mark.parametrize("cost", [11.0, 10.25, 9.5, 10.0])
def test_step_info_and_update_agree(cost: float) -> None:
    a, b = agent(), agent()
    assert a.update(cost) == b.step(cost).action
    assert dict(a.q) == dict(b.q) and dict(a.lower_bounds) == dict(b.lower_bounds)


@pytest.mark.parametrize(("alpha", "leaves_at"), [(0.1, None), (0.5, None), (0.9, 325)])
def test_float_underflow_of_the_latch(alpha: float, leaves_at: int | None) -> None:
    # In-band WALK (C = C̄_W = 140): q(a') = -5 (1 - α)^k, exact in reals, < 0 forever.
    # In floats it underflows into the subnormals, q = -m · 2^-1074, where eq. 11 adds
    # round(α m) · 2^-1074: it stops at the first m with α m <= 0.5 (still < 0: latched
    # forever) when α <= 0.5, but reaches q(a') = 0 exactly when α > 0.5, and then DRIVE,
    # active and cheaper, wins the C̄ tie.
    # Pinned so that any other implementation (batched, on board) shows the same.
    a = RStar(
        {"DRIVE": 12.0, "INCHWORM": 45.0, "SCULL": 70.0, "WALK": 140.0},
        "WALK",
        RStarConfig(alpha=alpha, delta=3.0, lam=5.0, rho=0.05),
    )
    left = next((k for k in range(1, 20_001) if a.update(140.0) != "WALK"), None)
    assert left == leaves_at
    if leaves_at is None:
        assert -1e-322 < a.q["WALK"] < 0.0
    else:
        assert a.q["WALK"] == 0.0
