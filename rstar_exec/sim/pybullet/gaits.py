"""Gaits and posture transitions as reference trajectories (pure: no simulator in here).

A :class:`Motion` is a list of phases; each phase interpolates the 28 limb joints from one
configuration to another with a smooth-step profile and gives every wheel a mode (driven
at a speed profile, held by its brake, or free to roll). One mobility primitive is one
unit step (docs/robot.md describes the recorded gaits; the simplifications are stated):

- drive: limbs braked in the stance, wheels ramp up in 0.25 s, cruise, ramp down in
  0.24 s (right wheels negative, left positive), sized so one primitive rolls its unit
  distance in its graph duration;
- inch-worm: from the extended stance, contract with the front wheels held and the rear
  driven, then extend with the rear held and the front driven, the wheels moving straight
  along x by the unit distance (a full recorded cycle is ~0.6 m); the rolling pair steers
  straight ahead before it rolls and back after (the stance's wheels are splayed);
- scull (simplified; the recorded amplitudes are not public): from the crouch, the two
  diagonal pairs sweep in turn, the held diagonal's wheels pushing the body forward while
  the free diagonal's wheels roll forward (straight-line sweeps along x by inverse
  kinematics). The crouch's wheels point straight ahead (SCULL_STANCE's j7, the steering
  roll of a vertical wrist link, turned from the recorded crouch's splay of 27 deg front and
  18 deg rear), so the free pair rolls along its sweep: with the recorded splay it was
  dragged sideways across its heading, and the scrub was ~85 % of the step's energy;
- walk: a statically stable crawl: the body sways 0.12 m to the left, the right rear and
  then the right front limb each lift 6 cm, swing one unit forward and are set down; the
  body sways right (and forward over the footholds) and the left limbs step; the body
  moves over the new footholds. The centre of mass stays inside the support triangle
  (>= 6 cm margin). Footholds are placed by numeric inverse kinematics that keeps each
  wheel link's orientation; wheels are held by their brakes.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from rstar_exec.sim.pybullet.conform import Contour, lifted
from rstar_exec.sim.pybullet.kinematics import limb_ik, limb_pose, wheel_centres
from rstar_exec.sim.pybullet.model import LIMBS, N_JOINTS, WHEEL_RADIUS
from rstar_exec.sim.pybullet.motor import (
    LIMB_SLOTS,
    WHEEL_DRIVE,
    WHEEL_FREE,
    WHEEL_HOLD,
    WHEEL_SLOTS,
)
from rstar_exec.sim.pybullet.reference import ReferenceTable

WHEEL_SIGN = np.array([-1.0, -1.0, 1.0, 1.0])  # FR, RR, RL, FL: right negative, left positive
FRONT, REAR = (0, 3), (1, 2)
RAMP_UP_S, RAMP_DOWN_S = 0.25, 0.24
SETTLE_S = 0.3
# stroke / distance made, measured on firm ground: each gait's stroke is sized so that one
# primitive makes its unit distance (held wheels give a little up to scrub and compliance)
# (the crawl is not scaled: longer strides slipped more and gained nothing; it makes
# about 0.78 of its unit). The scull needs no gain now that its free wheels roll along
# their sweep (it makes 1.01 of its unit; it needed 1.6 while they scrubbed sideways).
SCULL_STROKE_GAIN = 1.0
INCHWORM_STROKE_GAIN = 1.0  # straight strokes, steered wheels: no scrub to make up
INCHWORM_STEER_S = 0.25  # each steer of the rolling pair, in place (0.13 rad, <= 0.8 rad/s)
WALK_LIFT_M = 0.06
WALK_SWAY_M = 0.12  # lateral body sway away from the stepping side (reference: +-77 mm)
INCHWORM_EXTENDED = (0.195, 1.739, -0.924, -0.442, 0.912, -1.467, 2.858)  # docs/robot.md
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
    ki: np.ndarray | None = None  # integral gains for this motion (None: the defaults)
    probes: tuple[tuple[int, int], ...] = ()  # (phase, leg) lowered until contact (walk)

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

    def reference_table(self, dt: float, n: int) -> ReferenceTable:
        """Return :meth:`reference` at ``t = i * dt`` for ``i`` in ``0 .. n-1``, vectorised.

        The same operations in the same order as :meth:`reference`, on arrays (equal to
        it tick by tick, bit for bit: a test): the first phase whose end lies after
        ``t`` (the last one past the end), the clamped smooth step, the wheel ramps.
        """
        t = np.arange(n) * dt
        q = np.empty((n, N_JOINTS))
        qd = np.empty((n, N_JOINTS))
        modes = np.empty((n, 4), dtype=self.phases[0].wheel_mode.dtype)
        charged = np.empty((n, N_JOINTS), bool)
        todo = np.ones(n, bool)
        start = 0.0
        for ph in self.phases:
            mine = todo if ph is self.phases[-1] else todo & (t < start + ph.duration_s)
            todo = todo & ~mine
            lt = t[mine] - start
            tau = np.minimum(np.maximum(lt / ph.duration_s, 0.0), 1.0)
            s = tau * tau * (3.0 - 2.0 * tau)
            ds = 6.0 * tau * (1.0 - tau) / ph.duration_s
            span = ph.q1 - ph.q0
            q[mine] = ph.q0 + s[:, None] * span
            qd[mine] = span * ds[:, None]
            if ph.wheel_speed.any():
                ramp = np.minimum(
                    np.minimum(lt / RAMP_UP_S, 1.0),
                    np.maximum((ph.duration_s - lt) / RAMP_DOWN_S, 0.0),
                )
                qd[np.ix_(mine, WHEEL_SLOTS)] = ph.wheel_speed * ramp[:, None]
            modes[mine] = ph.wheel_mode
            charged[mine] = ph.charged
            start += ph.duration_s
        return ReferenceTable(q, qd, modes, charged)


def _link_pitch(q0: np.ndarray, q1: np.ndarray, limb: int) -> float:
    """Return how far the wheel link of ``limb`` turns about its wheel axis, q0 -> q1."""
    name = LIMBS[limb]
    r0 = limb_pose(name, q0[8 * limb : 8 * limb + 7])[1]
    r1 = limb_pose(name, q1[8 * limb : 8 * limb + 7])[1]
    rel = r0.T @ r1
    return float(np.arctan2(rel[0, 2], rel[0, 0]))


def counter_rotated(
    phases: tuple[Phase, ...], rolls: tuple[np.ndarray | None, ...] | None = None
) -> tuple[Phase, ...]:
    """Return the phases with the held wheels' counter-rotation in their wheel slots.

    A braked wheel turns with its link: when the limb's motion pitches the wheel link,
    the wheel would roll its contact along the ground (measured: 2.5 cm per inch-worm
    half-cycle, the body going backwards). Held wheels are instead turned by minus the
    link's pitch, so they stay put; the offsets accumulate over the motion.
    """
    offset = np.zeros(4)
    out = []
    for k, ph in enumerate(phases):
        q0, q1 = ph.q0.copy(), ph.q1.copy()
        q0[WHEEL_SLOTS] = offset
        for i in range(4):
            if ph.wheel_mode[i] == WHEEL_HOLD:
                offset[i] -= _link_pitch(ph.q0, ph.q1, i)
            elif ph.wheel_mode[i] == WHEEL_DRIVE and rolls is not None:
                roll = rolls[k]
                if roll is not None:
                    offset[i] += roll[i]  # a driven wheel's speed follows the limbs
        q1[WHEEL_SLOTS] = offset
        out.append(Phase(ph.duration_s, q0, q1, ph.wheel_mode, ph.wheel_speed, ph.charged))
    return tuple(out)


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
ANCHORED = np.array([WHEEL_FREE, WHEEL_HOLD, WHEEL_HOLD, WHEEL_FREE])  # FR, RR, RL, FL
# a change of stance changes the track, which the wheels can only take up by scrubbing
# sideways: the roll joints get integral action too, enough to push the feet over
TRANSITION_KI = np.array(([1000.0] * 7 + [0.0]) * 4)
_ALL_HOLD = np.full(4, WHEEL_HOLD)
_ALL_FREE = np.full(4, WHEEL_FREE)
# the scull's gains: with the default set (no integral on the roll joints) the leading
# front wheels, free and rolling, crept inward (their heading follows the compliant joints'
# deflection, as a leading caster does), the stance's stress grew, each step's copper
# tripled over five steps and the body began to yaw; with integral action on the roll
# joints the deflection is taken out and none on j6 (it wound up against j4 through the
# ground); measured: 203 J the first step, 411 J the 25th, the yaw under 0.004 rad
SCULL_KI = np.array(([300.0, 1000.0, 300.0, 1000.0, 300.0, 0.0, 300.0] + [0.0]) * 4)


def _settle(q: np.ndarray, charged: np.ndarray, modes: np.ndarray = _ALL_HOLD) -> Phase:
    """Hold ``q`` for a moment; wheels as given (a free pair keeps the stance unconstrained)."""
    return Phase(SETTLE_S, q, q, modes, _ZERO4, charged)


def transition(q_from: np.ndarray, q_to: np.ndarray, duration_s: float) -> Motion:
    """Return a posture transition: limb joints interpolate; rear wheels held, front free.

    Holding one pair anchors the body (with all four free it drifts on any asymmetry);
    the free front pair rolls to take up the change of wheelbase.
    """
    c = _charged(True)
    move = duration_s - SETTLE_S  # the settle is part of the primitive's (graph) duration
    return Motion(
        counter_rotated(
            (Phase(move, q_from, q_to, ANCHORED, _ZERO4, c), _settle(q_to, c, ANCHORED))
        ),
        q_to,
        TRANSITION_KI,
    )


def drive(q: np.ndarray, distance_m: float, duration_s: float) -> Motion:
    """Return one drive step: limbs braked, wheels roll ``distance_m`` in ``duration_s``."""
    roll = duration_s - SETTLE_S  # the settle is part of the primitive's (graph) duration
    cruise = distance_m / WHEEL_RADIUS / (roll - 0.5 * (RAMP_UP_S + RAMP_DOWN_S))
    c = _charged(False, (0, 1, 2, 3))
    ph = Phase(roll, q, q, np.full(4, WHEEL_DRIVE), WHEEL_SIGN * cruise, c)
    return Motion((ph, _settle(q, _charged(False))), q)


def wheelbase(q: np.ndarray) -> float:
    """Return the mean front-to-rear wheel distance along x of a 32-joint configuration."""
    w = wheel_centres(q)
    return float(np.mean(w[list(FRONT), 0]) - np.mean(w[list(REAR), 0]))


def _steer_straight(q: np.ndarray, limbs: tuple[int, ...]) -> np.ndarray:
    """Return the j7 offsets (32, zero elsewhere) that point ``limbs``' wheels along x.

    In the stances where this is used the wrist link is vertical, so j7 steers the wheel
    about the vertical through its centre without moving it (held by a test).
    """
    out = np.zeros(N_JOINTS)
    for i in limbs:
        q7 = q[8 * i : 8 * i + 7].copy()

        def heading_x(d: float, _i: int = i, _q7: np.ndarray = q7) -> float:
            return float(limb_pose(LIMBS[_i], np.r_[_q7[:6], _q7[6] + d])[1][0, 1])

        lo, hi = -0.6, 0.6  # the wheel axis' x component changes sign once in here
        if heading_x(lo) * heading_x(hi) > 0:
            raise ValueError(f"{LIMBS[i]}: no straight-ahead steer within 0.6 rad")
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            if heading_x(lo) * heading_x(mid) <= 0:
                hi = mid
            else:
                lo = mid
        out[8 * i + 6] = 0.5 * (lo + hi)
    return out


@functools.lru_cache(maxsize=32)
def _inchworm_keyframes(
    q_key: tuple[float, ...], distance_m: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the contracted stance and the front and rear pairs' straight-ahead steers."""
    q_ext = np.array(q_key)
    half = 0.5 * INCHWORM_STROKE_GAIN * distance_m
    q_c = _shifted(q_ext, np.array([-half, half, half, -half]))  # FR, RR, RL, FL
    return q_c, _steer_straight(q_ext, FRONT), _steer_straight(q_ext, REAR)


