"""Stateful test: random sols, injected faults and power losses, restarts, and invariants.

The machine uplinks random (valid) sequences through the real validator and executive on
a real surrogate, sometimes with a fault injected at a unit step and sometimes with a
simulated power loss (an exception the executive must not catch, like SIGKILL), and then
restarts. Invariants after every rule: the event log only grows, the counters in the
on-board state match the log, the robot is always in a graph posture, and no mobility
primitive ever ran outside its mode's posture. A resumed sol must end with the summary
an uninterrupted run from the same starting state gives.
"""

from __future__ import annotations

import math
import shutil
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import event, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, invariant, precondition, rule

from rstar_exec.dictionary import load_dictionary
from rstar_exec.executive import session
from rstar_exec.executive import state as S
from rstar_exec.executive.eventlog import read_events
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sequence import check_file
from rstar_exec.sim.plant import Outcome
from rstar_exec.sim.scenario import load_scenario
from rstar_exec.sim.surrogate import SurrogatePlant

DICT = load_dictionary()
GRAPH = load_graph()
SCENARIO = load_scenario("slip-rope-noisy")
MODES = GRAPH.modes
POSTURES = tuple(GRAPH.postures)


class PowerLoss(BaseException):  # noqa: N818 - a simulated kill, not an error
    """Raised by the test plant to stop the process mid-primitive, as SIGKILL would."""


class RecordingPlant(SurrogatePlant):
    """The real surrogate, recording every primitive's start posture, with one injection.

    Fault classes no scenario produces at an arbitrary step (NaN power at step k, a
    power loss) are injected here; everything else is the surrogate's own physics.
    """

    def __init__(self, *args, inject: tuple[str, int] | None, seen: list, **kw) -> None:
        super().__init__(*args, **kw)
        self.inject = inject
        self.seen = seen
        self.mobility_steps = 0

    def execute(self, primitive):  # noqa: ANN001, ANN201
        self.seen.append((primitive.kind, primitive.mode, self.posture))
        if primitive.kind == "mobility":
            self.mobility_steps += 1
            if self.inject is not None and self.mobility_steps == self.inject[1]:
                kind = self.inject[0]
                if kind == "power-loss":
                    raise PowerLoss
                out = super().execute(primitive)
                if kind == "nan-power":
                    return Outcome(out.distance_m, math.nan, out.duration_s, out.telemetry)
                return Outcome(0.0, out.energy_j, out.duration_s, out.telemetry, fault=kind)
        return super().execute(primitive)


def _command() -> st.SearchStrategy[str]:
    mode = st.sampled_from(MODES)
    dist = st.sampled_from([0.1, 0.2, 0.3, 0.5])
    return st.one_of(
        st.builds(
            lambda m, d: f"  - cmd: TRAVERSE\n    args: {{distance_m: {d}, mode: {m}}}\n",
            mode,
            dist,
        ),
        st.builds(
            lambda m, d: f"  - cmd: SET_DISTANCE_GOAL\n    args: {{mode: {m}, distance_m: {d}}}\n",
            mode,
            dist,
        ),
        st.builds(
            lambda p: f"  - cmd: GOTO_POSTURE\n    args: {{posture: {p}}}\n",
            st.sampled_from(POSTURES),
        ),
        st.builds(
            lambda m, v: (
                f"  - cmd: RSTAR_SET_LOWER_BOUND\n    args: {{mode: {m}, value_j_per_m: {v}}}\n"
            ),
            mode,
            st.sampled_from([10.0, 50.0]),
        ),
        st.builds(
            lambda a: f"  - cmd: RSTAR_SET_PARAMS\n    args: {{alpha: {a}}}\n",
            st.sampled_from([0.05, 0.2]),
        ),
        st.just("  - cmd: WAIT\n    args: {duration_s: 5.0}\n"),
        st.just("  - cmd: DOWNLINK\n"),
        st.just("  - cmd: SET_ARTICULATION\n    args: {enabled: true}\n"),
    )


