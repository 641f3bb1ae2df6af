"""One uplinked sol, end to end: state in, plan run, files out, state back (the outer shell).

:func:`run_sol` checks the on-board state against the plan (refusing a corrupt, foreign
or implausible one, with an event, and cold-starting), decides whether this is a resume
of an interrupted run of the same sequence/seed/scenario/plant *in the same output
folder*, claims the output folder (:mod:`outfolder`), opens the event and telemetry
writers, writes the first checkpoint, runs the :class:`Executive`, writes a checkpoint
after every completed command, and at the end the summary, the plot, the report page and
the final state.

Before the robot moves, any problem is a :class:`~rstar_exec.errors.RunRefused` (exit 1,
nothing moved). Once :meth:`Executive.run` is entered, every failure is a fault with a
safe stop (exit 3), output failures included (``io-failure``); an output that cannot be
written at the very end is reported on stderr and also gives exit 3.

Write order at each command boundary: ``CMD_COMPLETED`` is flushed and the log fsynced,
*then* the checkpoint is replaced atomically. A kill between the two re-runs that
command on resume from the previous checkpoint, with the same per-command randomness,
so the summary is the same; the log then holds that command's completion twice (the
counters count distinct completed indices).
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from rstar_exec.atomicfile import write_atomic
from rstar_exec.errors import OutputError, RunRefused, StateError
from rstar_exec.executive import outfolder, plant_memory, report_page, state_check
from rstar_exec.executive import state as st
from rstar_exec.executive.energyplot import plot_energy
from rstar_exec.executive.eventlog import Event, EventLog
from rstar_exec.executive.faults import fault_from_exception
from rstar_exec.executive.onboard import Onboard
from rstar_exec.executive.outfolder import EVENTS_FILE, PLOT_FILE, SUMMARY_FILE, TELEMETRY_FILE
from rstar_exec.executive.runner import Budgets, Executive, SolResult
from rstar_exec.executive.signals import termination_requests
from rstar_exec.executive.summary import build_summary
from rstar_exec.executive.telemetry import TelemetryWriter, columns
from rstar_exec.filedoor import read_regular
from rstar_exec.yamlio import DEFAULT_LIMITS

__all__ = ["EVENTS_FILE", "PLOT_FILE", "SUMMARY_FILE", "TELEMETRY_FILE"]

EXIT_OK = 0
EXIT_FAULT = 3
EXIT_HALTED = 5  # halted in place: the operator call (executive/operator_call.py)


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
    products_dir: Path | None = None  # where SELECTOR_SET's model products are


@dataclass(frozen=True, slots=True)
class SolReport:
    """How the sol went: the exit code, where the files are, the summary."""

    exit_code: int
    out_dir: Path
    summary: dict[str, Any]
    resumed_at: int | None
    state_note: str
    problems: tuple[str, ...] = ()


def file_sha256(path: Path) -> str:
    """Return the sha256 of a file's bytes (identifies a sequence for resume).

    Read through the file door: a regular file under the YAML cap only.
    """
    return hashlib.sha256(read_regular(path, DEFAULT_LIMITS.max_bytes)).hexdigest()


def open_state(path: Path | None, dictionary_sha256: str) -> st.LoadResult:
    """Read the on-board state file (None: no state file, a cold start)."""
    return st.Missing() if path is None else st.read_state(path, dictionary_sha256)


def lock_state(path: Path) -> int:
    """Hold ``<state>.lock`` (exclusive, non-blocking) for as long as the process runs.

    Raises:
        RunRefused: another process holds it (or the lock file cannot be made).
    """
    return outfolder.lock(path.with_name(path.name + ".lock"), f"state {path}")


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


def halted_checkpoint(loaded: st.LoadResult, req: SolRequest) -> st.Checkpoint | None:
    """Return the checkpoint of an operator call this sol continues from, if any.

    Any sequence may continue it (the next sol's are manual commands, typically), on the
    same plant and scenario: the robot is still standing where it halted.
    """
    if not isinstance(loaded, st.Loaded) or loaded.payload.checkpoint is None:
        return None
    ck = loaded.payload.checkpoint
    same_place = ck.scenario == req.scenario and ck.plant == req.plant
    return ck if ck.status == "halted" and same_place else None


def _continue_halted(  # noqa: PLR0913 - the session's values, handed over once
    plant: Any,
    halted: st.Checkpoint | None,
    plan: Any,
    req: SolRequest,
    graph: Any,
    make_plant: Callable[[int, str], Any],
) -> tuple[Any, str]:
    """Put the plant back where the operator call halted it; the plant and a note."""
    if halted is None:
        return plant, ""
    where = f"the operator call of sol {halted.sol} '{halted.sequence_name}'"
    snap = halted.plant_snapshot
    if snap is not None and plant_memory.restore(plant, snap):
        if state_check.check_restored_plant(plant, graph) is None:
            return (
                plant,
                f"continues from {where}: the robot is where it halted, in {plant.posture}",
            )
    fresh = make_plant(req.seed, plan.start_posture)
    return fresh, f"{where} left no plant state this plant can restore; started in {fresh.posture}"


def check_state(
    loaded: st.LoadResult, plan: Any, dictionary: Any, graph: Any, req: SolRequest
) -> st.LoadResult:
    """Believe a loaded state only if it fits the plan, the dictionary and the graph.

    An unusable path (symlink, FIFO, device) refuses the run; an implausible state is
    refused like a corrupt one (``implausible``): kept aside, cold start.
    """
    if isinstance(loaded, st.Refused) and not loaded.usable:
        raise RunRefused(f"--state: {loaded.message}")
    if not isinstance(loaded, st.Loaded):
        return loaded
    problem = state_check.check_payload(loaded.payload, dictionary, graph)
    ck = resumable_checkpoint(loaded, req)
    if problem is None and ck is not None:
        problem = state_check.check_checkpoint(ck, plan, dictionary, graph)
    return loaded if problem is None else st.Refused("implausible", f"state {problem}")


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

    Raises:
        RunRefused: before anything moved (the state or the output folder cannot be
            used); nothing was written to the state.
    """
    req = request
    loaded = check_state(loaded, plan, dictionary, graph, req)
    ck = resumable_checkpoint(loaded, req)
    halted = halted_checkpoint(loaded, req) if ck is None else None
    # The plant first: a plant that cannot be built is refused before anything is written.
    posture = plan.start_posture if halted is None else halted.pose.posture
    plant = make_plant(req.seed, ck.pose.posture if ck is not None else posture)
    plant, continued = _continue_halted(plant, halted, plan, req, graph, make_plant)
    restart_note = ""
    folder_ck = ck  # the run whose folder this is, even when its plant cannot resume
    if ck is not None:
        snap = ck.plant_snapshot
        restored = snap is not None and plant_memory.restore(plant, snap)
        if restored:
            problem = state_check.check_restored_plant(plant, graph)
        elif snap is not None and snap.get("kind") == "own":
            problem = "plant snapshot does not fit this plant"  # an edited snapshot
        else:
            problem = None
        if problem is not None:
            loaded, ck, folder_ck = st.Refused("implausible", f"state {problem}"), None, None
            plant = make_plant(req.seed, plan.start_posture)
        elif not restored:
            # This plant cannot be put back where it was: run the sol again from the start.
            restart_note = f"plant {req.plant} cannot resume mid-sol; restarted from command 1"
            plant = make_plant(req.seed, plan.start_posture)
            ck = None
    if folder_ck is not None:
        folder = outfolder.start_resume(req.out_dir, folder_ck.run_id, folder_ck.out_dir)
    else:
        identity = {
            "sequence": plan.sequence,
            "sol": plan.sol,
            "sequence_sha256": req.sequence_sha256,
            "seed": req.seed,
            "scenario": req.scenario,
            "plant": req.plant,
        }
        folder = outfolder.start_fresh(req.out_dir, identity)
    try:
        return _run_in(
            folder,
            plan,
            dictionary,
            graph,
            req,
            loaded,
            ck,
            plant,
            (restart_note, continued),
            progress,
        )
    finally:
        os.close(folder.lock_fd)


def _run_in(  # noqa: PLR0913 - the session's locals, handed over once
    folder: outfolder.Folder,
    plan: Any,
    dictionary: Any,
    graph: Any,
    req: SolRequest,
    loaded: st.LoadResult,
    ck: st.Checkpoint | None,
    plant: Any,
    notes: tuple[str, str],
    progress: Callable[[str], None] | None,
) -> SolReport:
    restart_note, continued = notes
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
        # the plant's posture: the plan's start, or where an operator call left the robot
        onboard = Onboard(
            lower_bounds=bounds, params=params, mode=graph.posture(plant.posture).mode
        )
        start, attempt = 0, 0
    budgets = Budgets(
        energy_j=plan.energy_budget_j,
        time_s=plan.duration_budget_s,
        no_progress_distance_m=c.no_progress_distance_m,
        no_progress_time_s=c.no_progress_time_s,
        xi_min_m=c.xi_min_m,
    )
    out = folder.path
    events: EventLog | None = None

    def payload(next_index: int, status: st.CheckpointStatus, reason: str = "") -> st.Payload:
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
            selector=(
                None
                if onboard.selector is None
                else st.SelectorRecord.model_validate(onboard.selector)
            ),
            # kept when halted too: the next sol continues from where the robot stands
            plant_snapshot=(
                plant_memory.snapshot(plant) if status in ("running", "halted") else None
            ),
            stop_reason=reason,
            event_seq=events.seq if events is not None else 0,
            attempt=attempt,
            run_id=folder.run_id,
            status=status,
        )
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

    def write_checkpoint(next_index: int, status: st.CheckpointStatus, reason: str = "") -> None:
        # Any failure to persist is an OutputError: mid-sol the executive answers it
        # with an io-failure fault and a safe stop.
        if events is not None:
            events.sync()
        if req.state_path is None:
            return
        try:
            st.write_state(req.state_path, payload(next_index, status, reason))
        except (OSError, StateError, ValidationError) as exc:
            why = exc.strerror if isinstance(exc, OSError) else str(exc).splitlines()[0]
            raise OutputError(f"cannot write the state {req.state_path}: {why}") from None

    fresh = ck is None and not restart_note  # a new run: outputs created, never appended
    try:
        aside = _keep_refused(loaded, req.state_path)
        events = EventLog(out / EVENTS_FILE, dictionary.events, sol=plan.sol, exclusive=fresh)
        telemetry = TelemetryWriter(
            out / TELEMETRY_FILE,
            columns(graph.modes, dictionary.telemetry),
            exclusive=fresh,
        )
        # The outputs are open: now the state may name this run (a kill from here on
        # finds it to resume; an unwritable --out never left a "running" checkpoint).
        write_checkpoint(start, "running")
        note = _state_events(events, loaded, req, aside)
        _start_event(
            events,
            plan,
            req,
            ck,
            onboard,
            start,
            attempt,
            params,
            bounds,
            restart_note or continued,
        )
    except (OSError, OutputError, StateError) as exc:
        raise RunRefused(f"{exc}; nothing was executed") from None
    for extra in (restart_note, continued):
        note = f"{note}; {extra}" if extra and note else (extra or note)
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
        after_command=write_checkpoint,
        progress=progress,
    )
    ex.out_dir = out
    ex.products_dir = req.products_dir
    try:
        with termination_requests(ex):
            result = ex.run(start)
    except Exception as exc:  # noqa: BLE001 - run() answers its own failures; a bug still stops
        index = ex.cmd_index if ex.cmd_index is not None else start
        result = ex.respond(index, ex.cmd_name or "(none)", fault_from_exception(exc, "(run)"))
    return _finish(
        ex,
        result,
        plan=plan,
        dictionary=dictionary,
        graph=graph,
        req=req,
        out=out,
        write_checkpoint=write_checkpoint,
        note=note,
        resumed_at=None if ck is None else start,
    )


