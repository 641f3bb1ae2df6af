"""One uplinked sol, end to end: state in, plan run, files out, state back (the outer shell).

:func:`run_sol` opens the on-board state (refusing a corrupt or foreign one, with an
event, and cold-starting), decides whether this is a resume of an interrupted run of
the same sequence/seed/scenario/plant, opens the event and telemetry writers in the
output folder, runs the :class:`Executive`, writes a checkpoint after every completed
command, and at the end the summary, the plot and the final state.

Write order at each command boundary: ``CMD_COMPLETED`` is flushed and the log fsynced,
*then* the checkpoint is replaced atomically. A kill between the two re-runs that
command on resume from the previous checkpoint, with the same per-command randomness,
so the summary is the same; the log then holds that command's completion twice (the
counters count distinct completed indices).
"""

from __future__ import annotations

import hashlib
import json
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rstar_exec.atomicfile import write_atomic
from rstar_exec.executive import plant_memory
from rstar_exec.executive import state as st
from rstar_exec.executive.eventlog import Event, EventLog
from rstar_exec.executive.onboard import Onboard
from rstar_exec.executive.runner import Budgets, Executive, SolResult
from rstar_exec.executive.summary import build_summary, plot_energy
from rstar_exec.executive.telemetry import TelemetryWriter, columns

EVENTS_FILE = "events.jsonl"
TELEMETRY_FILE = "telemetry.csv"
SUMMARY_FILE = "summary.json"
PLOT_FILE = "energy_vs_distance.png"

EXIT_OK = 0
EXIT_FAULT = 3


@dataclass(frozen=True, slots=True)
class SolRequest:
    """What the operator asked for (frozen; built once at the edge)."""

    sequence_sha256: str
    plant: str
    scenario: str
    seed: int
    out_dir: Path
    state_path: Path | None
    plot: bool = True


@dataclass(frozen=True, slots=True)
class SolReport:
    """How the sol went: the exit code, where the files are, the summary."""

    exit_code: int
    out_dir: Path
    summary: dict[str, Any]
    resumed_at: int | None
    state_note: str


