"""Command handlers, dispatched by dictionary category then mnemonic (closed dict literals).

Each handler takes the executive and one plan step and returns ``None`` (completed) or
a :class:`Fault`. A test holds the tables' keys equal to the dictionary's categories and
mnemonics, so a command the dictionary adds cannot go unhandled silently.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from rstar_exec.executive import selection
from rstar_exec.executive.decisions import (
    PolicyView,
    max_unit_steps,
    policy_effects,
    traverse_done,
    unit_cost,
)
from rstar_exec.executive.eventlog import Event
from rstar_exec.executive.faults import Fault, ProgressMark, check_budgets, check_progress

if TYPE_CHECKING:
    from rstar_exec.executive.runner import Executive, Step

Handler = Callable[["Executive", "Step"], Fault | None]


def _view(agent: Any) -> PolicyView:
    return PolicyView(agent.action, dict(agent.q), dict(agent.lower_bounds))


def _move(ex: Executive, goal_m: float, mode: str, agent: Any | None) -> Fault | None:
    """Algorithm 1's main loop: unit steps until ``d >= Δ`` (R* picks the mode if given).

    With ``agent`` None this is manual operation: every step in ``mode``, nothing learned.
    Under LEARNED the model picks each step's mode (R* is not fed); under GUARDED R* picks
    it inside the model's permitted set (``agent`` is then a ``GuardedRStar``).
    """
    graph, ob, b = ex.graph, ex.onboard, ex.budgets
    active, fault = selection.current(ex) if agent is not None else (None, None)
    if fault is not None:
        return fault
    kind = "RSTAR" if active is None or active.learned is None else active.selector
    learned = kind == "LEARNED"
    seen: selection.Assessment | None = None  # what the model said of the step to come
    start_mode = mode
    if kind == "GUARDED" and agent is not None and active is not None:
        agent = _guarded(agent)
        if ex.last_observation is not None:
            # something was sensed already: the gate applies before the first step, and
            # before walking into the reference's posture (it may be forbidden)
            seen, fault = _guarded_enter(ex, active, agent)
            if fault is not None:
                return fault
            start_mode = agent.action
    entered = False  # LEARNED decided before the first step (and before any posture walk)
    if learned and ex.last_observation is not None:
        # something was sensed already: as under GUARDED, the model decides before the
        # robot walks into the reference's posture (that posture may be the forbidden one)
        seen, start_mode, fault = _learned_enter(ex, active, mode)
        if fault is not None:
            return fault
        entered = True
    if ex.plant.posture != graph.mode_posture(start_mode):
        fault = ex.goto_posture(graph.mode_posture(start_mode))
        if fault is not None:
            return fault
    ob.mode = start_mode
    start_d, start_t = ob.distance_m, ob.time_s
    mark = ProgressMark(0.0, 0.0)
    unit = graph.mobility_primitive(mode)
    cap = max_unit_steps(goal_m, unit.distance_m, b.no_progress_time_s, unit.duration_s)
    for taken in range(cap):
        d = ob.distance_m - start_d
        if traverse_done(d, goal_m):
            return None
        # A model never chooses blind: with nothing sensed yet (posture transitions bring
        # no DEM) the first step runs in the reference mode, and the decisions start from
        # what it sensed; a plant whose steps bring no DEM faults at the next decision.
        if learned and (taken > 0 or ex.last_observation is not None):
            if not (entered and taken == 0):
                seen, fault = _learned_switch(ex, active, d)
                if fault is not None:
                    return fault
            current = ob.mode or mode
        else:
            current = agent.action if agent is not None else mode
        prim = graph.mobility_primitive(current)
        ob.mode = current
        q_now = None if agent is None or learned else agent.q
        outcome, fault = ex.run_primitive(prim, unit_step=True)
        if fault is not None:
            if outcome is not None:
                ex.record(prim, outcome, q=q_now, model=seen)
            return fault
        d = ob.distance_m - start_d
        # C = energy / max(ξ, ξ_min): no division by zero, never negative.
        cost = unit_cost(outcome.energy_j, outcome.distance_m, b.xi_min_m)
        if agent is None or learned:
            # LEARNED: R* is not fed. Its update would credit this mode's J/m to R*'s own
            # action, which did not run; its bounds stay as they were (docs/executive.md).
            ex.record(prim, outcome, cost=cost, model=seen)
        else:
            before = _view(agent)
            if kind == "GUARDED" and active is not None:
                nxt, fault = _guarded_update(ex, active, agent, cost, traverse_done(d, goal_m))
                if fault is not None:
                    ex.record(prim, outcome, cost=cost, q=before.q, model=seen)
                    return fault
            else:
                agent.update(cost)
            after = _view(agent)
            ob.lower_bounds.update(after.lower_bounds)
            ex.record(prim, outcome, cost=cost, q=after.q, model=seen)
            if kind == "GUARDED":
                seen = nxt
            ex.apply(
                policy_effects(
                    before,
                    after,
                    reference=agent.reference,
                    cost=cost,
                    odometer_m=ob.distance_m,
                    traverse_m=d,
                    selector=kind,
                    gate=seen.by_mode(graph.modes) if kind == "GUARDED" and seen else None,
                )
            )
            if after.action != before.action:
                _count_switch(ex, before.action, after.action)
                # Transitions: energy and time count, but are not fed to update.
                fault = ex.goto_posture(graph.mode_posture(after.action))
                if fault is not None:
                    return fault
        if ob.settings.get("fault_protection", True):
            mark, fault = check_progress(
                mark,
                ob.time_s - start_t,
                ob.distance_m - start_d,
                b.no_progress_distance_m,
                b.no_progress_time_s,
            )
            if fault is not None:
                return fault
    return Fault(
        "no-progress",
        f"{cap} unit steps without reaching {goal_m} m",
        {"steps": cap, "goal_m": goal_m},
    )


def _guarded(agent: Any) -> Any:
    """The TRAVERSE's fresh R* as GUARDED: the same reference, bounds and parameters."""
    from rstar_exec.policy.guarded import GuardedRStar

    return GuardedRStar(agent)


