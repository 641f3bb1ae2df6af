"""The traverse loop of docs/algorithms.md, "The loop around it", batched and scalar.

For each reference leg (a TRAVERSE of ``distance_m`` in ``mode``): while the distance
travelled is short of the goal, run one unit primitive of the current mode, form
``C = energy / max(xi, xi_min)``, inject the noise level into ``C``, update the policy
(not on a dropout), and when its action changes run the graph's transition path (its
energy counts in the total, it is never fed to ``update``). The R* family starts each leg
afresh with the leg's mode as reference and the lower bounds learned so far; bandits have
no reference and carry on. A run ends early on a plant fault or after
``max_steps_per_leg`` steps in one leg (stalled).

:func:`traverse_batch` advances all runs of a chunk in lockstep (numpy);
:func:`traverse_scalar` is the plain loop over the scalar policy and plant, the same
runs, equal to it run for run (tests hold them to it).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from rstar_exec.feasibility_graph import FeasibilityGraph, GraphPath
from rstar_exec.policy import batched as batched_policies
from rstar_exec.policy.factory import make_policy
from rstar_exec.policy.rstar import RStar
from rstar_exec.sim.noise import (
    NoiseLevel,
    NoiseStream,
    ScalarNoiseStream,
    perturb,
    perturb_scalar,
)
from rstar_exec.sim.plants import make_plant
from rstar_exec.sim.scenario import MODES, Scenario
from rstar_exec.sim.surrogate import BatchSurrogate
from rstar_exec.sim.terrain import FAULT_CODES
from vv.campaign import Campaign, PolicyEntry
from vv.worlds import (
    NOISE_STREAM,
    PLANT_STREAM,
    POLICY_STREAM,
    ChunkWorlds,
    chunk_worlds,
    stream_rng,
    transition_tables,
)

RSTAR_FAMILY = frozenset({"rstar", "epsilon-rstar"})
OTHER_FAULT = len(FAULT_CODES)  # a plant fault the surrogate does not know (e.g. PyBullet's)
_FAULT_INDEX = {name: i for i, name in enumerate(FAULT_CODES) if name is not None}
_MODE_INDEX = {m: i for i, m in enumerate(MODES)}


@dataclass(frozen=True, slots=True)
class RunMetrics:
    """Per-run results of one (policy, noise level) cell, all arrays of length n."""

    runs: np.ndarray
    final_energy_j: np.ndarray
    mobility_energy_j: np.ndarray  # the part spent in mobility primitives (no transitions)
    final_distance_m: np.ndarray
    duration_s: np.ndarray
    steps: np.ndarray
    switches: np.ndarray
    completed: np.ndarray
    stalled: np.ndarray
    fault: np.ndarray
    leave_m: np.ndarray  # distance of the first switch away from a leg's reference
    return_m: np.ndarray  # distance of the first return to it after that
    mode_distance_m: np.ndarray  # (n, M) distance made in each mode
    # The costs handed to the policy's update (after noise; dropouts excluded), J/m:
    # their sum and their count, so a report can show what the policy saw.
    seen_cost_sum: np.ndarray
    seen_costs: np.ndarray


@dataclass(frozen=True, slots=True)
class BatchResult:
    """Metrics plus the raw traces ``(T, n)`` after every phase.

    The traces are distance and energy (total and mobility only).
    """

    metrics: RunMetrics
    trace_d: np.ndarray
    trace_e: np.ndarray
    trace_m: np.ndarray


def initial_lower_bounds(campaign: Campaign, graph: FeasibilityGraph) -> dict[str, float]:
    """Return the C-bar the policies start from: the campaign's, else the graph's."""
    lb = campaign.lower_bounds if campaign.lower_bounds is not None else graph.lower_bounds()
    return {m: float(lb[m]) for m in MODES}


def traverse_batch(
    campaign: Campaign,
    scenario: Scenario,
    graph: FeasibilityGraph,
    entry: PolicyEntry,
    level: NoiseLevel,
    runs: Sequence[int],
    worlds: ChunkWorlds | None = None,
) -> BatchResult:
    """Run the runs ``runs`` of one cell in lockstep and return their metrics and traces.

    ``worlds``: the runs' shared world streams (built here when not given).
    """
    if worlds is None:
        worlds = chunk_worlds(campaign.master_seed, runs)
    run_ids = np.asarray(worlds.runs, dtype=np.int64)
    n = len(run_ids)
    seed = campaign.master_seed
    loop = campaign.loop
    tt = transition_tables(graph)
    plant = BatchSurrogate(scenario, graph, worlds.plant)
    noise = NoiseStream(worlds.noise)
    spec = entry.policy
    family = spec.name in RSTAR_FAMILY
    bounds: dict[str, object] = dict(initial_lower_bounds(campaign, graph))
    policy = None
    if not family:
        policy = batched_policies.make_batched_policy(
            spec,
            n,
            actions=MODES,
            rngs=[stream_rng(seed, int(i), POLICY_STREAM, 0) for i in run_ids],
        )
    start = campaign.start_mode or campaign.reference[0].mode
    cur = np.full(n, _MODE_INDEX[start], dtype=np.int64)
    d = np.zeros(n)
    energy = np.zeros(n)
    mob = np.zeros(n)
    steps = np.zeros(n, dtype=np.int64)
    switches = np.zeros(n, dtype=np.int64)
    alive = np.ones(n, dtype=bool)
    stalled = np.zeros(n, dtype=bool)
    fault = np.zeros(n, dtype=np.int64)
    leave = np.full(n, np.nan)
    back = np.full(n, np.nan)
    mode_dist = np.zeros((n, len(MODES)))
    seen_sum = np.zeros(n)
    seen = np.zeros(n, dtype=np.int64)
    rows = np.arange(n)
    tr_d, tr_e, tr_m = [d.copy()], [energy.copy()], [mob.copy()]

    def transition(to: np.ndarray, mask: np.ndarray) -> None:
        nonlocal energy, cur
        for k in range(tt.depth):
            energy = energy + np.where(mask, tt.energy_j[cur, to, k], 0.0)
            plant.advance_time(tt.duration_s[cur, to, k], mask)
        cur = np.where(mask, to, cur)
        tr_d.append(d.copy())
        tr_e.append(energy.copy())
        tr_m.append(mob.copy())

    for leg_no, leg in enumerate(campaign.reference):
        ref = _MODE_INDEX[leg.mode]
        if family:
            policy = batched_policies.make_batched_policy(
                spec,
                n,
                lower_bounds=bounds,
                reference=leg.mode,
                actions=MODES,
                rngs=(
                    [stream_rng(seed, int(i), POLICY_STREAM, leg_no) for i in run_ids]
                    if spec.name == "epsilon-rstar"
                    else None
                ),
            )
        assert policy is not None
        want = np.asarray(policy.actions, dtype=np.int64)
        move = alive & (want != cur)
        if move.any():
            transition(want, move)
        goal = d + leg.distance_m
        leg_steps = np.zeros(n, dtype=np.int64)
        active = alive & (d < goal)
        while active.any():
            out = plant.mobility(cur, active)
            xi = out.distance_m
            got = active & np.isfinite(xi)
            d = np.where(got, d + xi, d)
            mode_dist[rows, cur] += np.where(got, xi, 0.0)
            spent = active & np.isfinite(out.energy_j)
            energy = np.where(spent, energy + out.energy_j, energy)
            mob = np.where(spent, mob + out.energy_j, mob)
            cost = out.energy_j / np.maximum(xi, loop.xi_min_m)  # NaN in: no measurement
            noisy, valid = perturb(level, cost, noise.draw(active), d)
            valid &= active
            seen_sum = np.where(valid, seen_sum + noisy, seen_sum)
            seen += valid
            nxt = np.asarray(policy.update(noisy, valid), dtype=np.int64)
            steps += active
            leg_steps += active
            hit = active & (out.fault != 0)
            fault = np.where(hit, out.fault, fault)
            stuck = active & ~hit & (leg_steps >= loop.max_steps_per_leg) & (d < goal)
            stalled |= stuck
            alive &= ~(hit | stuck)
            tr_d.append(d.copy())
            tr_e.append(energy.copy())
            tr_m.append(mob.copy())
            sw = alive & (nxt != cur) & (d < goal)
            leave = np.where(sw & np.isnan(leave) & (cur == ref), d, leave)
            back = np.where(sw & ~np.isnan(leave) & np.isnan(back) & (nxt == ref), d, back)
            switches += sw
            if sw.any():
                transition(nxt, sw)
            active = alive & (d < goal)
        if family:
            assert isinstance(policy, batched_policies.BatchedRStar)  # the R* family's class
            lb = policy.lower_bounds
            bounds = {m: np.array(lb[:, j]) for j, m in enumerate(MODES)}
    metrics = RunMetrics(
        runs=run_ids,
        final_energy_j=energy,
        mobility_energy_j=mob,
        final_distance_m=d,
        duration_s=plant.time_s.copy(),
        steps=steps,
        switches=switches,
        completed=alive.copy(),
        stalled=stalled,
        fault=fault,
        leave_m=leave,
        return_m=back,
        mode_distance_m=mode_dist,
        seen_cost_sum=seen_sum,
        seen_costs=seen,
    )
    return BatchResult(metrics, np.array(tr_d), np.array(tr_e), np.array(tr_m))


def traverse_scalar(
    campaign: Campaign,
    scenario: Scenario,
    graph: FeasibilityGraph,
    entry: PolicyEntry,
    level: NoiseLevel,
    runs: Sequence[int],
    plant: str = "surrogate",
) -> RunMetrics:
    """Run the same runs one by one: scalar policy, scalar plant, plain Python loop."""
    return traverse_scalar_traced(campaign, scenario, graph, entry, level, runs, plant).metrics


def traverse_scalar_traced(
    campaign: Campaign,
    scenario: Scenario,
    graph: FeasibilityGraph,
    entry: PolicyEntry,
    level: NoiseLevel,
    runs: Sequence[int],
    plant: str = "surrogate",
) -> BatchResult:
    """As :func:`traverse_scalar`, with the traces, on any plant of ``make_plant``.

    Traces are padded to a common length with each run's last point (repeated points
    change no maximum, minimum or first crossing), like the batched loop's idle rows.
    """
    matrix = graph.transition_matrix(MODES)
    cols: list[tuple[Any, ...]] = [
        _scalar_run(campaign, scenario, graph, matrix, entry, level, int(i), plant) for i in runs
    ]
    arr = list(zip(*cols, strict=True)) if cols else [()] * 15
    metrics = RunMetrics(
        runs=np.asarray(runs, dtype=np.int64),
        final_energy_j=np.array(arr[0], dtype=float),
        mobility_energy_j=np.array(arr[1], dtype=float),
        final_distance_m=np.array(arr[2], dtype=float),
        duration_s=np.array(arr[3], dtype=float),
        steps=np.array(arr[4], dtype=np.int64),
        switches=np.array(arr[5], dtype=np.int64),
        completed=np.array(arr[6], dtype=bool),
        stalled=np.array(arr[7], dtype=bool),
        fault=np.array(arr[8], dtype=np.int64),
        leave_m=np.array(arr[9], dtype=float),
        return_m=np.array(arr[10], dtype=float),
        mode_distance_m=np.array(arr[11], dtype=float).reshape(-1, len(MODES)),
        seen_cost_sum=np.array(arr[13], dtype=float),
        seen_costs=np.array(arr[14], dtype=np.int64),
    )
    traces = list(arr[12])
    length = max((len(t) for t in traces), default=1)
    padded = np.array([t + [t[-1]] * (length - len(t)) for t in traces]).reshape(
        len(traces), length, 3
    )
    return BatchResult(
        metrics, padded[:, :, 0].T.copy(), padded[:, :, 1].T.copy(), padded[:, :, 2].T.copy()
    )


def _scalar_run(
    campaign: Campaign,
    scenario: Scenario,
    graph: FeasibilityGraph,
    matrix: Mapping[tuple[str, str], GraphPath],
    entry: PolicyEntry,
    level: NoiseLevel,
    run: int,
    plant_name: str,
) -> tuple[Any, ...]:
    seed = campaign.master_seed
    loop = campaign.loop
    spec = entry.policy
    family = spec.name in RSTAR_FAMILY
    start = campaign.start_mode or campaign.reference[0].mode
    plant = make_plant(
        plant_name,
        scenario,
        graph,
        np.random.SeedSequence(seed, spawn_key=(run, PLANT_STREAM)),
        posture=graph.mode_posture(start),
    )
    noise = ScalarNoiseStream(stream_rng(seed, run, NOISE_STREAM))
    bounds = initial_lower_bounds(campaign, graph)
    policy = (
        None
        if family
        else make_policy(spec, actions=MODES, rng=stream_rng(seed, run, POLICY_STREAM, 0))
    )
    cur: str = start
    d = energy = mob = clock = 0.0
    steps = switches = 0
    alive, stalled, fault = True, False, 0
    leave = back = math.nan
    mode_dist: dict[str, float] = dict.fromkeys(MODES, 0.0)  # keyed by `cur`, a str
    seen_sum, seen = 0.0, 0
    trace = [(0.0, 0.0, 0.0)]

    def go(to: str) -> None:
        nonlocal energy, cur, clock
        for prim in matrix[(cur, to)].primitives:
            out = plant.execute(prim)
            if math.isfinite(out.energy_j):
                energy += out.energy_j
            clock += out.duration_s
        cur = to
        trace.append((d, energy, mob))

    for leg_no, leg in enumerate(campaign.reference):
        if family:
            rng = stream_rng(seed, run, POLICY_STREAM, leg_no) if spec.name != "rstar" else None
            policy = make_policy(
                spec, lower_bounds=bounds, reference=leg.mode, actions=MODES, rng=rng
            )
        assert policy is not None
        if alive and policy.action != cur:
            go(policy.action)
        goal = d + leg.distance_m
        leg_steps = 0
        while alive and d < goal:
            out = plant.execute(graph.mobility_primitive(cur))
            clock += out.duration_s
            xi = out.distance_m
            if math.isfinite(xi):
                d += xi
                mode_dist[cur] += xi
            if math.isfinite(out.energy_j):
                energy += out.energy_j
                mob += out.energy_j
            cost = out.energy_j / max(xi, loop.xi_min_m) if math.isfinite(xi) else math.nan
            noisy = perturb_scalar(level, cost, noise.draw(), d)
            if noisy is not None:
                seen_sum += noisy
                seen += 1
            nxt = policy.update(noisy) if noisy is not None else policy.action
            steps += 1
            leg_steps += 1
            trace.append((d, energy, mob))
            if out.fault is not None:
                fault, alive = _FAULT_INDEX.get(out.fault, OTHER_FAULT), False
            elif leg_steps >= loop.max_steps_per_leg and d < goal:
                stalled, alive = True, False
            if alive and nxt != cur and d < goal:
                if math.isnan(leave) and cur == leg.mode:
                    leave = d
                elif not math.isnan(leave) and math.isnan(back) and nxt == leg.mode:
                    back = d
                switches += 1
                go(nxt)
        if family:
            assert isinstance(policy, RStar)  # the R* family's class (EpsilonRStar is one)
            bounds = dict(policy.lower_bounds)
    return (
        energy,
        mob,
        d,
        clock,
        steps,
        switches,
        alive,
        stalled,
        fault,
        leave,
        back,
        [mode_dist[m] for m in MODES],
        trace,
        seen_sum,
        seen,
    )