def inchworm(
    q_ext: np.ndarray,
    distance_m: float,
    duration_s: float,
    contour: Contour | None = None,
    q_start: np.ndarray | None = None,
) -> Motion:
    """Return one inch-worm cycle of ``distance_m`` from (and back to) the extended stance.

    Contraction: the front pair holds while the wheels move straight along x toward each
    other by ``distance_m`` (inverse kinematics keeping every wheel link's orientation) and
    the rear pair is driven at the speed the limbs need; extension: the rear pair holds
    and the front is driven. The extended stance's wheels are splayed 7.6 deg, so the
    rolling pair first steers straight ahead (j7, in place), rolls, and steers back: with
    the splay, and with the old joint-space contraction toward home (which narrowed the
    track by 8 cm mid-stroke), the wheels were dragged sideways (measured: 1,443 J a
    step, now ~510 J). Steering in place is cheap here: the sphere wheels have no
    spinning friction.

    On uneven ground (``contour``: ``conform.contour_for`` of ``conform.inchworm_travel``)
    the contracted and the extended keyframes have each wheel moved along the body's z by
    the ground's twist there, and the cycle starts from the joints as they are
    (``q_start``) and ends in the extended stance fitted to the ground.
    """
    q_c, steer_front, steer_rear = _inchworm_keyframes(tuple(q_ext.tolist()), distance_m)
    q_s = q_ext
    if contour is not None:
        q_c = lifted(q_c, contour.offsets[0])
        q_ext = lifted(q_ext, contour.offsets[1])
    if q_start is not None:
        q_s = _limbs_of(q_start)
    c = _charged(True, (0, 1, 2, 3))
    stroke = 0.5 * (duration_s - SETTLE_S) - 2.0 * INCHWORM_STEER_S
    front_hold = _modes(FR=WHEEL_HOLD, FL=WHEEL_HOLD, RR=WHEEL_DRIVE, RL=WHEEL_DRIVE)
    rear_hold = _modes(FR=WHEEL_DRIVE, FL=WHEEL_DRIVE, RR=WHEEL_HOLD, RL=WHEEL_HOLD)
    settle = _modes(FR=WHEEL_FREE, FL=WHEEL_FREE, RR=WHEEL_HOLD, RL=WHEEL_HOLD)
    st, sr, sf = INCHWORM_STEER_S, steer_rear, steer_front
    phases = (
        Phase(st, q_s, q_s + sr, _ALL_HOLD, _ZERO4, c),
        Phase(stroke, q_s + sr, q_c + sr, front_hold, _ZERO4, c),
        Phase(st, q_c + sr, q_c, _ALL_HOLD, _ZERO4, c),
        Phase(st, q_c, q_c + sf, _ALL_HOLD, _ZERO4, c),
        Phase(stroke, q_c + sf, q_ext + sf, rear_hold, _ZERO4, c),
        Phase(st, q_ext + sf, q_ext, _ALL_HOLD, _ZERO4, c),
        _settle(q_ext, c, settle),
    )
    rolls = (
        None,
        _roll_angles(q_s + sr, q_c + sr, FRONT),
        None,
        None,
        _roll_angles(q_c + sf, q_ext + sf, REAR),
        None,
        None,
    )
    return Motion(counter_rotated(phases, rolls), q_ext)


