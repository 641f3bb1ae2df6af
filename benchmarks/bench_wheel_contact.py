"""Wheel contacts, normal forces and body attitude through one mode's steps over a feature.

Builds a one-feature scenario (firm ground, friction 0.8; ``--pull N``: a backward rope
pull of N newtons from x = 0.5 m on), starts the robot in the mode's stance at x = 0 and
samples every tenth physics tick (50 Hz at dt 2 ms): each wheel's normal force on the
ground, the body's pitch and roll. Per unit step it prints the body x, the distance, the
energy, the joint error, the fault, the share of samples with all four wheels bearing
>= 5 N, each wheel's smallest force and the largest |pitch| and |roll|. ``--transition``
runs one posture transition instead, from its start posture put down ``--x`` metres
along (``place_at``). The inch-worm, scull and transition figures of docs/robot.md's
"On uneven ground" come from it, e.g.

    python benchmarks/bench_wheel_contact.py INCHWORM "{kind: mound, at_m: 1.6, \
y_m: 0.5, radius_m: 0.4, height_m: 0.1}" 8

Usage: python benchmarks/bench_wheel_contact.py MODE FEATURE STEPS [--pull N]
       python benchmarks/bench_wheel_contact.py --transition NAME FEATURE [--x M]
"""

from __future__ import annotations

import math
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim import dem as demlib
from rstar_exec.sim.pybullet import gaits
from rstar_exec.sim.pybullet.model import WHEEL_RADIUS
from rstar_exec.sim.pybullet.motor import EnergyMeter
from rstar_exec.sim.pybullet.plant import PybulletPlant
from rstar_exec.sim.scenario import MODES, load_scenario

EVERY = 10  # ticks between samples
CONTACT_N = 5.0  # a wheel bearing less is off the ground


def scenario_with(feature: str, pull_n: float = 0.0):  # noqa: ANN201 - a Scenario
    """Return a firm-ground scenario (friction 0.8) with the one ``feature`` (YAML flow).

    ``pull_n``: a backward rope pull of that force from x = 0.5 m on, for 600 s.
    """
    doc = {
        "scenario": "one",
        "length_m": 5.0,
        "surfaces": {
            "firm": {
                "friction": 0.8,
                "modes": {m: {"cost_factor": 1.0, "speed_factor": 1.0} for m in MODES},
            }
        },
        "segments": [{"from_m": 0.0, "surface": "firm"}],
        "terrain": {"x_max_m": 6.0, "features": [yaml.safe_load(feature)]},
    }
    if pull_n:
        doc["slips"] = [
            {
                "kind": "pull",
                "at_m": 0.5,
                "force_n": pull_n,
                "duration_s": 600.0,
                "progress": {m: 0.0 for m in MODES},
            }
        ]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "one.yaml"
        path.write_text(yaml.safe_dump(doc))
        return load_scenario(path)


class Recorder:
    """Wraps the plant's senses monitor: samples wheel forces and attitude at 1/EVERY."""

    def __init__(self, plant: PybulletPlant) -> None:
        self.plant = plant
        self.inner = plant._senses.monitor
        self.rows: list[np.ndarray] = []
        plant._senses.monitor = self  # type: ignore[method-assign]

    def __call__(self, t: float, tau: np.ndarray) -> float:
        """Sample, then pass the call on to the senses."""
        w = self.plant.world
        forces = [w.wheel_ground_contact(leg)[0] for leg in range(4)]
        roll, pitch, _ = w._p.getEulerFromQuaternion(w.base_pose()[1])
        self.rows.append(np.array([*forces, pitch, roll]))
        due = self.inner(t, tau)
        return min(due, t + EVERY * w.config.dt - 1e-9)

    def take(self) -> np.ndarray:
        """Return the samples since the last call (rows: four forces, pitch, roll)."""
        out = np.array(self.rows).reshape(-1, 6)
        self.rows.clear()
        return out