def _start_event(  # noqa: PLR0913 - one record, many fields
    events: EventLog,
    plan: Any,
    req: SolRequest,
    ck: st.Checkpoint | None,
    onboard: Onboard,
    start: int,
    attempt: int,
    params: dict[str, float],
    bounds: dict[str, float],
    restart_note: str,
) -> None:
    if ck is not None:
        events.emit(
            Event.RESUMED,
            {
                "command": start + 1,
                "attempt": attempt,
                "sequence": plan.sequence,
                "executed": onboard.executed,
                "failed": onboard.failed,
            },
            time_s=onboard.time_s,
            cmd_index=start,
        )
        return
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


def _keep_refused(loaded: st.LoadResult, path: Path | None) -> Path | None:
    """Move a refused state file aside (never overwritten, never copied); return where."""
    if not isinstance(loaded, st.Refused) or path is None:
        return None
    # Another dictionary's learned bounds are not ours to lose: the whole file is kept.
    return st.keep_refused(path)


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
            abandoned = {"sequence": old.sequence_name, "next_command": old.next_index + 1}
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
        # No state asked for: nothing to load, nothing to say (every sol starts from the
        # graph's figures then).
        return ""
    events.emit(Event.STATE_LOADED, {"path": path, "cold_start": True}, time_s=0.0, cmd_index=None)
    return f"state {path}: cold start"


