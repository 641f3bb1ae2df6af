"""A loaded state checked against the plan, the dictionary and the graph (pure functions).

The envelope's hash proves the file is the one that was written, not that what it says
is possible: anyone can edit a value and recompute the hash. So a state that passed
:func:`rstar_exec.executive.state.decode_state` is checked again here, as strictly as a
sequence is, before the executive believes a single value:

- learned lower bounds: modes of the graph only, within (0, the larger of the
  dictionary's ``RSTAR_SET_LOWER_BOUND`` maximum and the graph's own figure];
- R* parameters (top level and checkpoint): within the ``RSTAR_SET_PARAMS`` ranges;
- a checkpoint that would be resumed: the same sequence name and sol as the plan, a
  next command index inside the plan, counters that fit it (``executed`` ≤ index, no
  failure in a running sol), totals that are non-negative and inside the plan's budgets,
  modes and postures of the graph, switches at commands already run, fewer resumes than
  :data:`MAX_ATTEMPTS`, and settings exactly those the plan's own commands before the
  index produce (so the no-progress rule is off only if a FAULT_PROTECTION with its
  hazard acknowledgement ran), and an absolute output folder.

Each function returns the first problem as a message, or ``None``.
"""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any

from rstar_exec.executive import state as st

# The commands whose only effect is on ``Onboard.settings`` (replayed to check them).
SETTING_COMMANDS = ("FAULT_PROTECTION", "SET_ARTICULATION", "SET_CONTROLLER_GAINS")
PARAM_ARGS = {"alpha": "alpha", "delta": "delta", "lam": "lambda", "rho": "rho"}


def _range(dictionary: Any, command: str, arg: str) -> tuple[float, float]:
    a = dictionary.commands[command].args[arg]
    return float(a.min), float(a.max)


def check_params(params: st.Params, dictionary: Any, where: str) -> str | None:
    """R* parameters within the ranges RSTAR_SET_PARAMS allows."""
    for key, arg in PARAM_ARGS.items():
        lo, hi = _range(dictionary, "RSTAR_SET_PARAMS", arg)
        value = getattr(params, key)
        if not lo <= value <= hi:
            return f"{where}.{key} = {value:g} outside the dictionary's [{lo:g}, {hi:g}]"
    return None


def check_bounds(bounds: dict[str, float], dictionary: Any, graph: Any) -> str | None:
    """Learned lower bounds: graph modes, positive, not above what ground could set."""
    _, hi = _range(dictionary, "RSTAR_SET_LOWER_BOUND", "value_j_per_m")
    nominal = graph.lower_bounds()
    for mode, value in bounds.items():
        if mode not in nominal:
            return f"lower_bounds has mode {mode}, which the graph does not have"
        cap = max(hi, float(nominal[mode]))
        if not 0.0 < value <= cap:
            return f"lower_bounds.{mode} = {value:g} outside (0, {cap:g}]"
    return None


def replay_selector(commands: Any, upto: int) -> dict[str, str] | None:
    """Return the selector record the plan's commands ``[0, upto)`` leave (None: R*)."""
    record: dict[str, str] | None = None
    for cmd in commands[:upto]:
        if cmd.name == "SELECTOR_SET":
            a = cmd.args
            record = (
                None
                if a["selector"] == "RSTAR"
                else {
                    "selector": str(a["selector"]),
                    "product": str(a.get("product") or ""),
                    "sha256": str(a.get("model_sha256") or ""),
                }
            )
    return record


def replay_settings(commands: Any, upto: int) -> dict[str, Any]:
    """Return the settings the plan's commands ``[0, upto)`` leave (through the handlers)."""
    from rstar_exec.executive.handlers import HANDLERS

    table: dict[str, Any] = {n: h for group in HANDLERS.values() for n, h in group.items()}
    shim = SimpleNamespace(onboard=SimpleNamespace(settings={}))
    for cmd in commands[:upto]:
        if cmd.name in SETTING_COMMANDS:
            table[cmd.name](shim, cmd)  # the real handler, on a scratch memory
    settings: dict[str, Any] = shim.onboard.settings
    return settings


