"""Walk one capability-sweep cell on the PyBullet plant and print each stride (a probe).

The cell is ``bench_mode_capability.cell_scenario(AXIS, SIZE)`` (one obstacle at 1.1 m,
the sweep's scenario), the robot in WALK_STANCE, WALK_STEP run until ``TraverseRule``'s
goal, a fault (``step_fault``), the rule's no-progress stop, or ``N`` strides. Per stride:
the body's x, the gain, energy, tilt, the stride's planned steps and perceived footholds
(FR RR RL FL, relative to the ground under the body), the footholds the probes felt,
the largest limb joint error at the end and its joint (limb.joint, 1-based), whether a
probe found no ground or a felt foothold was out of reach, and where each wheel stands
at the end (x, z of its bottom). With ``-v`` each probe window is printed as it closes:
the leg, when it touched (fraction of the window), and where the wheel (centre) is, and how far it
moved in x/y during the window (the set-down's straightness in the world).

Usage: python benchmarks/probe_walk_cell.py AXIS SIZE N [-v]
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_mode_capability as cap  # noqa: E402

from rstar_exec.executive.traverse import step_fault  # noqa: E402
from rstar_exec.feasibility_graph import load_graph  # noqa: E402
from rstar_exec.sim.capability import TRAVERSE_RULE, footprint  # noqa: E402
from rstar_exec.sim.pybullet import footing  # noqa: E402
from rstar_exec.sim.pybullet.footing import stride_footing  # noqa: E402
from rstar_exec.sim.pybullet.model import LIMBS, WHEEL_RADIUS  # noqa: E402
from rstar_exec.sim.pybullet.motor import LIMB_SLOTS  # noqa: E402
from rstar_exec.sim.pybullet.plant import PybulletPlant  # noqa: E402
from rstar_exec.sim.scenario import load_scenario  # noqa: E402


def _fmt(values: object) -> str:
    return " ".join(f"{float(v):+.2f}" for v in values)  # type: ignore[attr-defined]


def main(argv: list[str]) -> int:
    verbose = "-v" in argv
    argv = [a for a in argv if a != "-v"]
    try:
        axis, size, n = argv[0], float(argv[1]), int(argv[2])
    except (IndexError, ValueError):
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    graph = load_graph()
    with tempfile.TemporaryDirectory() as tmp:
        scenario = load_scenario(cap.cell_scenario(axis, size, Path(tmp), graph))
    goal = TRAVERSE_RULE.goal_m(cap.far_edge(scenario), footprint(graph, "WALK"))
    plant = PybulletPlant(scenario, graph, 0, posture=graph.mode_posture("WALK"))
    step = graph.mobility_primitive("WALK")
    w = plant.world
    probers: list[object] = []
    stride = plant._stride

    def wheel(leg: int) -> np.ndarray:
        return np.array(w._p.getLinkState(w.robot, 8 * leg + 7, physicsClientId=w.cid)[4])

    def recorded(q_stance: np.ndarray, primitive: object) -> object:
        motion, prober = stride(q_stance, primitive)  # type: ignore[arg-type]
        probers.append(prober)
        if verbose:
            print(f"    tiers [FR RR RL FL]: {' '.join(tiers(primitive))}", flush=True)
            felt = prober._felt
            state: dict[str, object] = {}

            def watched(leg: int) -> tuple[float, float]:
                force, z = felt(leg)
                t = clock[0]
                win = next((x for x in prober._windows if x[0] <= t < x[1]), None)
                key = state.get("win")
                if win is not None and key != win:
                    state.update(win=win, xy0=wheel(leg)[:2], done=False)
                if win is not None and not state["done"] and force >= 60.0:
                    a, b, _ = win
                    c = wheel(leg)
                    d = c[:2] - state["xy0"]  # type: ignore[operator]
                    print(
                        f"    probe {LIMBS[leg]} touched at {(t - a) / (b - a):.2f} of "
                        f"[{a:.2f},{b:.2f}] s, z={z - prober._ref_z:+.3f}, "
                        f"at ({c[0]:.3f}, {c[1]:+.3f}), moved dx={d[0]:+.3f} dy={d[1]:+.3f}",
                        flush=True,
                    )
                    state["done"] = True
                return force, z

            prober._felt = watched
            cls = type(prober)

            class Timed(cls):  # type: ignore[misc,valid-type]
                def __call__(self, t: float):  # noqa: ANN204
                    clock[0] = t
                    return cls.__call__(self, t)

            prober.__class__ = Timed
        return motion, prober

    def why(primitive: object) -> str:
        try:
            stride(np.array(graph.postures[primitive.from_posture].joints), primitive)  # type: ignore[attr-defined]
        except ValueError as e:
            f = footing_now(primitive)
            return (
                f"{e}; steps=[{_fmt(f.step)}] next=[{_fmt(f.next)}] now=[{_fmt(f.now)}]"
                f" swing=[{_fmt(f.swing)}]"
            )
        return "planned now"

    def tiers(primitive: object) -> list[str]:
        """Which rule gave each leg's step: safe, borne (square), short safe, nominal."""
        centres = np.array([wheel(k) for k in range(4)])
        yaw = float(w._p.getEulerFromQuaternion(w.base_pose()[1])[2])
        d = primitive.distance_m  # type: ignore[attr-defined]
        reach = max(footing.WALK_MAX_STEP_M, d)
        out = []
        for c in centres - np.array([0.0, 0.0, WHEEL_RADIUS]):
            safe = footing.safe_steps(plant._ground, c, yaw, reach)
            k = round(d / 0.01)
            pick = footing._nearest(safe, k)
            if pick is not None and (pick == k or pick * 0.01 >= footing.WALK_MIN_STEP_M):
                out.append("safe")
                continue
            borne = footing.borne_steps(plant._ground, c, yaw, reach)
            square = footing._nearest(borne, k)
            if square is not None and (pick is None or square > pick):
                out.append(f"borne({square * 0.01:.2f})")
            else:
                out.append("short" if pick is not None else "nominal")
        return out

    def footing_now(primitive: object) -> object:
        centres = np.array([wheel(k) for k in range(4)])
        yaw = float(w._p.getEulerFromQuaternion(w.base_pose()[1])[2])
        return stride_footing(
            centres - np.array([0.0, 0.0, WHEEL_RADIUS]),
            yaw,
            primitive.distance_m,
            plant._ground,  # type: ignore[attr-defined]
        )

    plant._stride = recorded  # type: ignore[assignment,method-assign]
    clock = [0.0]
    print(f"{axis} {size:g}: goal x {goal:.3f} m")
    t0, total, verdict = time.perf_counter(), 0.0, f"not over after {n} strides"
    gains: list[float] = []
    for i in range(n):
        if TRAVERSE_RULE.stalled(gains, step.distance_m):
            verdict = f"stuck at stride {i} (x {plant.position_m:.3f} m)"
            break
        probers.clear()
        before = plant.position_m
        out = plant.execute(step)
        gains.append(plant.position_m - before)
        total += out.energy_j
        tel = out.telemetry
        code = step_fault(out, step)
        q = w.joint_state()[0]
        line = (
            f"{i:2d} x={plant.position_m:.3f} d={gains[-1]:+.3f} E={out.energy_j:7.1f} "
            f"tilt={tel.get('tilt_rad', 0.0):.3f} jump={tel.get('max_tick_jump_m', 0.0):.4f}"
        )
        if probers:
            pr = probers[0]
            f = pr.footing  # type: ignore[attr-defined]
            err = np.abs(q[LIMB_SLOTS] - pr.motion.target[LIMB_SLOTS])  # type: ignore[attr-defined]
            j = int(np.argmax(err))
            line += (
                f" steps=[{_fmt(f.step or ())}] next=[{_fmt(f.next)}] now=[{_fmt(f.now)}]"
                f" felt={[round(v, 3) for v in pr.felt_m]}"  # type: ignore[attr-defined]
                f" err={err[j]:.3f}@{LIMBS[j // 7]}.j{j % 7 + 1}"
                f" missing={pr.missing} unreach={pr.unreachable}"  # type: ignore[attr-defined]
            )
        elif "foothold_unreachable" in tel:
            line += f" (not started: {why(step)})"
        feet = " ".join(
            f"{c[0]:.2f}/{c[2] - WHEEL_RADIUS:+.2f}" for c in (wheel(k) for k in range(4))
        )
        loads = " ".join(f"{w.wheel_ground_contact(k)[0]:4.0f}" for k in range(4))
        print(f"{line} feet=[{feet}] loads=[{loads}] fault={code}", flush=True)
        if code:
            verdict = f"{code} at stride {i} (x {plant.position_m:.3f} m)"
            break
        if plant.position_m >= goal:
            verdict = f"over after {i + 1} strides"
            break
    print(
        f"RESULT {axis} {size:g}: {verdict}, {total:.0f} J, wall {time.perf_counter() - t0:.0f} s"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