def _guarded_update(
    ex: Executive, active: Any, agent: Any, cost: float, done: bool
) -> tuple[selection.Assessment | None, Fault | None]:
    """GUARDED after a step: the gate on what it sensed decides the next one (eq. 18 ∩ P).

    At the goal no step is chosen: R* still learns from this one, and an empty permitted
    set calls no operator (the next command's first decision is gated again).
    """
    seen, fault = selection.assess(active, ex.last_observation)
    if fault is not None or seen is None:
        return None, fault
    n = len(ex.graph.modes)
    if seen.gate.operator_call:
        if not done:
            return seen, selection.operator_call(seen, ex.graph.modes, active.selector)
        agent.update(cost, (True,) * n, tuple(range(n)))
        return None, None
    agent.update(cost, seen.permitted, seen.rank)
    return seen, None


def _count_switch(ex: Executive, from_mode: str, to_mode: str) -> None:
    ex.onboard.switches.append(
        {
            "cmd_index": ex.cmd_index,
            "at_m": ex.onboard.distance_m,
            "from_mode": from_mode,
            "to_mode": to_mode,
        }
    )


def _guarded_enter(
    ex: Executive, active: Any, agent: Any
) -> tuple[selection.Assessment | None, Fault | None]:
    """GUARDED before a TRAVERSE's first step, when something was sensed already.

    The caller walks to the chosen mode's posture; a change from the mode the robot is in
    is a GUARDED ``MODE_SWITCH`` (counted as R*'s switches are).
    """
    seen, fault = selection.assess(active, ex.last_observation)
    if fault is not None or seen is None:
        return None, fault
    if seen.gate.operator_call:
        return seen, selection.operator_call(seen, ex.graph.modes, active.selector)
    agent.enter(seen.permitted, seen.rank)
    now = ex.onboard.mode
    if agent.action != agent.reference and agent.action != now:
        ex.emit(
            Event.MODE_SWITCH,
            from_mode=now,
            to_mode=agent.action,
            selector=active.selector,
            product=active.product,
            reference=agent.reference,
            odometer_m=ex.onboard.distance_m,
            traverse_m=0.0,
            q=agent.q,
            lower_bounds=agent.lower_bounds,
            gate=seen.by_mode(ex.graph.modes),
        )
        _count_switch(ex, str(now), agent.action)
    return seen, None


def _learned_choice(
    ex: Executive, active: Any
) -> tuple[selection.Assessment | None, str | None, Fault | None]:
    """The model's mode on what was last sensed (None with no fault: nothing to do)."""
    seen, fault = selection.assess(active, ex.last_observation)
    if fault is not None or seen is None:
        return None, None, fault
    chosen, fault = selection.learned_mode(active, seen, ex.onboard.mode, ex.graph.modes)
    if fault is None and chosen is None:
        fault = selection.operator_call(seen, ex.graph.modes, active.selector)
    return seen, chosen, fault