class ExecutiveMachine(RuleBasedStateMachine):
    """Sols, faults and restarts against a small model of what must hold."""

    def __init__(self) -> None:
        super().__init__()
        self.tmp = Path(tempfile.mkdtemp(prefix="exec-sm-"))
        self.state = self.tmp / "state.json"
        self.sol = 0
        self.seen: list = []
        self.logs: dict[Path, bytes] = {}
        self.pending: dict | None = None  # an interrupted sol waiting for its restart

    def teardown(self) -> None:
        shutil.rmtree(self.tmp, ignore_errors=True)

    # -- helpers -------------------------------------------------------------------------
    def _plan(self, commands: list[str]):  # noqa: ANN202
        self.sol += 1
        path = self.tmp / f"seq-{self.sol}.yaml"
        path.write_text(
            f"sequence: sm-{self.sol}\nsol: {self.sol}\n"
            f"dictionary: {{name: robosimian, version: 1}}\ncommands:\n" + "".join(commands)
        )
        result = check_file(path, DICT, GRAPH)
        return path, result.plan

    def _run(
        self,
        seq: Path,
        plan,
        out: Path,
        seed: int,
        state: Path,  # noqa: ANN001
        inject: tuple[str, int] | None,
    ) -> session.SolReport | None:
        req = session.SolRequest(
            sequence_sha256=session.file_sha256(seq),
            plant="surrogate",
            scenario="slip-rope-noisy",
            seed=seed,
            out_dir=out,
            state_path=state,
            plot=False,
        )

        def make(s: int, posture: str) -> RecordingPlant:
            return RecordingPlant(
                SCENARIO,
                GRAPH,
                np.random.default_rng(s),
                inject=inject,
                seen=self.seen,
                posture=posture,
            )

        try:
            return session.run_sol(
                plan=plan,
                dictionary=DICT,
                graph=GRAPH,
                request=req,
                loaded=session.open_state(state, DICT.sha256),
                make_plant=make,
            )
        except PowerLoss:
            return None

    def _bounds(self) -> dict[str, float]:
        if not self.state.exists():
            return GRAPH.lower_bounds()
        return dict(S.read_state(self.state, DICT.sha256).payload.lower_bounds)

    # -- rules ---------------------------------------------------------------------------
    @rule(
        commands=st.lists(_command(), min_size=1, max_size=5),
        inject=st.none()
        | st.tuples(
            st.sampled_from(["nan-power", "locked-wheel", "joint-tracking", "power-loss"]),
            st.integers(1, 4),
        ),
        seed=st.integers(0, 3),
    )
    def uplink(self, commands: list[str], inject: tuple[str, int] | None, seed: int) -> None:
        # An interrupted sol still pending is abandoned: ground uplinks a new sequence,
        # which starts afresh (the learned bounds of the last checkpoint are kept).
        self.pending = None
        seq, plan = self._plan(commands)
        if plan is None:  # the validator refused it (flight rules): nothing ran
            event("refused by the validator")
            return
        before = self.state.read_bytes() if self.state.exists() else None
        bounds_before = self._bounds()
        out = self.tmp / f"out-{self.sol}"
        report = self._run(seq, plan, out, seed, self.state, inject)
        if "RSTAR_SET_LOWER_BOUND" not in {c.name for c in plan.commands}:
            # eq. 19-20: learning only ever lowers a bound; only ground may raise one.
            after = self._bounds()
            assert all(after[m] <= bounds_before[m] for m in MODES)
        if report is None:
            event("power loss mid-sol")
            self.pending = {"seq": seq, "plan": plan, "out": out, "seed": seed, "before": before}
            return
        self._check_report(report, plan, out)
        event(f"sol ended {report.summary['status']}")
        if inject is None or inject[0] == "power-loss":
            # Never reached the injection: every command completed.
            assert report.exit_code == 0 and report.summary["status"] == "completed"
        if report.exit_code == 3:
            assert report.summary["final_state"]["posture"] == GRAPH.safe_posture

    @precondition(lambda self: self.pending is not None)
    @rule(again=st.none() | st.integers(1, 3))
    def restart(self, again: int | None) -> None:
        p = self.pending
        inject = None if again is None else ("power-loss", again)
        report = self._run(p["seq"], p["plan"], p["out"], p["seed"], self.state, inject)
        if report is None:
            event("power loss again after a restart")
            return
        event("resumed after a power loss")
        self.pending = None
        assert report.resumed_at is not None
        self._check_report(report, p["plan"], p["out"])
        # The same sol, run uninterrupted from the same starting state, ends the same.
        ref_state = self.tmp / "ref-state.json"
        ref_state.unlink(missing_ok=True)
        if p["before"] is not None:
            ref_state.write_bytes(p["before"])
        ref_out = self.tmp / f"ref-{self.sol}"
        shutil.rmtree(ref_out, ignore_errors=True)
        ref = self._run(p["seq"], p["plan"], ref_out, p["seed"], ref_state, None)
        assert ref is not None and ref.summary == report.summary

    def _check_report(self, report: session.SolReport, plan, out: Path) -> None:  # noqa: ANN001
        events = read_events(out / "events.jsonl")
        done = {e["command"] - 1 for e in events if e["event"] == "CMD_COMPLETED"}
        failed = sum(e["event"] == "CMD_FAILED" for e in events)
        s = report.summary
        assert s["commands_executed"] == len(done)
        assert s["commands_failed"] == failed <= 1
        assert s["commands_executed"] + s["commands_failed"] <= len(plan.commands)
        if s["status"] == "completed":
            assert done == set(range(len(plan.commands)))
        ck = S.read_state(self.state, DICT.sha256).payload.checkpoint
        assert ck.counters.executed == len(done) and ck.counters.failed == failed

    # -- invariants ----------------------------------------------------------------------
    @invariant()
    def logs_only_grow(self) -> None:
        for path in self.tmp.glob("out-*/events.jsonl"):
            now = path.read_bytes()
            old = self.logs.get(path, b"")
            assert now.startswith(old[: old.rfind(b"\n") + 1])
            self.logs[path] = now
            seqs = [e["seq"] for e in read_events(path)]
            assert seqs == list(range(len(seqs)))  # numbered without gaps, across restarts

    @invariant()
    def robot_in_graph_postures_and_mobility_in_mode_posture(self) -> None:
        for kind, mode, posture in self.seen:
            assert posture in GRAPH.postures
            if kind == "mobility":
                assert posture == GRAPH.mode_posture(mode)

    @invariant()
    def state_file_always_readable(self) -> None:
        if self.state.exists():
            assert isinstance(S.read_state(self.state, DICT.sha256), S.Loaded)


ExecutiveMachine.TestCase.settings = settings(max_examples=25, stateful_step_count=8, deadline=None)
TestExecutiveMachine = ExecutiveMachine.TestCase