def check_payload(payload: st.Payload, dictionary: Any, graph: Any) -> str | None:
    """What any accepted state must satisfy (whether or not it is resumed)."""
    return check_bounds(dict(payload.lower_bounds), dictionary, graph) or check_params(
        payload.params, dictionary, "params"
    )


def _check_totals(t: st.Totals, plan: Any, modes: Any, next_index: int) -> str | None:
    for name in ("energy_j", "time_s"):
        if getattr(t, name) < 0.0:
            return f"checkpoint totals.{name} = {getattr(t, name):g} is negative"
    if t.energy_j > plan.energy_budget_j:
        return f"checkpoint energy {t.energy_j:g} J is past the plan's budget"
    if t.time_s > plan.duration_budget_s:
        return f"checkpoint time {t.time_s:g} s is past the plan's budget"
    for mode, acc in t.by_mode.items():
        if mode not in modes:
            return f"checkpoint totals.by_mode has unknown mode {mode}"
        if acc.energy_j < 0.0 or acc.steps > t.steps:
            return f"checkpoint totals.by_mode.{mode} does not fit the totals"
    if t.mode_switches != len(t.switches):
        return "checkpoint mode_switches does not match its switch records"
    for sw in t.switches:
        if sw.from_mode not in modes or sw.to_mode not in modes or sw.cmd_index >= next_index:
            return f"checkpoint switch at command {sw.cmd_index} does not fit the plan"
    return None


def check_checkpoint(ck: st.Checkpoint, plan: Any, dictionary: Any, graph: Any) -> str | None:
    """What a checkpoint must satisfy before a sol is resumed from it."""
    n = len(plan.commands)
    if ck.sequence_name != plan.sequence or ck.sol != plan.sol:
        return f"checkpoint is of '{ck.sequence_name}' sol {ck.sol}, not of this plan"
    if ck.next_index > n:
        return f"checkpoint next command {ck.next_index} is past the plan's {n} commands"
    if ck.counters.executed > ck.next_index or ck.counters.failed != 0:
        return "checkpoint counters do not fit its next command index"
    if ck.attempt >= st.MAX_ATTEMPTS:
        return f"checkpoint was resumed {ck.attempt} times (cap {st.MAX_ATTEMPTS - 1})"
    if not ck.out_dir.startswith("/"):
        return "checkpoint output folder is not an absolute path"
    if ck.mode is not None and ck.mode not in graph.modes:
        return f"checkpoint mode {ck.mode} is not a mode of the graph"
    if ck.pose.posture not in graph.postures:
        return f"checkpoint posture {ck.pose.posture} is not a posture of the graph"
    problem = _check_totals(ck.totals, plan, graph.modes, ck.next_index) or check_params(
        ck.params, dictionary, "checkpoint.params"
    )
    if problem:
        return problem
    expected = replay_settings(plan.commands, ck.next_index)
    if dict(ck.settings) != expected:
        changed = sorted(set(ck.settings) ^ set(expected)) or sorted(
            k for k in expected if ck.settings.get(k) != expected[k]
        )
        return f"checkpoint settings {changed} are not what the plan's commands set"
    selector = None if ck.selector is None else ck.selector.model_dump()
    if selector != replay_selector(plan.commands, ck.next_index):
        return "checkpoint selector is not the one the plan's SELECTOR_SET commands put in force"
    return None


def check_restored_plant(plant: Any, graph: Any) -> str | None:
    """A plant put back from a snapshot: a graph posture and a believable position."""
    if plant.posture not in graph.postures:
        return f"plant snapshot posture {plant.posture!r} is not a posture of the graph"
    pos = getattr(plant, "position_m", 0.0)
    if not isinstance(pos, (int, float)) or not math.isfinite(pos) or abs(pos) > 1e9:
        return f"plant snapshot position {pos!r} is not believable"
    return None