def _learned_switched(
    ex: Executive,
    active: Any,
    chosen: str,
    traverse_m: float,
    seen: selection.Assessment | None,
    **extra: Any,
) -> None:
    """Record a LEARNED change of mode: the ``MODE_SWITCH`` event and the switch count.

    The event carries the gate that chose it (``gate``: P(Q > 0) and Q̄ per mode).
    """
    ob = ex.onboard
    if seen is not None:
        extra["gate"] = seen.by_mode(ex.graph.modes)
    ex.emit(
        Event.MODE_SWITCH,
        from_mode=ob.mode,
        to_mode=chosen,
        selector=active.selector,
        product=active.product,
        **extra,
        odometer_m=ob.distance_m,
        traverse_m=traverse_m,
    )
    _count_switch(ex, str(ob.mode), chosen)


def _learned_enter(
    ex: Executive, active: Any, reference: str
) -> tuple[selection.Assessment | None, str, Fault | None]:
    """LEARNED before a TRAVERSE's first step, when something was sensed already.

    Returns the mode to start in; the caller walks to its posture. As for GUARDED, a mode
    other than the reference and the one the robot is in is a ``MODE_SWITCH``.
    """
    seen, chosen, fault = _learned_choice(ex, active)
    if fault is not None or chosen is None:
        return seen, reference, fault
    if chosen != reference and chosen != ex.onboard.mode:
        _learned_switched(ex, active, chosen, 0.0, seen, reference=reference)
    return seen, chosen, None


def _learned_switch(
    ex: Executive, active: Any, traverse_m: float
) -> tuple[selection.Assessment | None, Fault | None]:
    """Let the learned selector pick this step's mode; walk the graph there if it changed."""
    seen, chosen, fault = _learned_choice(ex, active)
    if fault is not None or chosen is None or chosen == ex.onboard.mode:
        return seen, fault
    _learned_switched(ex, active, chosen, traverse_m, seen)
    # the same transition path R*'s switches walk (energy and time count)
    return seen, ex.goto_posture(ex.graph.mode_posture(chosen))


def selector_set(ex: Executive, step: Step) -> Fault | None:
    """SELECTOR_SET(selector, product, model_sha256): load, check and record the selector."""
    record = {
        "selector": str(step.args["selector"]),
        "product": str(step.args.get("product") or ""),
        "sha256": str(step.args.get("model_sha256") or ""),
    }
    active, fault = selection.activate(ex.products_dir, record, ex.dictionary, ex.graph)
    if fault is not None:
        return fault
    ex.selector = active
    ex.onboard.selector = None if active.selector == "RSTAR" else record
    ex.emit(
        Event.SELECTOR_SET,
        selector=active.selector,
        product=active.product or "-",
        sha256=active.sha256,
    )
    return None


def traverse(ex: Executive, step: Step) -> Fault | None:
    """TRAVERSE(distance_m, mode): a fresh R* latched on the mode, current learned bounds."""
    from rstar_exec.policy import RStar, RStarConfig

    p = ex.onboard.params
    agent = RStar(
        ex.onboard.lower_bounds,
        reference=step.args["mode"],
        config=RStarConfig(alpha=p["alpha"], delta=p["delta"], lam=p["lam"], rho=p["rho"]),
        actions=ex.graph.modes,
    )
    return _move(ex, float(step.args["distance_m"]), step.args["mode"], agent)


def set_distance_goal(ex: Executive, step: Step) -> Fault | None:
    """SET_DISTANCE_GOAL(mode, distance_m): manual, exactly this mode, no learning."""
    return _move(ex, float(step.args["distance_m"]), step.args["mode"], None)


def goto_posture(ex: Executive, step: Step) -> Fault | None:
    """GOTO_POSTURE(posture) along the cheapest graph path."""
    return ex.goto_posture(step.args["posture"])


def set_params(ex: Executive, step: Step) -> Fault | None:
    """RSTAR_SET_PARAMS: change α, δ, λ, ρ for the following TRAVERSE commands."""
    names = {"alpha": "alpha", "delta": "delta", "lambda": "lam", "rho": "rho"}
    for arg, key in names.items():
        if step.args.get(arg) is not None:
            ex.onboard.params[key] = float(step.args[arg])
    shown = ", ".join(f"{k}={v:g}" for k, v in ex.onboard.params.items())
    ex.emit(Event.PARAMS_SET, params=shown, values=dict(ex.onboard.params))
    return None


def set_lower_bound(ex: Executive, step: Step) -> Fault | None:
    """RSTAR_SET_LOWER_BOUND(mode, value_j_per_m): ground sets C̄ of one mode."""
    mode, new = step.args["mode"], float(step.args["value_j_per_m"])
    old = ex.onboard.lower_bounds[mode]
    ex.onboard.lower_bounds[mode] = new
    ex.emit(Event.LOWER_BOUND_UPDATE, mode=mode, old=old, new=new, source="ground")
    return None


