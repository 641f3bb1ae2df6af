"""The RoboSimian-style robot, described in code: kinematics, masses, and its URDF.

Facts from ``docs/robot.md``: a 46.66 kg torso (plus a 2.77 kg belly sled), four
identical 7-DoF limbs of 18.65 kg mounted at (+-0.293, +-0.209) with mount yaws -15, +15,
165 and 195 degrees, co-located joint pairs (j1/j2, j3/j4, j5/j6) with roll joints about
the link's long axis and pitch joints across it, link offsets 0.3095, 0.3095, 0.2253,
0.2099 m, and a wheel of radius 0.12 m at the end: 124 kg in all.

The public model's exact joint frames are not given, so the axis conventions here were
chosen by a search over axis signs so that the reference joint tables give the stated
stances approximately: the home stance puts the wheel centres at (+-0.558, +-0.530,
-0.740) against the reference (+-0.463, +-0.743, -0.711), with the wheel axes exactly
lateral (the reference's defining property of the drive stance; no sign choice matched
track and wheelbase better while keeping it); the inch-worm extension lowers the body by
0.29 m (reference 0.30) and lengthens the wheelbase by 0.55 m (reference 0.70).

Every link also carries a reflected rotor inertia (armature), as behind a geared actuator;
it keeps explicit PD damping stable at 2 ms.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

from rstar_exec.atomicfile import write_atomic

LIMBS: tuple[str, ...] = ("FR", "RR", "RL", "FL")
"""Limb order of every 32-value joint vector (docs/robot.md)."""

JOINTS_PER_LIMB = 8  # seven revolute joints and the wheel
N_JOINTS = 32

MOUNT_XY: dict[str, tuple[float, float]] = {
    "FR": (0.293, -0.209),
    "RR": (-0.293, -0.209),
    "RL": (-0.293, 0.209),
    "FL": (0.293, 0.209),
}
MOUNT_YAW_DEG: dict[str, float] = {"FR": -15.0, "RR": 15.0, "RL": 165.0, "FL": 195.0}
MOUNT_Z = -0.037  # the reference model is built upside down and flipped: +0.037 becomes -0.037
MOUNT_TO_J1 = 0.172  # along the mount frame's -y (outboard for the right limbs)
LINK_LENGTHS = (0.3095, 0.3095, 0.2253, 0.2099)  # j2->j3, j4->j5, j6->j7, j7->wheel
WHEEL_RADIUS = 0.12
WHEEL_WIDTH = 0.123

TORSO_MASS = 46.66
TORSO_COM = (0.040, -0.002, -0.074)
TORSO_INERTIA = (1.27, 2.57, 3.09)
TORSO_BOX = (0.94, 0.53, 0.38)
SLED_MASS = 2.77
SLED_BOX = (0.70, 0.40, 0.06)
SLED_BOTTOM_Z = -0.30
PITCH_LINK_MASS = 0.43
ROLL_LINK_MASS = 4.08
WHEEL_MOUNT_MASS = 3.18 + 0.45  # the wheel mount and the force/torque-sensor parts
WHEEL_MASS = 1.50
ARMATURE = 0.05  # kg m^2, reflected rotor inertia added about each limb joint's axis
WHEEL_ARMATURE = 0.10  # kg m^2, the wheel drive's reflected rotor inertia

ROBOT_MASS = (
    TORSO_MASS
    + SLED_MASS
    + 4 * (3 * PITCH_LINK_MASS + 3 * ROLL_LINK_MASS + WHEEL_MOUNT_MASS + WHEEL_MASS)
)


@dataclass(frozen=True, slots=True)
class _Link:
    name: str
    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float]
    collision: str  # "" (none), "capsule" or "wheel"
    length: float


@dataclass(frozen=True, slots=True)
class _Joint:
    name: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]


def joint_names() -> tuple[str, ...]:
    """Return the 32 actuated joint names in the shared order (limb by limb, j1..j7, wheel)."""
    return tuple(
        f"{limb}_{'wheel' if k == 8 else f'j{k}'}"
        for limb in LIMBS
        for k in range(1, JOINTS_PER_LIMB + 1)
    )


def _rod_inertia(mass: float, length: float, radius: float) -> tuple[float, float, float]:
    """Return the principal inertias (x, y, z) of a solid cylinder along z."""
    across = mass * (3 * radius**2 + length**2) / 12.0
    return (across, across, 0.5 * mass * radius**2)


def _limb(limb: str) -> tuple[list[_Link], list[_Joint]]:
    """Return the links and joints of one limb, parent first (j1 at the mount)."""
    yaw = math.radians(MOUNT_YAW_DEG[limb])
    mx, my = MOUNT_XY[limb]
    # the mount-to-j1 offset lies along the mount frame's -y axis
    ox, oy = math.sin(yaw) * MOUNT_TO_J1, -math.cos(yaw) * MOUNT_TO_J1
    roll_axis, pitch_axis = (0.0, 0.0, -1.0), (0.0, -1.0, 0.0)
    hip_axis = (0.0, 0.0, 1.0)  # j1 turns the other way: it cancels the mount yaw at home
    l1, l2, l3, l4 = LINK_LENGTHS
    arm = ARMATURE
    links: list[_Link] = []
    joints: list[_Joint] = []
    parent = "torso"
    # (joint k, axis, offset from the previous joint along -z, mass, link length, radius)
    chain = [
        (1, hip_axis, 0.0, PITCH_LINK_MASS, 0.0, 0.05),
        (2, pitch_axis, 0.0, ROLL_LINK_MASS, l1, 0.06),
        (3, roll_axis, l1, PITCH_LINK_MASS, 0.0, 0.05),
        (4, pitch_axis, 0.0, ROLL_LINK_MASS, l2, 0.06),
        (5, roll_axis, l2, PITCH_LINK_MASS, 0.0, 0.05),
        (6, pitch_axis, 0.0, ROLL_LINK_MASS, l3, 0.06),
        (7, roll_axis, l3, WHEEL_MOUNT_MASS, l4, 0.05),
    ]
    for k, axis, offset, mass, length, radius in chain:
        name = f"{limb}_l{k}"
        ix, iy, iz = (
            _rod_inertia(mass, length, radius) if length else ((0.4 * mass * radius**2,) * 3)
        )
        # the armature is added about all three axes: about the joint axis alone it would
        # break the triangle inequality of a slender link, and Bullet zeroes such a tensor
        inertia = (ix + arm, iy + arm, iz + arm)
        links.append(
            _Link(name, mass, (0.0, 0.0, -length / 2), inertia, "capsule" if length else "", length)
        )
        xyz = (mx + ox, my + oy, MOUNT_Z) if k == 1 else (0.0, 0.0, -offset)
        rpy = (0.0, 0.0, yaw) if k == 1 else (0.0, 0.0, 0.0)
        joints.append(_Joint(f"{limb}_j{k}", parent, name, xyz, rpy, axis))
        parent = name
    w_axis = 0.5 * WHEEL_MASS * WHEEL_RADIUS**2 + WHEEL_ARMATURE
    w_across = WHEEL_MASS * (3 * WHEEL_RADIUS**2 + WHEEL_WIDTH**2) / 12.0
    w_across += WHEEL_ARMATURE  # as for the links: keep the tensor physical
    links.append(
        _Link(
            f"{limb}_wheel", WHEEL_MASS, (0.0, 0.0, 0.0), (w_across, w_axis, w_across), "wheel", 0.0
        )
    )
    joints.append(
        _Joint(
            f"{limb}_wheel",
            parent,
            f"{limb}_wheel",
            (0.0, 0.0, -l4),
            (0.0, 0.0, 0.0),
            (0.0, 1.0, 0.0),
        )
    )
    return links, joints


def _base_inertial() -> tuple[float, tuple[float, float, float], tuple[float, float, float]]:
    """Return mass, centre of mass and (diagonal) inertia of torso + sled, parallel axes."""
    sled_z = SLED_BOTTOM_Z + SLED_BOX[2] / 2
    mass = TORSO_MASS + SLED_MASS
    com = tuple(
        (TORSO_MASS * c + SLED_MASS * s) / mass
        for c, s in zip(TORSO_COM, (0.0, 0.0, sled_z), strict=True)
    )
    sx, sy, sz = SLED_BOX
    sled_i = (
        SLED_MASS * (sy**2 + sz**2) / 12,
        SLED_MASS * (sx**2 + sz**2) / 12,
        SLED_MASS * (sx**2 + sy**2) / 12,
    )
    dz_t, dz_s = TORSO_COM[2] - com[2], sled_z - com[2]
    inertia = (
        TORSO_INERTIA[0] + TORSO_MASS * dz_t**2 + sled_i[0] + SLED_MASS * dz_s**2,
        TORSO_INERTIA[1] + TORSO_MASS * dz_t**2 + sled_i[1] + SLED_MASS * dz_s**2,
        TORSO_INERTIA[2] + sled_i[2],
    )
    return mass, com, inertia  # type: ignore[return-value]


def _f(v: tuple[float, ...]) -> str:
    return " ".join(f"{x:.6g}" for x in v)


def _inertial_xml(mass: float, com: tuple[float, ...], inertia: tuple[float, ...]) -> str:
    ixx, iyy, izz = inertia
    return (
        f'<inertial><origin xyz="{_f(com)}" rpy="0 0 0"/><mass value="{mass:.6g}"/>'
        f'<inertia ixx="{ixx:.6g}" iyy="{iyy:.6g}" izz="{izz:.6g}" ixy="0" ixz="0" iyz="0"/>'
        f"</inertial>"
    )


def urdf_text() -> str:
    """Return the robot's URDF (deterministic text: same bytes on every call)."""
    mass, com, inertia = _base_inertial()
    sled_z = SLED_BOTTOM_Z + SLED_BOX[2] / 2
    parts = [
        '<?xml version="1.0"?>',
        '<robot name="robosimian_like">',
        '<link name="torso">',
        _inertial_xml(mass, com, inertia),
        f'<collision><origin xyz="0 0 0"/><geometry><box size="{_f(TORSO_BOX)}"/>'
        f"</geometry></collision>",
        f'<collision><origin xyz="0 0 {sled_z:.6g}"/><geometry>'
        f'<box size="{_f(SLED_BOX)}"/></geometry></collision>',
        f'<visual><origin xyz="0 0 0"/><geometry><box size="{_f(TORSO_BOX)}"/></geometry></visual>',
        "</link>",
    ]
    for limb in LIMBS:
        links, joints = _limb(limb)
        for link, joint in zip(links, joints, strict=True):
            geo = ""
            if link.collision == "capsule":
                g = (
                    f'<origin xyz="0 0 {-link.length / 2:.6g}"/><geometry>'
                    f'<capsule radius="0.05" length="{max(link.length - 0.1, 0.01):.6g}"/>'
                    f"</geometry>"
                )
                geo = f"<collision>{g}</collision><visual>{g}</visual>"
            elif link.collision == "wheel":
                g = f'<geometry><sphere radius="{WHEEL_RADIUS}"/></geometry>'
                geo = f"<collision>{g}</collision><visual>{g}</visual>"
            parts.append(
                f'<link name="{link.name}">'
                f"{_inertial_xml(link.mass, link.com, link.inertia)}{geo}</link>"
            )
            kind = "continuous" if joint.name.endswith("wheel") else "revolute"
            limit = (
                '<limit lower="-6.2832" upper="6.2832" effort="1000" velocity="10"/>'
                if kind == "revolute"
                else '<limit effort="1000" velocity="100"/>'
            )
            parts.append(
                f'<joint name="{joint.name}" type="{kind}"><parent link="{joint.parent}"/>'
                f'<child link="{joint.child}"/><origin xyz="{_f(joint.xyz)}" '
                f'rpy="{_f(joint.rpy)}"/><axis xyz="{_f(joint.axis)}"/>{limit}'
                f'<dynamics damping="0" friction="0"/></joint>'
            )
    parts.append("</robot>")
    return "\n".join(parts) + "\n"


def write_urdf(directory: str | Path | None = None) -> Path:
    """Write the URDF once per content, atomically, and return its path.

    The file name carries the text's hash, so processes that race write identical bytes
    to a unique temporary file and ``os.replace`` it (docs/robot.md: a shared path raced).
    """
    import hashlib

    text = urdf_text()
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    folder = Path(directory) if directory is not None else Path(tempfile.gettempdir())
    path = folder / f"rstar_robosimian_{digest}.urdf"
    if path.exists() and path.read_text() == text:
        return path
    write_atomic(path, text, sync_dir=False)  # a cache file: no need to outlive a power cut
    return path