def _limbs_of(q: np.ndarray) -> np.ndarray:
    """Return the joints ``q`` as a keyframe: a held wheel's slot is its counter-rotation."""
    out = np.array(q, float)
    out[WHEEL_SLOTS] = 0.0
    return out


def _roll_angles(q0: np.ndarray, q1: np.ndarray, held: tuple[int, int]) -> np.ndarray:
    """Return how far each wheel turns, q0 -> q1, rolling while the ``held`` pair stays.

    The rolling pair's ground displacement is the change of the wheelbase (the held pair
    is fixed on the ground); its wheel joints turn that over the radius, less what the
    wheel link itself pitches about the wheel axis.
    """
    w0, w1 = wheel_centres(q0), wheel_centres(q1)
    base0 = np.mean(w0[list(FRONT), 0]) - np.mean(w0[list(REAR), 0])
    base1 = np.mean(w1[list(FRONT), 0]) - np.mean(w1[list(REAR), 0])
    ground = (base1 - base0) if held == REAR else (base0 - base1)
    return np.array(
        [
            0.0 if i in held else WHEEL_SIGN[i] * ground / WHEEL_RADIUS - _link_pitch(q0, q1, i)
            for i in range(4)
        ]
    )


def _shifted(q: np.ndarray, dx: np.ndarray) -> np.ndarray:
    """Return ``q`` with each wheel centre moved ``dx[limb]`` along x, orientation kept."""
    out = q.copy()
    feet = wheel_centres(q)
    for i, limb in enumerate(LIMBS):
        q7 = q[8 * i : 8 * i + 7]
        out[8 * i : 8 * i + 7] = limb_ik(
            limb, feet[i] + np.array([dx[i], 0.0, 0.0]), q7, orientation=limb_pose(limb, q7)[1]
        )
    return out