def summary(rows: np.ndarray) -> str:
    """Return one step's contact and attitude figures."""
    if not len(rows):
        return "(no samples)"
    on = rows[:, :4] >= CONTACT_N
    low = " ".join(f"{v:4.0f}" for v in rows[:, :4].min(axis=0))
    return (
        f"all4={on.all(axis=1).mean():.2f} minN=[{low}] "
        f"pitch={np.abs(rows[:, 4]).max():.3f} roll={np.abs(rows[:, 5]).max():.3f}"
    )


def main(argv: list[str]) -> int:
    graph = load_graph()
    if (
        argv
        and argv[0] == "--transition"
        and (len(argv) == 3 or (len(argv) == 5 and argv[3] == "--x"))
    ):
        prim = graph.primitives[argv[1]] if argv[1] in graph.primitives else None
        if prim is None or prim.kind != "transition":
            print(f"not a transition: {argv[1]}", file=sys.stderr)
            return 2
        x = float(argv[4]) if len(argv) == 5 else 0.0
        plant = PybulletPlant(scenario_with(argv[2]), graph, 0, posture=prim.from_posture)
        if x:
            place_at(plant, x)
        rec = Recorder(plant)
        out = plant.execute(prim)
        tel = out.telemetry
        print(
            f"{prim.name}: err={tel['joint_error_rad']:.3f} tilt={tel['tilt_rad']:.3f} "
            f"fault={out.fault} {summary(rec.take())}"
        )
        return 0
    pull = 0.0
    if len(argv) == 5 and argv[3] == "--pull":
        pull, argv = float(argv[4]), argv[:3]
    if len(argv) != 3 or argv[0] not in MODES or not argv[2].isdigit():
        print(__doc__.strip().splitlines()[-2].split(":", 1)[1].strip(), file=sys.stderr)
        return 2
    mode, n = argv[0], int(argv[2])
    plant = PybulletPlant(scenario_with(argv[1], pull), graph, 0, posture=graph.mode_posture(mode))
    rec = Recorder(plant)
    step = graph.mobility_primitive(mode)
    for i in range(n):
        out = plant.execute(step)
        tel = out.telemetry
        print(
            f"{i:2d} x={plant.position_m:.3f} d={tel.get('true_distance_m', 0.0):+.3f} "
            f"E={out.energy_j:6.0f} err={tel.get('joint_error_rad', math.nan):.3f} "
            f"fault={out.fault} {summary(rec.take())}",
            flush=True,
        )
        if out.fault:
            break
    return 0


def place_at(plant: PybulletPlant, x: float, settle_s: float = 1.5) -> None:
    """Put the standing robot ``x`` further along +x, on the terrain there, and settle it.

    The body is turned to the plane through the ground under its four wheels and set
    5 mm above the highest of them, then held in its posture (rear pair braked, as the
    plant's start) for ``settle_s``: the physics puts it down on its wheels.
    """
    w, p = plant.world, plant.world._p
    q = np.array(plant.graph.postures[plant.posture].joints)
    pos, orn = w.base_pose()
    centres = (
        np.array([s[4] for s in p.getLinkStates(w.robot, [7, 15, 23, 31], physicsClientId=w.cid)])
        - pos
    )
    xy = centres[:, :2] + np.array([pos[0] + x, pos[1]])
    ground = np.array([w.terrain.height_under(float(a), float(b)) for a, b in xy])
    _, b, c = demlib.contact_plane(np.column_stack([xy, ground]))
    orn = p.getQuaternionFromEuler((math.atan(c), -math.atan(b), 0.0), physicsClientId=w.cid)
    rot = np.array(p.getMatrixFromQuaternion(orn, physicsClientId=w.cid)).reshape(3, 3)
    here = p.getMatrixFromQuaternion(w.base_pose()[1], physicsClientId=w.cid)
    local = centres @ np.array(here).reshape(3, 3)
    drop = ground - (rot @ local.T).T[:, 2] + WHEEL_RADIUS + 0.005
    state = w.full_state()
    state["base"] = [pos[0] + x, pos[1], float(drop.max()), *orn, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    state["qd"] = [0.0] * len(q)
    w.set_full_state(state)
    zero, charged = np.zeros(len(q)), np.ones(len(q), bool)
    hold = np.zeros(4)
    w.run(lambda t: (q, zero, gaits.ANCHORED, charged), settle_s, EnergyMeter(), hold)


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
