"""Gaits and posture transitions as reference trajectories (pure: no simulator in here).

A :class:`Motion` is a list of phases; each phase interpolates the 28 limb joints from one
configuration to another with a smooth-step profile and gives every wheel a mode (driven
at a speed profile, held by its brake, or free to roll). One mobility primitive is one
unit step (robosimian.md describes the recorded gaits; the simplifications are stated):

- drive: limbs braked in the stance, wheels ramp up in 0.25 s, cruise, ramp down in
  0.24 s (right wheels negative, left positive), sized so one primitive rolls its unit
  distance in its graph duration;
- inch-worm: from the extended stance, contract with the front wheels held and the rear
  free, then extend with the rear held and the front free; the contraction is the
  fraction of the recorded extension that gives the unit distance (a full recorded cycle
  is ~0.6 m); the free wheels roll passively instead of at the recorded speed profile;
- scull (simplified; the recorded amplitudes are not public): from the crouch, the two
  diagonal pairs sweep their hip yaw (j1) in turn, the held diagonal pushing the body
  forward while the free one rolls forward;
- walk: a statically stable crawl: before each limb lifts, the body sways toward the
  centroid of the other three footholds; the limb lifts 6 cm, swings one unit forward and
  is set down; after the fourth limb the body moves over the new footholds. Footholds are
  placed by numeric inverse kinematics, wheels held by their brakes.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from rstar_exec.sim.pybullet.kinematics import limb_fk, limb_ik, limb_pose, wheel_centres
from rstar_exec.sim.pybullet.model import LIMBS, N_JOINTS, WHEEL_RADIUS
from rstar_exec.sim.pybullet.motor import (
    LIMB_SLOTS,
    WHEEL_DRIVE,
    WHEEL_FREE,
    WHEEL_HOLD,
    WHEEL_SLOTS,
)

WHEEL_SIGN = np.array([-1.0, -1.0, 1.0, 1.0])  # FR, RR, RL, FL: right negative, left positive
FRONT, REAR = (0, 3), (1, 2)
RAMP_UP_S, RAMP_DOWN_S = 0.25, 0.24
SETTLE_S = 0.3
WALK_LIFT_M = 0.06
WALK_ORDER = (1, 0, 2, 3)  # RR, FR, RL, FL: a crawl's lift order
WALK_SWAY = 0.5  # fraction of the way to the support triangle's centroid
INCHWORM_EXTENDED = (0.195, 1.739, -0.924, -0.442, 0.912, -1.467, 2.858)  # robosimian.md
HOME = (0.262, 1.571, -0.524, -1.571, 1.571, -0.524, 1.571)


def symmetric(fr7: tuple[float, ...]) -> np.ndarray:
    """Return the 32-vector of a posture given FR's joints (RL = FR, RR = FL = -FR)."""
    fr = np.array(list(fr7) + [0.0])
    return np.concatenate([fr, -fr, fr, -fr])


@dataclass(frozen=True)
class Phase:
    """One phase: limb joints from ``q0`` to ``q1``; per-wheel mode and cruise speed."""

    duration_s: float
    q0: np.ndarray
    q1: np.ndarray
    wheel_mode: np.ndarray
    wheel_speed: np.ndarray  # rad/s at cruise (driven wheels only)
    charged: np.ndarray  # per joint: True = motor (energy charged), False = brake or idle