@functools.lru_cache(maxsize=32)
def _scull_keyframes(q_key: tuple[float, ...], distance_m: float) -> tuple[np.ndarray, np.ndarray]:
    q = np.array(q_key)
    # each held sweep pushes a, 2a, a: 4a in all, less what the held pair gives up to
    # scrub (measured), so the stroke is sized to make the unit distance
    amp = SCULL_STROKE_GAIN * distance_m / 4.0
    d1 = np.array([1.0, 0.0, 1.0, 0.0])  # FR + RL
    d2 = 1.0 - d1  # RR + FL
    return _shifted(q, amp * (d2 - d1)), _shifted(q, amp * (d1 - d2))


def scull(
    q_crouch: np.ndarray,
    distance_m: float,
    duration_s: float,
    contour: Contour | None = None,
    q_start: np.ndarray | None = None,
) -> Motion:
    """Return one scull cycle: the diagonal pairs sweep in turn (see the module doc).

    Each wheel moves straight along x relative to the body (inverse kinematics keeping
    the wheel link's orientation), so the free pair rolls without scrubbing sideways.
    On uneven ground (``contour``: ``conform.contour_for`` of ``conform.scull_travel``)
    the three keyframes have each wheel moved along the body's z by the ground's twist
    there, and the cycle starts from the joints as they are (``q_start``).
    """
    q_a, q_b = _scull_keyframes(tuple(q_crouch.tolist()), distance_m)
    q_s = q_end = q_crouch
    if contour is not None:
        q_a = lifted(q_a, contour.offsets[0])
        q_b = lifted(q_b, contour.offsets[1])
        q_end = lifted(q_crouch, contour.offsets[2])
    if q_start is not None:
        q_s = _limbs_of(q_start)
    hold1 = _modes(FR=WHEEL_HOLD, RL=WHEEL_HOLD, RR=WHEEL_FREE, FL=WHEEL_FREE)
    hold2 = _modes(FR=WHEEL_FREE, RL=WHEEL_FREE, RR=WHEEL_HOLD, FL=WHEEL_HOLD)
    c = _charged(True)
    t = (duration_s - SETTLE_S) / 4.0
    return Motion(
        (
            Phase(t, q_s, q_a, hold1, _ZERO4, c),
            Phase(2 * t, q_a, q_b, hold2, _ZERO4, c),
            Phase(t, q_b, q_end, hold1, _ZERO4, c),
            _settle(q_end, c, hold1),
        ),
        q_end,
        SCULL_KI,
    )


