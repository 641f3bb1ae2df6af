"""Ground truth by counterfactual rollouts from saved PyBullet states (seed 001 Fig. 5).

A mode is *permitted* at a state when, put back in that exact simulator state and run in
that mode for the next ``H`` decisions (then, optionally, ``E`` decisions of the expert;
Fig. 5 uses E = 0, docs/learning.md says why), the robot ends with no fault and a
positive discounted reward (γ of the FQI, the weights of ``data/reward.yaml``). One
decision is what an episode's is (``episode.run_episode``): the graph's transition path
to the mode, then one unit mobility primitive.

**What a checkpoint holds.** ``saveState``/``restoreState`` put back the bodies' poses,
velocities and contact caches — but a plant keeps a good deal in Python that PyBullet
knows nothing of, and a rollout from a restored world with the Python side left where
the last rollout put it is a different experiment. :func:`checkpoint` copies all of it:

- the plant: posture, mode and time in mode, clock, tick count, odometer origin, the
  wheels' hold angles, the rope pulls' arming times, the fault counters, the perceived
  ground (the crawl's foothold memory, ``footing.PerceivedGround``) and the odometry/power
  noise generator;
- the senses: the scans kept for the DEM (``MEMORY_SCANS``), the IMU noise generator and
  the trace buffers;
- the world: its clock, the limbs' PD integrators, the contact friction and the slope
  (``restoreState`` does not restore ``changeDynamics`` or gravity: both are set again),
  the last run's largest tick jump.

``restoreState`` refuses a state saved *before* a heightfield was added (docs/terrain.md);
a state saved while the same heightfield is in the world restores (measured), and the
plant never rebuilds the terrain body for the same scenario. Two rollouts from one
checkpoint are bit-identical (``tests/test_pybullet_counterfactual.py``).

The reward label here is physics only: −1 for a step that faulted, 0 otherwise — the
expert's "dangerous" annotation is a *label*, and the ground truth must not be the
labels the Q was trained on. Every component of every step is kept, so another rule can
be applied to the same rollouts without rerunning them.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from rstar_exec.learn.episode import _fault_of
from rstar_exec.learn.reward import reward_components, step_facts

if TYPE_CHECKING:
    from rstar_exec.feasibility_graph import FeasibilityGraph
    from rstar_exec.learn.expert import ExpertPlan
    from rstar_exec.learn.reward import RewardConfig
    from rstar_exec.sim.observation import Observation
    from rstar_exec.sim.pybullet.plant import PybulletPlant


# (``last_guard``: the last primitive's guard, a diagnostic holding the world: not copied)
_PLANT_SHARED = frozenset({"scenario", "graph", "world", "_senses", "config", "last_guard"})
_SENSES_SHARED = frozenset({"world", "spec", "_dirs", "_local_com"})
_WORLD_FIELDS = ("t", "integral", "friction", "slope_deg", "external_force_n", "max_tick_jump_m")


@dataclass
class Checkpoint:
    """A plant's whole state: PyBullet's saved state id and deep copies of the Python side."""

    state_id: int
    plant: dict[str, Any]
    senses: dict[str, Any]
    world: dict[str, Any]


def checkpoint(plant: PybulletPlant) -> Checkpoint:
    """Save everything a rollout from here depends on (module docstring)."""
    w = plant.world
    return Checkpoint(
        w.save(),
        {k: copy.deepcopy(v) for k, v in vars(plant).items() if k not in _PLANT_SHARED},
        {k: copy.deepcopy(v) for k, v in vars(plant._senses).items() if k not in _SENSES_SHARED},
        {k: copy.deepcopy(getattr(w, k)) for k in _WORLD_FIELDS},
    )


def restore(plant: PybulletPlant, cp: Checkpoint) -> None:
    """Put ``plant`` back in ``cp`` (copies again: the checkpoint can be restored many times)."""
    w = plant.world
    w._p.restoreState(stateId=cp.state_id, physicsClientId=w.cid)
    for k, v in cp.plant.items():
        setattr(plant, k, copy.deepcopy(v))
    for k, v in cp.senses.items():
        setattr(plant._senses, k, copy.deepcopy(v))
    friction, slope = cp.world["friction"], cp.world["slope_deg"]
    for k, v in cp.world.items():
        setattr(w, k, copy.deepcopy(v))
    # neither is part of a saved state: force both to be sent again
    w.friction, w.slope_deg = math.nan, math.nan
    w.set_friction(friction)
    w.set_slope(slope)


def release(plant: PybulletPlant, cp: Checkpoint) -> None:
    """Free the PyBullet saved state of ``cp`` (the world keeps every state until then)."""
    plant.world._p.removeState(cp.state_id, physicsClientId=plant.world.cid)


@dataclass
class StepOutcome:
    """One decision of a rollout."""

    mode: str
    chosen_by: str  # "mode" (the rollout's) or "expert" (the tail)
    fault: str
    position_m: float
    progress_m: float
    components: tuple[float, ...]
    reward: float


@dataclass
class Rollout:
    """A rollout of one mode from one state."""

    mode: str
    steps: list[StepOutcome] = field(default_factory=list)
    gamma: float = 0.8

    @property
    def fault(self) -> str:
        """The first fault of the rollout ('' none)."""
        return next((s.fault for s in self.steps if s.fault), "")

    @property
    def discounted_reward(self) -> float:
        """``Σ_t γ^t r_t`` over the rollout's decisions."""
        return math.fsum(self.gamma**t * s.reward for t, s in enumerate(self.steps))

    @property
    def permitted(self) -> bool:
        """No fault and a positive discounted reward."""
        return not self.fault and self.discounted_reward > 0.0