def _exit_code(status: str, problems: list[str]) -> int:
    """0 done, 3 a fault (or an output lost), 5 halted for the operator."""
    if status == "faulted" or problems:
        return EXIT_FAULT
    return EXIT_HALTED if status == "halted" else EXIT_OK


def _finish(
    ex: Executive,
    result: SolResult,
    *,
    plan: Any,
    dictionary: Any,
    graph: Any,
    req: SolRequest,
    out: Path,
    write_checkpoint: Callable[..., None],
    note: str,
    resumed_at: int | None,
) -> SolReport:
    """Write the end-of-sol records; each output that fails is named, none stops the rest."""
    ob = ex.onboard
    fault = (
        None
        if result.fault is None
        else {
            "kind": result.fault.kind,
            "message": result.fault.message,
            "command": result.next_index + 1,
            "details": {
                k: round(v, 3) if isinstance(v, float) else v
                for k, v in result.fault.details.items()
            },
        }
    )
    problems: list[str] = []

    def attempt(what: str, action: Callable[[], object]) -> None:
        try:
            action()
        except Exception as exc:  # noqa: BLE001 - the robot is stopped; report, go on
            problems.append(f"{what}: {exc}")

    if result.status in ("completed", "stopped"):
        attempt(
            "events",
            lambda: ex.emit(
                Event.SEQUENCE_COMPLETE,
                sequence=plan.sequence,
                odometer_m=ob.distance_m,
                energy_j=ob.energy_j,
                status=result.status,
                executed=ob.executed,
                failed=ob.failed,
            ),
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
        dispatched=plan.commands[: result.next_index + (result.status == "faulted")],
        onboard=ob,
        posture=ex.plant.posture,
        position_m=plant_memory.position(ex.plant),
        dictionary_sha256=dictionary.sha256,
        budgets={"energy_j": plan.energy_budget_j, "time_s": plan.duration_budget_s},
    )
    attempt("events", ex.events.close)
    attempt("telemetry", ex.telemetry.close)
    body = json.dumps(summary, indent=2, allow_nan=False).encode() + b"\n"
    attempt(SUMMARY_FILE, lambda: write_atomic(out / SUMMARY_FILE, body))
    nominal = {m: float(v) for m, v in graph.lower_bounds().items()}
    if req.plot:
        title = f"sol {plan.sol} {plan.sequence}: {result.status}"
        attempt(
            PLOT_FILE,
            lambda: plot_energy(out / TELEMETRY_FILE, out / PLOT_FILE, nominal, title),
        )
    status: st.CheckpointStatus = (
        result.status if result.status in ("faulted", "halted") else "completed"
    )
    reason = "" if result.fault is None else result.fault.message
    attempt("state", lambda: write_checkpoint(result.next_index, status, reason))
    # The robot moved: an output lost at the end is a failure too (exit 3), never exit 1.
    code = _exit_code(result.status, problems)
    attempt(
        report_page.REPORT_FILE,
        lambda: report_page.write(
            out,
            summary,
            exit_code=code,
            nominal_j_per_m=nominal,
            telemetry_csv=out / TELEMETRY_FILE,
            events_jsonl=out / EVENTS_FILE,
            plot_png=out / PLOT_FILE if req.plot and (out / PLOT_FILE).exists() else None,
        ),
    )
    code = _exit_code(result.status, problems)
    return SolReport(code, out, summary, resumed_at, note, tuple(dict.fromkeys(problems)))