@dataclass(frozen=True)
class Motion:
    """A primitive's reference: its phases and the posture it must end in."""

    phases: tuple[Phase, ...]
    target: np.ndarray

    @property
    def duration_s(self) -> float:
        """Return the total duration of the motion."""
        return sum(ph.duration_s for ph in self.phases)

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Return (q_ref, qd_ref, wheel_mode, charged) at time ``t`` since the start."""
        start = 0.0
        for ph in self.phases:
            if t < start + ph.duration_s or ph is self.phases[-1]:
                break
            start += ph.duration_s
        tau = min(max((t - start) / ph.duration_s, 0.0), 1.0)
        s = tau * tau * (3.0 - 2.0 * tau)
        ds = 6.0 * tau * (1.0 - tau) / ph.duration_s
        q = ph.q0 + s * (ph.q1 - ph.q0)
        qd = (ph.q1 - ph.q0) * ds
        if ph.wheel_speed.any():
            lt = t - start
            ramp = min(lt / RAMP_UP_S, 1.0, max((ph.duration_s - lt) / RAMP_DOWN_S, 0.0))
            qd = qd.copy()
            qd[WHEEL_SLOTS] = ph.wheel_speed * ramp
        return q, qd, ph.wheel_mode, ph.charged


def _charged(limbs: bool, wheels: tuple[int, ...] = ()) -> np.ndarray:
    c = np.zeros(N_JOINTS, bool)
    if limbs:
        c[LIMB_SLOTS] = True
    for w in wheels:
        c[WHEEL_SLOTS[w]] = True
    return c


def _modes(**by_wheel: int) -> np.ndarray:
    return np.array([by_wheel[name] for name in LIMBS])


_ZERO4 = np.zeros(4)
_ALL_HOLD = np.full(4, WHEEL_HOLD)
_ALL_FREE = np.full(4, WHEEL_FREE)


def _settle(q: np.ndarray, charged: np.ndarray) -> Phase:
    return Phase(SETTLE_S, q, q, _ALL_HOLD, _ZERO4, charged)


def transition(q_from: np.ndarray, q_to: np.ndarray, duration_s: float) -> Motion:
    """Return a posture transition: limb joints interpolate; rear wheels held, front free.

    Holding one pair anchors the body (with all four free it drifts on any asymmetry);
    the free front pair rolls to take up the change of wheelbase.
    """
    c = _charged(True)
    modes = _modes(FR=WHEEL_FREE, FL=WHEEL_FREE, RR=WHEEL_HOLD, RL=WHEEL_HOLD)
    return Motion((Phase(duration_s, q_from, q_to, modes, _ZERO4, c), _settle(q_to, c)), q_to)


def drive(q: np.ndarray, distance_m: float, duration_s: float) -> Motion:
    """Return one drive step: limbs braked, wheels roll ``distance_m`` in ``duration_s``."""
    cruise = distance_m / WHEEL_RADIUS / (duration_s - 0.5 * (RAMP_UP_S + RAMP_DOWN_S))
    c = _charged(False, (0, 1, 2, 3))
    ph = Phase(duration_s, q, q, np.full(4, WHEEL_DRIVE), WHEEL_SIGN * cruise, c)
    return Motion((ph, _settle(q, _charged(False))), q)


def wheelbase(q: np.ndarray) -> float:
    """Return the mean front-to-rear wheel distance along x of a 32-joint configuration."""
    w = wheel_centres(q)
    return float(np.mean(w[list(FRONT), 0]) - np.mean(w[list(REAR), 0]))


@functools.lru_cache(maxsize=32)
def _contraction(q_key: tuple[float, ...], distance_m: float) -> float:
    """Return the fraction s of the way to the home stance that shortens the base by d."""
    q_ext = np.array(q_key)
    home = symmetric(HOME)
    lo, hi = 0.0, 1.0
    full = wheelbase(q_ext) - wheelbase(home)
    if full < distance_m:
        raise ValueError(f"inch-worm unit {distance_m} m exceeds the full stroke {full:.3f} m")
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if wheelbase(q_ext) - wheelbase(q_ext + mid * (home - q_ext)) < distance_m:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def inchworm(q_ext: np.ndarray, distance_m: float, duration_s: float) -> Motion:
    """Return one inch-worm cycle of ``distance_m`` from (and back to) the extended stance."""
    s = _contraction(tuple(q_ext.tolist()), distance_m)
    q_c = q_ext + s * (symmetric(HOME) - q_ext)
    c = _charged(True)
    half = 0.5 * (duration_s - SETTLE_S)
    front_hold = _modes(FR=WHEEL_HOLD, FL=WHEEL_HOLD, RR=WHEEL_FREE, RL=WHEEL_FREE)
    rear_hold = _modes(FR=WHEEL_FREE, FL=WHEEL_FREE, RR=WHEEL_HOLD, RL=WHEEL_HOLD)
    return Motion((Phase(half, q_ext, q_c, front_hold, _ZERO4, c),
                   Phase(half, q_c, q_ext, rear_hold, _ZERO4, c), _settle(q_ext, c)), q_ext)


def _hip_gain(q: np.ndarray, limb: int) -> float:
    """Return d(wheel x)/d(j1) of one limb at ``q`` (finite difference of the FK)."""
    q7 = q[8 * limb:8 * limb + 7].copy()
    x0 = limb_fk(LIMBS[limb], q7)[0][0]
    q7[0] += 1e-5
    return (limb_fk(LIMBS[limb], q7)[0][0] - x0) / 1e-5


def scull(q_crouch: np.ndarray, distance_m: float, duration_s: float) -> Motion:
    """Return one scull cycle: diagonal pairs sweep their hip yaw in turn (see module doc)."""
    amp = distance_m / 4.0  # each held sweep pushes a, 2a, a: 4a in all
    offs = np.zeros((4, N_JOINTS))
    for limb in range(4):
        offs[limb, 8 * limb] = amp / _hip_gain(q_crouch, limb)  # j1 moving the wheel +amp
    d1, d2 = (0, 2), (1, 3)  # FR+RL, RR+FL
    fwd = lambda pair: offs[list(pair)].sum(axis=0)  # noqa: E731
    q_a = q_crouch - fwd(d1) + fwd(d2)
    q_b = q_crouch + fwd(d1) - fwd(d2)
    hold1 = _modes(FR=WHEEL_HOLD, RL=WHEEL_HOLD, RR=WHEEL_FREE, FL=WHEEL_FREE)
    hold2 = _modes(FR=WHEEL_FREE, RL=WHEEL_FREE, RR=WHEEL_HOLD, FL=WHEEL_HOLD)
    c = _charged(True)
    t = (duration_s - SETTLE_S) / 4.0
    return Motion((Phase(t, q_crouch, q_a, hold1, _ZERO4, c),
                   Phase(2 * t, q_a, q_b, hold2, _ZERO4, c),
                   Phase(t, q_b, q_crouch, hold1, _ZERO4, c), _settle(q_crouch, c)), q_crouch)


@functools.lru_cache(maxsize=32)
def _walk_keyframes(q_key: tuple[float, ...], distance_m: float) -> tuple[np.ndarray, ...]:
    q_stance = np.array(q_key)
    feet = wheel_centres(q_stance)  # torso frame, body at the origin
    ground = feet[:, :2].copy()
    body = np.zeros(2)
    z = feet[:, 2].copy()
    frames: list[np.ndarray] = []
    q = q_stance.copy()
    goal = [limb_pose(limb, q_stance[8 * i:8 * i + 7])[1] for i, limb in enumerate(LIMBS)]

    def pose(lift: int | None) -> np.ndarray:
        nonlocal q
        out = q.copy()
        for i, limb in enumerate(LIMBS):
            target = np.array([*(ground[i] - body), z[i] + (WALK_LIFT_M if i == lift else 0.0)])
            out[8 * i:8 * i + 7] = limb_ik(limb, target, q[8 * i:8 * i + 7],
                                           orientation=goal[i])
        q = out
        return out

    for leg in WALK_ORDER:
        support = [i for i in range(4) if i != leg]
        centre = ground.mean(axis=0)
        body = centre + WALK_SWAY * (ground[support].mean(axis=0) - centre)
        frames.append(pose(None))
        frames.append(pose(leg))
        ground[leg, 0] += distance_m
        frames.append(pose(leg))
        frames.append(pose(None))
    body = ground.mean(axis=0)
    frames.append(pose(None))
    return tuple(frames)


def walk(q_stance: np.ndarray, distance_m: float, duration_s: float) -> Motion:
    """Return one crawl stride of ``distance_m`` (one limb lifted at a time)."""
    frames = _walk_keyframes(tuple(q_stance.tolist()), distance_m)
    c = _charged(True)
    t = (duration_s - SETTLE_S) / len(frames)
    phases, prev = [], q_stance
    for f in frames:
        phases.append(Phase(t, prev, f, _ALL_HOLD, _ZERO4, c))
        prev = f
    phases.append(_settle(q_stance, c))
    return Motion(tuple(phases), q_stance)