@dataclass(frozen=True)
class Footing:
    """The ground under one crawl stride, heights relative to the ground under the body now.

    The plant fills it (the gait stays pure): ``now`` is where each wheel stands (felt:
    the wheel contacts), ``next`` the perceived height at each next foothold (the DEM the
    robot saw; NaN where no cell was seen) and ``felt`` the legs whose ``next`` was felt
    by a wheel contact during this stride (the plant re-plans with it).
    """

    now: tuple[float, float, float, float]
    next: tuple[float, float, float, float]
    felt: tuple[bool, bool, bool, bool] = (False, False, False, False)
    crouch_m: float = 0.15  # body lowered so the feet reach up and down (below)
    # each leg's advance along the heading (None: the stride's distance for all four):
    # the plant shortens or lengthens a step so that no wheel rests on an edge
    step: tuple[float, float, float, float] | None = None
    # the highest ground each swinging wheel passes over (None: its footholds only)
    swing: tuple[float, float, float, float] | None = None


# The walking stance stands near full extension: a foot reaches from 0.05 m below its
# stance height to 0.55 m above (measured by IK over the sway positions), so on uneven
# ground the body walks ``crouch_m`` lower, which leaves 0.2 m down and 0.4 m up (0.2 m
# crouched left a rear foot stepping up a 0.2 m riser out of reach at the far end of a
# stride); a foot far forward or back reaches less (the IK decides).
# On uneven ground every set-down is guarded: the foot is lowered past the foothold it
# expects and stops where its wheel touches (the plant watches), so a 10 cm DEM cell's
# highest point (which may belong to a riser's edge) never leaves a foot hanging.
WALK_GUARD_M = 0.08  # a seen foothold: lowered at most this far past its perceived height
WALK_PROBE_DEPTH_M = 0.20  # an unseen one: sought down to this far below the current ground
WALK_PROBE_LIFT_M = 0.25  # ... after a lift this high (its height is unknown while it swings)
WALK_SETDOWN_WEIGHT = 2.0  # a guarded set-down takes twice a normal frame (slowly)
WALK_SETDOWN_STEPS = 4  # ... in this many keyframes straight down over the foothold
WALK_ROUGH_IK_ITERATIONS = 8  # the IK's residual is ~0.1 mm after 5 (the flat gait's 80)
FLAT_FOOTING = Footing((0.0,) * 4, (0.0,) * 4, crouch_m=0.0)
# The rough crawl's solutions by their exact inputs: a stride re-planned on a felt foot
# solves the poses before the change again with the same targets and seeds (the right
# side's, once a left foot is felt); limb_ik is a pure function of its inputs, so the
# stored solution is the one it would give, bit for bit
_ROUGH_IK: dict[tuple, np.ndarray] = {}
_ROUGH_IK_SIZE = 4096