def reset_bounds(ex: Executive, step: Step) -> Fault | None:
    """RSTAR_RESET_BOUNDS: back to the graph's ground-verified figures."""
    for mode, new in ex.graph.lower_bounds().items():
        old = ex.onboard.lower_bounds[mode]
        ex.onboard.lower_bounds[mode] = float(new)
        ex.emit(Event.LOWER_BOUND_UPDATE, mode=mode, old=old, new=float(new), source="reset")
    return None


def _hold(ex: Executive, duration_s: float) -> Fault | None:
    ex.onboard.time_s += duration_s
    b = ex.budgets
    return check_budgets(ex.onboard.energy_j, ex.onboard.time_s, b.energy_j, b.time_s)


def wait(ex: Executive, step: Step) -> Fault | None:
    """WAIT(duration_s): hold still (time counts against the sol budget)."""
    return _hold(ex, float(step.args["duration_s"]))


def imu_calibrate(ex: Executive, step: Step) -> Fault | None:
    """IMU_CALIBRATE(duration_s): rest on the sled (precondition STOWED) for the time."""
    return _hold(ex, float(step.args["duration_s"]))


def stop(ex: Executive, step: Step) -> Fault | None:
    """STOP: end the sequence after this command; the robot holds its posture."""
    ex.stop_requested = True
    return None


def downlink(ex: Executive, step: Step) -> Fault | None:
    """DOWNLINK: queue a product (recorded as an event with the running figures).

    ``DEM`` writes the last DEM the robot made (``dem_<n>.npy`` and ``.png``, numbered by
    the command) into the run directory; a plant that cannot see has none to send.
    """
    ob = ex.onboard
    product = step.args.get("product") or "SUMMARY"
    files: list[str] = []
    if product == "DEM" and ex.last_observation is not None and ex.out_dir is not None:
        from rstar_exec.executive.dem_product import write_dem_product

        files = write_dem_product(
            ex.out_dir,
            f"dem_{step.index:04d}",
            ex.last_observation,
            f"sol {ex.sol} command {step.index}: DEM at {ob.distance_m:.2f} m",
        )
    ex.emit(
        Event.DOWNLINK,
        product=product,
        files=files,
        priority=step.args.get("priority") or 5,
        label=step.args.get("label") or "",
        odometer_m=ob.distance_m,
        energy_j=ob.energy_j,
        time_s=ob.time_s,
    )
    return None


def _setting(key: str, arg: str) -> Handler:
    def handler(ex: Executive, step: Step) -> Fault | None:
        ex.onboard.settings[key] = step.args[arg]
        return None

    handler.__doc__ = f"Store the on-board setting {key} from argument {arg}."
    return handler


def set_gains(ex: Executive, step: Step) -> Fault | None:
    """SET_CONTROLLER_GAINS(mode, kp, kd): stored for the mode (manual operation)."""
    mode = step.args["mode"]
    ex.onboard.settings[f"kp_{mode}"] = float(step.args["kp"])
    ex.onboard.settings[f"kd_{mode}"] = float(step.args["kd"])
    return None


HANDLERS: dict[str, dict[str, Handler]] = {
    "mobility": {"TRAVERSE": traverse},
    "posture": {"GOTO_POSTURE": goto_posture},
    "rstar": {
        "RSTAR_SET_PARAMS": set_params,
        "RSTAR_SET_LOWER_BOUND": set_lower_bound,
        "RSTAR_RESET_BOUNDS": reset_bounds,
        "SELECTOR_SET": selector_set,
    },
    "system": {
        "WAIT": wait,
        "STOP": stop,
        "DOWNLINK": downlink,
        "IMU_CALIBRATE": imu_calibrate,
        "FAULT_PROTECTION": _setting("fault_protection", "enabled"),
    },
    "manual": {
        "SET_DISTANCE_GOAL": set_distance_goal,
        "SET_ARTICULATION": _setting("articulation", "enabled"),
        "SET_CONTROLLER_GAINS": set_gains,
    },
}
"""Category -> mnemonic -> handler."""


def dispatch(ex: Executive, step: Step) -> Fault | None:
    """Run one command through its category's table (an unhandled one is a fault, not a crash)."""
    category = ex.dictionary.commands[step.name].category
    handler = HANDLERS.get(category, {}).get(step.name)
    if handler is None:
        return Fault(
            "no-path", f"no handler for {category} command {step.name}", {"category": category}
        )
    return handler(ex, step)
