"""The runs of ``rstar learn evaluate``: AC, MC and R* on PyBullet over the test obstacles.

Per scenario and seed, three episodes on fresh plants with the same noise seed:

- **AC**: the learned selector of the model product (``LearnedSelector``);
- **MC**: the expert's manual control. It flies the plan's mode per piece, which is what
  the manual sequence (``rstar learn manual-sequence``) commands; like the sequence it
  ends where the plan finds the ground impassable, and then the run is not completed;
- **RSTAR**: seed 002's R* on energy feedback alone, started in DRIVE.

The obstacle window of the tables (seed 000: start and end defined spatially) is where the
expert's figures depart from flat ground, widened by one piece either side.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from rstar_exec.learn.transitions import EpisodeSteps

SELECTOR_KINDS = {"AC": "autonomous", "MC": "expert", "RSTAR": "rstar"}
FLAT_RISE_M = 0.01  # figures below these are flat ground for the window
FLAT_SLOPE_DEG = 1.0


@dataclass(frozen=True)
class EvalTask:
    """One evaluation episode (picklable)."""

    scenario: str
    selector: str
    seed: int
    model: str
    max_decisions: int
    length_m: float | None


def plan_evaluation(
    scenarios: tuple[str, ...],
    seeds: int,
    model: str,
    max_decisions: int,
    length_m: float | None,
) -> list[EvalTask]:
    """Return the evaluation's episodes in report order."""
    return [
        EvalTask(s, sel, seed, model, max_decisions, length_m)
        for s in scenarios
        for seed in range(seeds)
        for sel in SELECTOR_KINDS
    ]


def obstacle_window(plan: Any, length_m: float) -> tuple[float, float]:
    """Return the (start, end) of the stretch where the ground is not flat."""
    rough = [
        p
        for p in plan.pieces
        if p.figures.rise_m > FLAT_RISE_M
        or p.figures.drop_m > FLAT_RISE_M
        or p.figures.slope_deg > FLAT_SLOPE_DEG
        or p.figures.cross_deg > FLAT_SLOPE_DEG
    ]
    if not rough:
        return 0.0, length_m
    seg = plan.pieces[0].end_m - plan.pieces[0].start_m
    start = max(0.0, rough[0].start_m - seg)
    end = min(length_m, rough[-1].end_m + seg)
    return (start, end) if end > start else (0.0, length_m)


def run_eval_task(task: EvalTask) -> EpisodeSteps:
    """Run one evaluation episode on PyBullet and return its per-step record."""
    from rstar_exec.dictionary import load_dictionary
    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.learn.episode import run_episode
    from rstar_exec.learn.expert import plan_course
    from rstar_exec.learn.product import load_model
    from rstar_exec.learn.reward import load_reward_config
    from rstar_exec.learn.selector import LearnedSelector
    from rstar_exec.learn.selectors import ExpertSelector, LearnedAdapter, RStarSelector
    from rstar_exec.sim.scenario import load_scenario

    graph, dictionary = load_graph(), load_dictionary()
    scenario = load_scenario(task.scenario, plant="pybullet")
    plan = plan_course(scenario, graph)
    goal = scenario.length_m if task.length_m is None else task.length_m
    stop = None
    selector: Any
    if task.selector == "AC":
        product = load_model(task.model, dictionary, graph)
        selector = LearnedAdapter(LearnedSelector.from_product(product))
    elif task.selector == "MC":
        selector = ExpertSelector(plan)
        stop = plan.impassable_from()
    else:
        selector = RStarSelector(graph, dictionary)
    result = run_episode(
        scenario,
        graph,
        selector,
        reward_cfg=load_reward_config(),
        seed=task.seed,
        kind=SELECTOR_KINDS[task.selector],
        plan=plan,
        max_decisions=task.max_decisions,
        length_m=min(goal, stop) if stop is not None and stop > 0 else goal,
    )
    steps = result.steps
    if stop is not None and stop < goal and len(steps.x_m):
        # the manual sequence ended before the course did: not a completed traverse
        fields = ("x_m", "time_s", "duration_s", "energy_j", "mode")
        extra = ("abs_pitch_deg", "abs_roll_deg", "abs_torque_nm", "fault")
        steps = EpisodeSteps.build(
            steps.scenario,
            steps.seed,
            steps.kind,
            steps.selector,
            False,
            **{k: getattr(steps, k) for k in (*fields, *extra)},
        )
    return steps