def _rough_limb_ik(
    limb: str, target: np.ndarray, seed: np.ndarray, goal: np.ndarray, iterations: int
) -> np.ndarray:
    """Return ``limb_ik(limb, target, seed, orientation=goal, iterations=iterations)``, stored.

    Raises:
        ValueError: as ``limb_ik`` (a refusal is not stored: it is asked again).
    """
    key = (
        limb,
        np.asarray(target, float).tobytes(),
        np.asarray(seed, float).tobytes(),
        np.asarray(goal, float).tobytes(),
        iterations,
    )
    hit = _ROUGH_IK.get(key)
    if hit is None:
        hit = limb_ik(limb, target, seed, orientation=goal, iterations=iterations)
        if len(_ROUGH_IK) >= _ROUGH_IK_SIZE:
            _ROUGH_IK.clear()
        _ROUGH_IK[key] = hit
    return hit.copy()


@functools.lru_cache(maxsize=64)
def _walk_keyframes(
    q_key: tuple[float, ...], distance_m: float, footing: Footing = FLAT_FOOTING
) -> tuple[tuple[tuple[np.ndarray, float], ...], tuple[tuple[int, int], ...]]:
    """Return the crawl's keyframes (configuration, relative duration) and its set-downs.

    Each foot is set down at its foothold's height; the body keeps its stance height
    (less ``crouch_m``) above the mean of the four footholds, updated with each sway, so
    it follows them as the crawl climbs or descends, and sways in the horizontal plane as
    on flat ground, which is where static stability is decided: the centre of mass's
    projection stays inside the support triangle. On uneven ground (any footing but
    ``FLAT_FOOTING``) the set-downs are guarded and listed as (frame index, leg).

    Raises:
        ValueError: a foothold out of the limbs' reach (a step too high or too deep).
    """
    rough = footing != FLAT_FOOTING
    iterations = WALK_ROUGH_IK_ITERATIONS if rough else 80
    q_stance = np.array(q_key)
    feet = wheel_centres(q_stance)  # torso frame, body at the origin
    ground = feet[:, :2].copy()
    body = np.zeros(2)
    z = feet[:, 2].copy()
    now = np.array(footing.now, float)
    ahead = np.array(footing.next, float)
    swing = None if footing.swing is None else np.array(footing.swing, float)
    gz = now.copy()  # the height under each foot as the stride goes
    body_z = 0.0
    frames: list[tuple[np.ndarray, float]] = []
    guarded: list[tuple[int, int]] = []
    q = q_stance.copy()
    last = [np.full(3, np.nan)] * 4  # each limb's previous target (rough: solved once)
    goal = [limb_pose(limb, q_stance[8 * i : 8 * i + 7])[1] for i, limb in enumerate(LIMBS)]

    def pose(lift: int | None, weight: float, lift_z: float = 0.0) -> None:
        nonlocal q
        out = q.copy()
        solved = list(last)
        for i, limb in enumerate(LIMBS):
            dz = lift_z if i == lift else gz[i]
            target = np.array([*(ground[i] - body), z[i] + dz - body_z])
            if rough and np.array_equal(target, last[i]):
                continue  # unchanged: the same solution (the flat gait re-solves, as always)
            solved[i] = target
            seed = q[8 * i : 8 * i + 7]
            try:
                if rough:
                    out[8 * i : 8 * i + 7] = _rough_limb_ik(limb, target, seed, goal[i], iterations)
                else:
                    out[8 * i : 8 * i + 7] = limb_ik(
                        limb, target, seed, orientation=goal[i], iterations=iterations
                    )
            except ValueError:
                if not rough:
                    raise
                # a long step or a high one moves a foot far from its last solution:
                # give the IK the flat gait's iterations, then the stance as a seed,
                # before calling it out of reach
                try:
                    out[8 * i : 8 * i + 7] = limb_ik(limb, target, seed, orientation=goal[i])
                except ValueError:
                    out[8 * i : 8 * i + 7] = limb_ik(
                        limb,
                        target,
                        q_stance[8 * i : 8 * i + 7],
                        orientation=goal[i],
                        iterations=200,
                    )
        q = out
        last[:] = solved  # only once every limb solved (a refused pose changes nothing)
        frames.append((out, weight))

    for side, legs in ((1.0, (1, 0)), (-1.0, (2, 3))):  # right legs, then left legs
        # sway away from the side about to step, and over the footholds' mean in x
        body = np.array([ground[:, 0].mean(), side * WALK_SWAY_M])
        # over the mean of the footholds with this side's feet already set down where
        # they are going: half-way between, so a rear foot stepping up a riser (or a
        # front one down) keeps within the limbs' reach (the mean of the feet as they
        # stand left a rear foot stepping 0.2 m up 0.36 m above its stance: out of reach)
        after = gz.copy()
        for leg in legs:
            if np.isfinite(ahead[leg]):
                after[leg] = ahead[leg]
        body_z = float(after.mean()) - footing.crouch_m
        if rough and footing.step is not None:
            # and, along the heading, half-way too: a long step over an edge zone
            # reaches from a body already moved toward it
            body[0] += 0.5 * sum(footing.step[leg] for leg in legs) / 4.0
        pose(None, 2.0)
        for leg in legs:
            seen = bool(np.isfinite(ahead[leg]))
            # the swing clears the highest ground it passes over (a riser's top), not
            # only its two footholds: lifted to the foothold it swung into the riser
            over = gz[leg] if swing is None or not np.isfinite(swing[leg]) else swing[leg]
            if seen:
                lift_z = max(gz[leg], ahead[leg], over) + WALK_LIFT_M
            else:
                lift_z = max(gz[leg] + WALK_PROBE_LIFT_M, over + WALK_LIFT_M)
            pose(leg, 1.0, lift_z)
            ground[leg, 0] += distance_m if footing.step is None else footing.step[leg]
            pose(leg, 1.0, lift_z)
            if not rough or footing.felt[leg]:
                gz[leg] = ahead[leg]
            elif seen:
                gz[leg] = ahead[leg] - WALK_GUARD_M
            else:
                gz[leg] = now[leg] - WALK_PROBE_DEPTH_M
            if not rough:
                pose(None, 1.0)
                continue
            bottom = gz[leg]
            while True:
                # a straight vertical set-down: keyframes down the line over the
                # foothold, so the joint-space path between them keeps the wheel near it
                n_frames, n_guarded = len(frames), len(guarded)
                q_was, last_was = q.copy(), list(last)
                try:
                    for j in range(1, WALK_SETDOWN_STEPS + 1):
                        gz[leg] = lift_z + (bottom - lift_z) * j / WALK_SETDOWN_STEPS
                        guarded.append((len(frames), leg))
                        pose(None, WALK_SETDOWN_WEIGHT / WALK_SETDOWN_STEPS)
                    break
                except ValueError:
                    del frames[n_frames:], guarded[n_guarded:]
                    q, last[:] = q_was, last_was
                    gz[leg] = bottom
                    # a guarded set-down sought deeper than the limb reaches: seek only
                    # as deep as it does (never above the foothold it expects)
                    top = ahead[leg] if np.isfinite(ahead[leg]) else now[leg]
                    if footing.felt[leg] or gz[leg] + 0.02 > top:
                        raise
                    bottom = gz[leg] = gz[leg] + 0.02
    body = ground.mean(axis=0)
    body_z = float(gz.mean()) - footing.crouch_m
    pose(None, 2.0)
    return tuple(frames), tuple(guarded)


