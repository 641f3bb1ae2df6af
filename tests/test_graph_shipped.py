"""The shipped RoboSimian graph: its postures, symmetry, figures and hand-computed paths."""

import pytest

from rstar_exec.errors import GraphError
from rstar_exec.feasibility_graph import N_JOINTS, check_graph_file, load_graph, shipped_path

MODES = ("DRIVE", "INCHWORM", "SCULL", "WALK")
# C-bar as measured on the PyBullet robot (benchmarks/calibrate_pybullet.py --write)
NOMINAL = {"DRIVE": 30.8, "INCHWORM": 2640.0, "SCULL": 1150.0, "WALK": 9230.0}
HOME = (0.262, 1.571, -0.524, -1.571, 1.571, -0.524, 1.571)  # RoboSimian's home table
# the drive stance: our joint values that put the wheels on RoboSimian's home footprint
DRIVE = (-0.261, 1.502, -0.783, -1.324, 1.422, -0.792, 1.327)
INCHWORM = (0.195, 1.739, -0.924, -0.442, 0.912, -1.467, 2.858)
# the recorded crouch with j7 (the wrist's steering roll) turned so the wheels point
# straight ahead, as the scull rolls them (recorded j7: 1.884 front, 1.871 rear)
SCULL_FRONT = (0.031, 2.140, -1.655, -1.421, 0.996, -1.744, 1.419)
SCULL_REAR = (0.109, 2.097, -1.725, -1.326, 1.097, -1.836, 1.562)


@pytest.fixture(scope="module")
def graph():
    return load_graph()


def limbs(joints):
    """Split 32 targets into FR, RR, RL, FL limbs of 8."""
    return [joints[i * 8 : (i + 1) * 8] for i in range(4)]


def test_shipped_file_has_no_diagnostics():
    assert check_graph_file(shipped_path()) == []


def test_vocabulary(graph):
    assert graph.modes == MODES
    assert graph.safe_posture == "STOWED"
    assert {
        "STOWED",
        "DRIVE_STANCE",
        "INCHWORM_STANCE",
        "SCULL_STANCE",
        "WALK_STANCE",
        "CROUCH",
        "HIGH_STANCE",
    } <= set(graph.postures)
    assert [m for m in MODES if graph.mode_posture(m)] == list(MODES)
    assert graph.mode_posture("DRIVE") == "DRIVE_STANCE"
    assert graph.mode_posture("SCULL") == "SCULL_STANCE"


@pytest.mark.parametrize(
    "name",
    [
        "STOWED",
        "CROUCH",
        "DRIVE_STANCE",
        "INCHWORM_STANCE",
        "SCULL_STANCE",
        "HIGH_STANCE",
        "WALK_STANCE",
    ],
)
def test_joint_symmetry(graph, name):
    fr, rr, rl, fl = limbs(graph.postures[name].joints)
    assert len(graph.postures[name].joints) == N_JOINTS
    for limb in (fr, rr, rl, fl):
        assert limb[7] == 0.0  # the wheel slot of a posture
    assert fl[:7] == tuple(-x for x in fr[:7])
    assert rr[:7] == tuple(-x for x in rl[:7])
    if name != "SCULL_STANCE":  # the scull crouch's rear limbs have their own values
        assert rl[:7] == fr[:7]


def test_reference_joint_values(graph):
    assert limbs(graph.postures["DRIVE_STANCE"].joints)[0][:7] == DRIVE
    assert limbs(graph.postures["INCHWORM_STANCE"].joints)[0][:7] == INCHWORM
    fr, _, rl, _ = limbs(graph.postures["SCULL_STANCE"].joints)
    assert fr[:7] == SCULL_FRONT
    assert rl[:7] == SCULL_REAR


def test_mobility_figures(graph):
    assert graph.lower_bounds() == NOMINAL
    for mode in MODES:
        prim = graph.mobility_primitive(mode)
        assert prim.kind == "mobility"
        assert prim.from_posture == prim.to_posture == graph.mode_posture(mode)
        assert prim.energy_j == pytest.approx(NOMINAL[mode] * prim.distance_m)
    # seed 002: driving cheapest per metre, walking dearest
    bounds = graph.lower_bounds()
    order = sorted(MODES, key=lambda m: bounds[m])
    assert order[0] == "DRIVE" and order[-1] == "WALK"


def test_every_mode_reaches_every_other_and_stowed(graph):
    matrix = graph.transition_matrix()
    assert set(matrix) == {(a, b) for a in MODES for b in MODES}
    for (a, b), path in matrix.items():
        assert path.start == graph.mode_posture(a) and path.end == graph.mode_posture(b)
        assert (path.primitives == ()) == (a == b)
    for name in graph.postures:
        assert graph.reachable("STOWED", name) and graph.reachable(name, "STOWED")


def test_walk_only_through_high_stance(graph):
    assert graph.transitions_into("WALK_STANCE")[0].from_posture == "HIGH_STANCE"
    assert {p.from_posture for p in graph.transitions_into("WALK_STANCE")} == {"HIGH_STANCE"}
    assert {p.from_posture for p in graph.transitions_into("STOWED")} == {"CROUCH"}


def test_hand_computed_paths(graph):
    # DRIVE_TO_HIGH (2260 J, 6 s) + HIGH_TO_WALK (284 J, 5 s)
    p = graph.shortest_path("DRIVE_STANCE", "WALK_STANCE")
    assert p.names == ("DRIVE_TO_HIGH", "HIGH_TO_WALK")
    assert (p.energy_j, p.duration_s, p.distance_m) == (2544.0, 11.0, 0.0)
    assert p.postures == ("DRIVE_STANCE", "HIGH_STANCE", "WALK_STANCE")
    # STOWED -> SCULL: via CROUCH directly (1240 + 434 J) beats via DRIVE (1240 + 694 + 434)
    assert graph.path_to_mode("STOWED", "SCULL").names == ("UNSTOW", "CROUCH_TO_SCULL")
    # DRIVE -> STOWED: 525 + 1380 = 1905 J via CROUCH (via SCULL: 434 + 300 + 1380)
    back = graph.shortest_path("DRIVE_STANCE", "STOWED")
    assert back.names == ("DRIVE_TO_CROUCH", "STOW") and back.energy_j == 1905.0
    # by duration, SCULL -> DRIVE direct 3.9 s beats SCULL_TO_CROUCH + CROUCH_TO_DRIVE 8 s
    assert graph.shortest_path("SCULL_STANCE", "DRIVE_STANCE", "duration").names == (
        "SCULL_TO_DRIVE",
    )


def test_empty_path_and_errors(graph):
    p = graph.shortest_path("CROUCH", "CROUCH")
    assert p.primitives == () and p.energy_j == 0.0 and p.end == "CROUCH"
    with pytest.raises(GraphError, match="unknown posture"):
        graph.shortest_path("NOPE", "CROUCH")
    with pytest.raises(GraphError, match="unknown mode"):
        graph.mode_posture("FLY")
    with pytest.raises(GraphError, match="unknown path weight"):
        graph.shortest_path("CROUCH", "STOWED", "beauty")


def test_neighbours(graph):
    assert graph.neighbours("DRIVE_STANCE") == (
        "CROUCH",
        "HIGH_STANCE",
        "INCHWORM_STANCE",
        "SCULL_STANCE",
    )
    assert [p.name for p in graph.callable_from("DRIVE_STANCE")][0] == "DRIVE_STEP"


def test_graph_is_read_only(graph):
    with pytest.raises(TypeError):
        graph.postures["X"] = graph.postures["STOWED"]  # type: ignore[index]
