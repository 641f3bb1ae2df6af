"""The end-of-sol summary (``summary.json``).

The summary is a pure function of the on-board memory and the plan, so a resumed run
and an uninterrupted one with the same seed produce the same file. Its figures are
rounded to what they mean (millimetres, tenths of a joule, milliseconds); the resume
state keeps full precision. The plot is :mod:`rstar_exec.executive.energyplot`'s.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from rstar_exec.executive.decisions import progress_rate
from rstar_exec.executive.onboard import Onboard

COUNTING = {
    "odometer_m": "the sol's odometer: metres travelled along the heading since the sol "
    "started (the same odometer in events.jsonl, telemetry.csv and this file)",
    "distance_m": "the odometer's reading at the end of the sol (metres)",
    "command": "commands are counted from 1, the sequence's first command",
    "by_mode": "per mode, the unit steps in it: metres, joules, J/m and how many",
    "rstar_switches": "mode changes R* decided on board inside TRAVERSE commands "
    "(listed in switches)",
    "commanded_mode_changes": "changes of mode the sequence itself asked for: a mobility "
    "command (TRAVERSE, SET_DISTANCE_GOAL) naming another mode than the one before it",
    "stance_changes": "distance and energy of the posture transitions (unstow, stance "
    "changes, stow), which belong to no mode",
}
"""One sentence per counted or named figure, written into the summary for its reader."""

MOBILITY_COMMANDS = ("TRAVERSE", "SET_DISTANCE_GOAL")


def mm(x: float | None) -> float | None:
    """Round a distance (m) to the millimetre."""
    return None if x is None else round(float(x), 3)


def dj(x: float | None) -> float | None:
    """Round an energy (J) or a cost (J/m) to a tenth."""
    return None if x is None else round(float(x), 1)


def ms(x: float | None) -> float | None:
    """Round a time (s) to the millisecond."""
    return None if x is None else round(float(x), 3)


def commanded_mode_changes(steps: Sequence[Any]) -> int:
    """Count the mode changes the commands themselves asked for (a pure count of the plan).

    Args:
        steps: the commands that were dispatched, in order (anything with ``name`` and
            ``args``).
    """
    modes = [s.args["mode"] for s in steps if s.name in MOBILITY_COMMANDS]
    return sum(1 for a, b in zip(modes, modes[1:], strict=False) if a != b)


def build_summary(
    *,
    sequence: str,
    sol: int,
    seed: int,
    plant: str,
    scenario: str,
    status: str,
    fault: Mapping[str, Any] | None,
    commands_uplinked: int,
    dispatched: Sequence[Any],
    onboard: Onboard,
    posture: str,
    position_m: float | None,
    dictionary_sha256: str,
    budgets: Mapping[str, float] | None = None,
) -> dict[str, Any]:
    """Return the summary of one sol as plain JSON values, figures rounded to their meaning.

    Distances to the millimetre, energies and J/m to 0.1, times to the millisecond (the
    resume state keeps full precision; this file is for people and scripts reading it).
    ``dispatched`` is the plan's commands that were started (for the commanded mode
    changes); the other arguments are the sol's identity, outcome and end state.
    """
    ob = onboard
    by_mode = {
        m: {
            "distance_m": mm(a.distance_m),
            "energy_j": dj(a.energy_j),
            "j_per_m": dj(a.energy_j / a.distance_m) if a.distance_m > 1e-9 else None,
            "steps": a.steps,
        }
        for m, a in sorted(ob.by_mode.items())
    }
    stance_d = ob.distance_m - sum(a.distance_m for a in ob.by_mode.values())
    stance_e = ob.energy_j - sum(a.energy_j for a in ob.by_mode.values())
    final = ob.final_state(posture, position_m)
    final["position_m"] = mm(position_m)
    final["lower_bounds"] = {m: dj(v) for m, v in final["lower_bounds"].items()}
    rate = progress_rate(ob.distance_m, commands_uplinked)
    return {
        "sequence": sequence,
        "sol": sol,
        "seed": seed,
        "plant": plant,
        "scenario": scenario,
        "dictionary_sha256": dictionary_sha256,
        "status": status,
        "fault": dict(fault) if fault else None,
        "distance_m": mm(ob.distance_m),
        "energy_j": dj(ob.energy_j),
        "j_per_m": dj(ob.energy_j / ob.distance_m) if ob.distance_m > 1e-9 else None,
        "time_s": ms(ob.time_s),
        "budgets": None
        if budgets is None
        else {"energy_j": dj(budgets["energy_j"]), "time_s": ms(budgets["time_s"])},
        "unit_steps": ob.steps,
        "rstar_switches": ob.mode_switches,
        "commanded_mode_changes": commanded_mode_changes(dispatched),
        "switches": [
            {
                "command": s["cmd_index"] + 1,
                "odometer_m": mm(s["at_m"]),
                "from_mode": s["from_mode"],
                "to_mode": s["to_mode"],
            }
            for s in ob.switches
        ],
        "by_mode": by_mode,
        "stance_changes": {"distance_m": mm(stance_d), "energy_j": dj(stance_e)},
        "commands_uplinked": commands_uplinked,
        "commands_per_m": None if rate is None else round(rate, 3),
        "commands_executed": ob.executed,
        "commands_failed": ob.failed,
        "final_state": final,
        "counting": dict(COUNTING),
    }
