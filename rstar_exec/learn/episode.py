"""One episode on the PyBullet robot with a mode selector (seed 000 Alg. 1, the data side).

Per decision: the selector sees the state (features of the last primitive's observation),
the current mode and the observation, and names a mode; if it differs, the executive walks
the graph's transition path to it (each transition one primitive); then one unit mobility
primitive of that mode. The decision's record carries every reward component
(``reward.py``): the transition path's energy is the mode-change term, the mobility step
gives the progress, tilt, roughness and J/m terms.

Labels (seed 000's operator annotation): −1 when a primitive faults (the plant's fault or
``faults.check_physics``: fall, tip-over, stuck) or the expert marks the mode dangerous at
that place; +1 when the expert's plan permits the mode there and nothing faulted; 0 with
no plan (unannotated data). The episode is done on a fault, at the course's end
(``scenario.length_m``) or after ``max_decisions``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from rstar_exec.executive.faults import check_physics
from rstar_exec.learn.features import features, zero_observation
from rstar_exec.learn.reward import COMPONENTS, reward_components, step_facts
from rstar_exec.learn.transitions import EpisodeSteps

if TYPE_CHECKING:
    from rstar_exec.feasibility_graph import FeasibilityGraph
    from rstar_exec.feasibility_graph.model import Primitive
    from rstar_exec.learn.expert import ExpertPlan
    from rstar_exec.learn.reward import RewardConfig
    from rstar_exec.sim.observation import Observation
    from rstar_exec.sim.plant import Outcome
    from rstar_exec.sim.scenario import Scenario


@dataclass(frozen=True, slots=True)
class Decision:
    """What a selector sees before a decision.

    Attributes:
        features: the state vector of the last primitive (``features.FEATURE_NAMES``).
        mode: the current mode's index (None: in no mode yet).
        observation: the last primitive's observation.
        position_m: the body's position along the course (the operator sees the robot
            on the site; the learned selectors ignore it).
        last_cost_j_per_m: the J/m of the last mobility step (None before the first).
    """

    features: np.ndarray
    mode: int | None
    observation: Observation
    position_m: float
    last_cost_j_per_m: float | None


class Selector(Protocol):
    """A mode selector: a decision in, a mode index (the dictionary's order) out."""

    name: str

    def choose(self, decision: Decision) -> int:
        """Return the mode for the next unit step."""
        ...


@dataclass
class PrimitiveRow:
    """One executed primitive (for :class:`EpisodeSteps`)."""

    x_m: float
    time_s: float
    duration_s: float
    energy_j: float
    mode: str
    abs_pitch_deg: float
    abs_roll_deg: float
    abs_torque_nm: float
    fault: str


@dataclass
class StepRecord:
    """One decision: the FQI sample and the raw observation behind it."""

    S: np.ndarray
    C: int
    components: tuple[float, ...]
    R: float
    S_next: np.ndarray
    done: bool
    label: int
    fault: str
    position_m: float
    progress_m: float
    energy_j: float
    transition_j: float
    duration_s: float
    observation: Observation  # after the step (what S_next is computed from)


@dataclass
class EpisodeResult:
    """What :func:`run_episode` returns."""

    records: list[StepRecord]
    steps: EpisodeSteps
    completed: bool
    extras: dict[str, Any] = field(default_factory=dict)


def _abs_mean_deg(obs: Observation, name: str) -> float:
    if len(obs.trace) == 0:
        return 0.0
    return float(np.degrees(np.abs(obs.channel(name)).mean()))


def _torque(obs: Observation) -> float:
    if len(obs.trace) == 0:
        return 0.0
    cols = [i for i, n in enumerate(obs.names) if n.startswith("limb_torque_nm_")]
    return float(np.abs(obs.trace[:, cols]).mean())


def _fault_of(out: Outcome, prim: Primitive) -> str:
    if out.fault is not None:
        return str(out.fault)
    f = check_physics(out, prim)
    if f is not None:
        return f.kind
    if not (math.isfinite(out.energy_j) and math.isfinite(out.duration_s)):
        return "bad-measurement"
    return ""


def run_episode(
    scenario: Scenario,
    graph: FeasibilityGraph,
    selector: Selector,
    *,
    reward_cfg: RewardConfig,
    seed: int,
    kind: str,
    plan: ExpertPlan | None = None,
    max_decisions: int = 60,
    start_mode: str = "DRIVE",
    length_m: float | None = None,
) -> EpisodeResult:
    """Run one episode on a fresh PyBullet plant (see the module docstring).

    Args:
        scenario: the course (a terrain scenario).
        graph: the feasibility graph.
        selector: who chooses the modes.
        reward_cfg: the reward's weights.
        seed: the plant's noise seed.
        kind: the episode's kind (``transitions.KINDS``).
        plan: the expert's plan, for the labels (None: unannotated, label 0).
        max_decisions: the step budget.
        start_mode: the mode the robot starts in (its stance).
        length_m: where the goal is (default: the scenario's length).
    """
    from rstar_exec.sim.pybullet.plant import PybulletPlant

    modes = tuple(graph.modes)
    goal = scenario.length_m if length_m is None else length_m
    plant = PybulletPlant(scenario, graph, seed, posture=graph.mode_posture(start_mode))
    obs = zero_observation(start_mode, plant.posture)
    x = features(obs)
    rows: list[PrimitiveRow] = []
    records: list[StepRecord] = []
    last_cost: float | None = None
    completed = False

    def run(prim: Primitive) -> tuple[Outcome, str]:
        out = plant.execute(prim)
        o = out.observation
        assert o is not None  # the PyBullet plant always senses
        fault = _fault_of(out, prim)
        e = out.energy_j if math.isfinite(out.energy_j) else 0.0
        rows.append(
            PrimitiveRow(
                plant.position_m,
                plant.time_s,
                out.duration_s,
                e,
                prim.mode or "",
                _abs_mean_deg(o, "pitch_rad"),
                _abs_mean_deg(o, "roll_rad"),
                _torque(o),
                fault,
            )
        )
        return out, fault

    for t in range(max_decisions):
        mode_now = graph.posture(plant.posture).mode
        here = plant.position_m
        c = int(
            selector.choose(
                Decision(x, modes.index(mode_now) if mode_now else None, obs, here, last_cost)
            )
        )
        if not 0 <= c < len(modes):
            raise ValueError(f"selector {selector.name} chose mode index {c}")
        target = modes[c]
        trans_j = trans_s = 0.0
        fault = ""
        out: Outcome | None = None
        for prim in graph.path_to_mode(plant.posture, target).primitives:
            out, fault = run(prim)
            trans_j += rows[-1].energy_j
            trans_s += out.duration_s
            if fault:
                break
        if not fault:
            out, fault = run(graph.mobility_primitive(target))
        assert out is not None and out.observation is not None
        step_obs = out.observation
        moved = out.distance_m if math.isfinite(out.distance_m) else 0.0
        mob_j = rows[-1].energy_j if rows[-1].mode else 0.0
        if fault or (plan is not None and plan.dangerous(here, target)):
            label = -1
        else:
            label = 1 if plan is not None else 0
        facts = step_facts(
            label=label,
            # the trace as the dataset stores it (float32), so a re-score of the file
            # (``dataset.load_dataset(reward=...)``) gives back this reward, to rounding
            trace=np.asarray(step_obs.trace, np.float32),
            names=step_obs.names,
            transition_j=trans_j,
            progress_m=moved,
            mobility_j=mob_j,
        )
        cost = facts.cost_j_per_m
        comps = reward_components(facts, reward_cfg)
        completed = not fault and plant.position_m >= goal
        done = bool(fault) or completed or t == max_decisions - 1
        x_next = features(step_obs)
        records.append(
            StepRecord(
                S=x,
                C=c,
                components=comps,
                R=math.fsum(comps),
                S_next=x_next,
                done=done,
                label=label,
                fault=fault,
                position_m=plant.position_m,
                progress_m=moved,
                energy_j=trans_j + mob_j,
                transition_j=trans_j,
                duration_s=trans_s + out.duration_s,
                observation=step_obs,
            )
        )
        x, obs, last_cost = x_next, step_obs, cost
        if done:
            break
    steps = EpisodeSteps.build(
        scenario.scenario,
        seed,
        kind,
        selector.name,
        completed,
        **{k: [getattr(r, k) for r in rows] for k in PrimitiveRow.__dataclass_fields__},
    )
    return EpisodeResult(records, steps, completed)


REWARD_NAMES = COMPONENTS