def walk(
    q_stance: np.ndarray,
    distance_m: float,
    duration_s: float,
    footing: Footing | None = None,
    q_start: np.ndarray | None = None,
) -> Motion:
    """Return one crawl stride of ``distance_m`` (one limb lifted at a time).

    Args:
        q_stance: the walking stance (the stride's shape on level ground).
        distance_m: the stride.
        duration_s: the primitive's time, the settle included.
        footing: the ground under the stride (None: level ground).
        q_start: the joints now, when the robot does not stand exactly in ``q_stance``
            (uneven ground): the first phase starts from them.

    The motion's ``probes`` name the phases (index, leg) in which a leg is lowered
    until its wheel touches (uneven ground); the plant watches for the contact.
    """
    frames, probes = _walk_keyframes(
        tuple(q_stance.tolist()), distance_m, FLAT_FOOTING if footing is None else footing
    )
    c = _charged(True)
    unit = (duration_s - SETTLE_S) / sum(w for _, w in frames)
    prev = q_stance
    if q_start is not None:
        prev = q_start.copy()
        prev[WHEEL_SLOTS] = 0.0  # a held wheel's slot is its counter-rotation, not its angle
    phases = []
    for f, weight in frames:
        phases.append(Phase(unit * weight, prev, f, _ALL_HOLD, _ZERO4, c))
        prev = f
    # on level ground the stride ends in the stance itself (the last keyframe is it, to
    # the IK's tolerance); on uneven ground in the stance fitted to the footholds
    end = q_stance if footing is None else prev
    phases.append(_settle(end, c))
    return Motion(tuple(phases), end, probes=probes)