def decide(
    plant: PybulletPlant, graph: FeasibilityGraph, target: str, reward_cfg: RewardConfig
) -> tuple[StepOutcome, Observation | None]:
    """Run one decision in ``target`` (transition path, then a unit step), as an episode does.

    The label is physics only: −1 on a fault, else 0 (module docstring). The observation
    is None when the plant refused the primitive before it moved (a foothold out of reach:
    a ``joint-tracking`` fault).
    """
    trans_j = 0.0
    fault = ""
    out = None
    for prim in graph.path_to_mode(plant.posture, target).primitives:
        out = plant.execute(prim)
        fault = _fault_of(out, prim)
        trans_j += out.energy_j if math.isfinite(out.energy_j) else 0.0
        if fault:
            break
    mob_j = 0.0
    if not fault:
        prim = graph.mobility_primitive(target)
        out = plant.execute(prim)
        fault = _fault_of(out, prim)
        mob_j = out.energy_j if math.isfinite(out.energy_j) else 0.0
    assert out is not None
    obs = out.observation  # None: a stride refused before it started (unreachable foothold)
    moved = out.distance_m if math.isfinite(out.distance_m) else 0.0
    facts = step_facts(
        label=-1 if fault else 0,
        trace=obs.trace if obs is not None else np.zeros((0, 0)),
        names=obs.names if obs is not None else (),
        transition_j=trans_j,
        progress_m=moved,
        mobility_j=mob_j,
    )
    comps = reward_components(facts, reward_cfg)
    return StepOutcome(target, "mode", fault, plant.position_m, moved, comps, math.fsum(comps)), obs


def rollout(
    plant: PybulletPlant,
    graph: FeasibilityGraph,
    mode: str,
    plan: ExpertPlan,
    reward_cfg: RewardConfig,
    *,
    horizon: int = 3,
    expert_tail: int = 0,
    gamma: float = 0.8,
    goal_m: float = math.inf,
) -> Rollout:
    """Run ``mode`` for ``horizon`` decisions, then the expert for ``expert_tail``.

    Stops at the first fault, or when the body reaches ``goal_m``. The plant is left
    where the rollout ended (:func:`restore` it for the next one).
    """
    r = Rollout(mode, gamma=gamma)
    for t in range(horizon + expert_tail):
        target = mode if t < horizon else plan.mode_at(plant.position_m)
        step, _ = decide(plant, graph, target, reward_cfg)
        step.chosen_by = "mode" if t < horizon else "expert"
        r.steps.append(step)
        if step.fault or plant.position_m >= goal_m:
            break
    return r