def file_sha256(path: Path) -> str:
    """Return the sha256 of a file's bytes (identifies a sequence for resume)."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


def open_state(path: Path | None, dictionary_sha256: str) -> st.LoadResult:
    """Read the on-board state file (None: no state file, a cold start)."""
    return st.Missing() if path is None else st.read_state(path, dictionary_sha256)


def resumable_checkpoint(loaded: st.LoadResult, req: SolRequest) -> st.Checkpoint | None:
    """Return the checkpoint to resume from, when it is this same sol interrupted."""
    if not isinstance(loaded, st.Loaded) or loaded.payload.checkpoint is None:
        return None
    ck = loaded.payload.checkpoint
    same = (
        ck.status == "running"
        and ck.sequence_sha256 == req.sequence_sha256
        and ck.seed == req.seed
        and ck.scenario == req.scenario
        and ck.plant == req.plant
    )
    return ck if same else None


def run_sol(
    *,
    plan: Any,
    dictionary: Any,
    graph: Any,
    request: SolRequest,
    loaded: st.LoadResult,
    make_plant: Callable[[int, str], Any],
    progress: Callable[[str], None] | None = None,
) -> SolReport:
    """Run one validated plan on a fresh plant and write every output.

    Args:
        plan: the validated ``Plan``.
        dictionary: the loaded command dictionary.
        graph: the loaded feasibility graph.
        request: the operator's choices.
        loaded: the result of :func:`open_state`.
        make_plant: builds the plant for (seed, start posture).
        progress: receives the live progress line.
    """
    req = request
    ck = resumable_checkpoint(loaded, req)
    # The plant first: a plant that cannot be built is refused before anything is written.
    plant = make_plant(req.seed, ck.pose.posture if ck is not None else plan.start_posture)
    restart_note = ""
    if ck is not None and not (
        ck.plant_snapshot is not None and plant_memory.restore(plant, ck.plant_snapshot)
    ):
        # This plant cannot be put back where it was: run the sol again from the start.
        restart_note = f"plant {req.plant} cannot resume mid-sol; restarted from command 0"
        plant = make_plant(req.seed, plan.start_posture)
        ck = None
    c = dictionary.constants
    if isinstance(loaded, st.Loaded):
        # The graph's modes, learned values where the state has them (a mode the state
        # does not know starts from the graph's ground-verified figure).
        learned = loaded.payload.lower_bounds
        bounds = {m: float(learned.get(m, v)) for m, v in graph.lower_bounds().items()}
        params = loaded.payload.params.model_dump()
        sols_completed = loaded.payload.sols_completed
    else:
        bounds = {m: float(v) for m, v in graph.lower_bounds().items()}
        params = {"alpha": c.alpha, "delta": c.delta, "lam": c.lam, "rho": c.rho}
        sols_completed = 0
    if ck is not None:
        onboard = Onboard.from_checkpoint(ck, bounds)
        start, attempt = ck.next_index, ck.attempt + 1
    else:
        onboard = Onboard(
            lower_bounds=bounds, params=params, mode=graph.posture(plan.start_posture).mode
        )
        start, attempt = 0, 0
    budgets = Budgets(
        energy_j=plan.energy_budget_j,
        time_s=plan.duration_budget_s,
        no_progress_distance_m=c.no_progress_distance_m,
        no_progress_time_s=c.no_progress_time_s,
        xi_min_m=c.xi_min_m,
    )
    out = req.out_dir
    events: EventLog | None = None

    def payload(next_index: int, status: str, reason: str = "") -> st.Payload:
        checkpoint = st.Checkpoint(
            sequence_sha256=req.sequence_sha256,
            sequence_name=plan.sequence,
            sol=plan.sol,
            seed=req.seed,
            scenario=req.scenario,
            plant=req.plant,
            out_dir=str(out),
            next_index=next_index,
            counters=st.Counters(executed=onboard.executed, failed=onboard.failed),
            totals=onboard.totals_model(),
            pose=st.PlantPose(
                posture=plant.posture, position_m=plant_memory.position(plant) or 0.0
            ),
            mode=onboard.mode,
            params=onboard.params_model(),
            settings=dict(onboard.settings),
            plant_snapshot=plant_memory.snapshot(plant) if status == "running" else None,
            stop_reason=reason,
            event_seq=events.seq if events is not None else 0,
            attempt=attempt,
            status=status,
        )  # type: ignore[arg-type]
        done = sols_completed + (1 if status == "completed" else 0)
        return st.Payload(
            dictionary=st.DictionaryPin(
                name=dictionary.name, version=dictionary.version, sha256=dictionary.sha256
            ),
            lower_bounds=dict(onboard.lower_bounds),
            params=onboard.params_model(),
            sols_completed=done,
            checkpoint=checkpoint,
        )

    def checkpoint(next_index: int, status: str) -> None:
        if events is not None:
            events.sync()
        if req.state_path is not None:
            st.write_state(req.state_path, payload(next_index, status))

    aside = _keep_refused(loaded, req.state_path)
    if ck is None:
        # Before any output file exists: a kill from here on finds this sol to resume.
        checkpoint(0, "running")
    out.mkdir(parents=True, exist_ok=True)
    events = EventLog(out / EVENTS_FILE, dictionary.events, sol=plan.sol)
    telemetry = TelemetryWriter(out / TELEMETRY_FILE, columns(graph.modes, dictionary.telemetry))
    note = _state_events(events, loaded, req, aside)
    if ck is not None:
        events.emit(
            Event.RESUMED,
            {
                "index": start,
                "attempt": attempt,
                "sequence": plan.sequence,
                "executed": onboard.executed,
                "failed": onboard.failed,
            },
            time_s=onboard.time_s,
            cmd_index=start,
        )
    else:
        events.emit(
            Event.SEQUENCE_STARTED,
            {
                "sequence": plan.sequence,
                "sol": plan.sol,
                "commands": len(plan.commands),
                "seed": req.seed,
                "plant": req.plant,
                "scenario": req.scenario,
                "params": dict(params),
                "lower_bounds": dict(bounds),
                "note": restart_note,
            },
            time_s=0.0,
            cmd_index=None,
        )
        note = f"{note}; {restart_note}" if restart_note else note
    ex = Executive(
        steps=plan.commands,
        dictionary=dictionary,
        graph=graph,
        plant=plant,
        onboard=onboard,
        events=events,
        telemetry=telemetry,
        budgets=budgets,
        sol=plan.sol,
        attempt=attempt,
        before_command=lambda i: plant_memory.reseed(plant, plant_memory.command_rng(req.seed, i)),
        after_command=checkpoint,
        progress=progress,
    )
    ex.out_dir = out
    result = ex.run(start)
    return _finish(
        ex,
        result,
        plan=plan,
        dictionary=dictionary,
        graph=graph,
        req=req,
        payload=payload,
        note=note,
        resumed_at=None if ck is None else start,
    )


def _keep_refused(loaded: st.LoadResult, path: Path | None) -> Path | None:
    """Copy a refused state file aside before it is overwritten; return where."""
    if not isinstance(loaded, st.Refused) or path is None:
        return None
    aside = path.with_name(path.name + ".refused")
    if path.exists() and not aside.exists():
        # Keep the refused bytes: another dictionary's learned bounds are not ours to lose.
        write_atomic(aside, path.read_bytes())
    return aside


def _state_events(
    events: EventLog, loaded: st.LoadResult, req: SolRequest, aside: Path | None
) -> str:
    path = str(req.state_path) if req.state_path is not None else "(none)"
    if isinstance(loaded, st.Refused):
        events.emit(
            Event.STATE_REFUSED,
            {"path": path, "reason": loaded.message, "code": loaded.reason, "kept_as": str(aside)},
            time_s=0.0,
            cmd_index=None,
        )
        return f"state {path} refused ({loaded.message}); cold start; kept as {aside}"
    if isinstance(loaded, st.Loaded):
        old = loaded.payload.checkpoint
        abandoned = None
        if (
            old is not None
            and old.status == "running"
            and resumable_checkpoint(loaded, req) is None
        ):
            # An interrupted sol of another sequence (or seed, scenario, plant): not resumed.
            abandoned = {"sequence": old.sequence_name, "next_index": old.next_index}
        events.emit(
            Event.STATE_LOADED,
            {
                "path": path,
                "sols_completed": loaded.payload.sols_completed,
                "lower_bounds": dict(loaded.payload.lower_bounds),
                "abandoned": abandoned,
            },
            time_s=0.0,
            cmd_index=None,
        )
        more = f"; interrupted sol '{abandoned['sequence']}' abandoned" if abandoned else ""
        return f"state {path} loaded{more}"
    if req.state_path is None:
        path = "(none: cold start)"
    events.emit(Event.STATE_LOADED, {"path": path, "cold_start": True}, time_s=0.0, cmd_index=None)
    return f"state {path}: cold start" if req.state_path else "no state file: cold start"


def _finish(
    ex: Executive,
    result: SolResult,
    *,
    plan: Any,
    dictionary: Any,
    graph: Any,
    req: SolRequest,
    payload: Callable[..., st.Payload],
    note: str,
    resumed_at: int | None,
) -> SolReport:
    ob = ex.onboard
    fault = (
        None
        if result.fault is None
        else {
            "kind": result.fault.kind,
            "message": result.fault.message,
            "cmd_index": result.next_index,
            "details": result.fault.details,
        }
    )
    if result.status != "faulted":
        ex.emit(
            Event.SEQUENCE_COMPLETE,
            sequence=plan.sequence,
            distance_m=ob.distance_m,
            energy_j=ob.energy_j,
            status=result.status,
            executed=ob.executed,
            failed=ob.failed,
        )
    summary = build_summary(
        sequence=plan.sequence,
        sol=plan.sol,
        seed=req.seed,
        plant=req.plant,
        scenario=req.scenario,
        status=result.status,
        fault=fault,
        commands_uplinked=len(plan.commands),
        onboard=ob,
        posture=ex.plant.posture,
        position_m=plant_memory.position(ex.plant),
        dictionary_sha256=dictionary.sha256,
    )
    ex.events.close()
    ex.telemetry.close()
    write_atomic(
        req.out_dir / SUMMARY_FILE, json.dumps(summary, indent=2, allow_nan=False).encode() + b"\n"
    )
    if req.plot:
        nominal = {m: float(v) for m, v in graph.lower_bounds().items()}
        plot_energy(
            req.out_dir / TELEMETRY_FILE,
            req.out_dir / PLOT_FILE,
            nominal,
            f"sol {plan.sol} {plan.sequence}: {result.status}",
        )
    if req.state_path is not None:
        status = "faulted" if result.status == "faulted" else "completed"
        reason = "" if result.fault is None else result.fault.message
        st.write_state(req.state_path, payload(result.next_index, status, reason))
    code = EXIT_FAULT if result.status == "faulted" else EXIT_OK
    return SolReport(code, req.out_dir, summary, resumed_at, note)


def stderr_progress() -> Callable[[str], None]:
    """Return a progress printer: one rewritten line on a terminal, else one per command."""
    tty = sys.stderr.isatty()
    last = {"key": None}

    def show(text: str) -> None:
        if tty:
            sys.stderr.write("\r\x1b[2K" + text)
            sys.stderr.flush()
            return
        key = text.split(" d=")[0]
        if key != last["key"]:
            last["key"] = key
            sys.stderr.write(text + "\n")
            sys.stderr.flush()

    return show
