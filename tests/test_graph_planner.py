"""Planner properties on random small graphs, against brute-force path enumeration."""

from hypothesis import given, settings
from hypothesis import strategies as st

from rstar_exec.errors import GraphError, InputError
from rstar_exec.feasibility_graph import (
    N_JOINTS,
    FeasibilityGraph,
    Posture,
    Primitive,
    build_graph,
)

ZERO = (0.0,) * N_JOINTS


def posture(name, **kw):
    return Posture(name=name, joints=ZERO, **kw)


def transition(name, a, b, energy, duration):
    return Primitive(
        name=name,
        kind="transition",
        from_posture=a,
        to_posture=b,
        energy_j=energy,
        duration_s=duration,
    )


@st.composite
def random_graphs(draw, integer=True):
    n = draw(st.integers(2, 6))
    names = [f"P{i}" for i in range(n)]
    figure = (
        st.integers(1, 4).map(float)
        if integer
        else st.floats(0.01, 100.0, allow_nan=False, allow_infinity=False)
    )
    edges = draw(
        st.lists(
            st.tuples(st.sampled_from(names), st.sampled_from(names), figure, figure),
            min_size=n,
            max_size=16,
        )
    )
    prims = [transition(f"E{i:02d}", a, b, e, d) for i, (a, b, e, d) in enumerate(edges) if a != b]
    graph = FeasibilityGraph("random", 1, (), [posture(x) for x in names], prims)
    return graph, names, prims


def all_simple_paths(prims, a, b):
    """Every simple path a -> b, by exhaustive DFS (cycles never help: weights > 0)."""
    found = []

    def walk(node, seen, chain):
        if node == b and chain:
            found.append(tuple(chain))
            return
        for p in prims:
            if p.from_posture == node and p.to_posture not in seen:
                walk(p.to_posture, seen | {p.to_posture}, [*chain, p])

    walk(a, {a}, [])
    return found


def label(chain, weight):
    cost = sum((p.energy_j if weight == "energy" else p.duration_s) for p in chain)
    return (cost, len(chain), tuple(p.name for p in chain))


def assert_chain(path, a, b, graph):
    node = a
    for p in path.primitives:
        assert graph.primitives[p.name] == p  # an existing edge
        assert p.kind == "transition" and p.from_posture == node
        node = p.to_posture
    assert node == b == path.end and path.start == a


@settings(max_examples=200)
@given(random_graphs(), st.sampled_from(["energy", "duration"]))
def test_shortest_path_matches_brute_force_including_ties(case, weight):
    graph, names, prims = case
    for a in names:  # every ordered pair: ties are where a planner goes wrong
        for b in names:
            check_pair(graph, prims, a, b, weight)


def check_pair(graph, prims, a, b, weight):
    if a == b:
        assert graph.shortest_path(a, b, weight).primitives == ()
        return
    paths = all_simple_paths(prims, a, b)
    assert graph.reachable(a, b) == bool(paths)
    if not paths:
        try:
            graph.shortest_path(a, b, weight)
        except GraphError:
            return
        raise AssertionError("expected GraphError for an unreachable pair")
    got = graph.shortest_path(a, b, weight)
    assert_chain(got, a, b, graph)
    # integer figures: sums are exact, so the documented tie-break is checked exactly
    assert label(got.primitives, weight) == min(label(c, weight) for c in paths)
    assert got.energy_j == sum(p.energy_j for p in got.primitives)
    assert got.duration_s == sum(p.duration_s for p in got.primitives)


@settings(max_examples=100)
@given(random_graphs(integer=False), st.data(), st.sampled_from(["energy", "duration"]))
def test_never_costlier_than_any_path_with_float_figures(case, data, weight):
    graph, names, prims = case
    a, b = data.draw(st.sampled_from(names)), data.draw(st.sampled_from(names))
    paths = all_simple_paths(prims, a, b) if a != b else [()]
    if not paths or not graph.reachable(a, b):
        assert not paths or a == b
        return
    got = graph.shortest_path(a, b, weight)
    assert_chain(got, a, b, graph)
    best = min(label(c, weight)[0] for c in paths)
    assert label(got.primitives, weight)[0] <= best * (1 + 1e-12) + 1e-12


@settings(max_examples=60)
@given(random_graphs())
def test_validation_reachability_matches_brute_force(case):
    graph, names, prims = case
    postures = [posture(x, safe=(x == "P0")) for x in names]
    try:
        build_graph("random", 1, (), postures, prims)
        problems = []
    except InputError as exc:
        problems = list(exc.diagnostics)
    unreachable = {d.message.split()[1] for d in problems if d.rule == "graph-unreachable"}
    no_return = {d.message.split()[1] for d in problems if d.rule == "graph-no-return"}
    assert unreachable == {x for x in names[1:] if not all_simple_paths(prims, "P0", x)}
    assert no_return == {x for x in names[1:] if not all_simple_paths(prims, x, "P0")}
    assert {d.rule for d in problems} <= {"graph-unreachable", "graph-no-return"}


def test_tie_break_is_fewer_hops_then_names():
    ps = [posture(x) for x in "ABCD"]
    prims = [
        transition("Z_DIRECT", "A", "D", 2.0, 1.0),
        transition("A_AB", "A", "B", 1.0, 1.0),
        transition("A_BD", "B", "D", 1.0, 1.0),
        transition("Y_DIRECT", "A", "D", 2.0, 1.0),
    ]
    g = FeasibilityGraph("t", 1, (), ps, prims)
    # three paths of 2 J: one hop beats two; between the two one-hop edges, Y < Z
    assert g.shortest_path("A", "D").names == ("Y_DIRECT",)
    assert g.shortest_path("A", "D", "duration").names == ("Y_DIRECT",)


def test_tie_on_names_between_equal_length_paths():
    # Found by a random search against a planner that ignored the name tie-break:
    # two 2-hop paths P0 -> P4 of 4 J; (E00, E05) sorts before (E04, E02).
    ps = [posture(f"P{i}") for i in range(5)]
    prims = [
        transition("E00", "P0", "P2", 2.0, 1.0),
        transition("E01", "P4", "P1", 2.0, 1.0),
        transition("E02", "P1", "P4", 3.0, 1.0),
        transition("E04", "P0", "P1", 1.0, 1.0),
        transition("E05", "P2", "P4", 2.0, 1.0),
    ]
    g = FeasibilityGraph("t", 1, (), ps, prims)
    assert g.shortest_path("P0", "P4").names == ("E00", "E05")


def test_transition_matrix_agrees_with_shortest_path():
    from rstar_exec.feasibility_graph import load_graph

    g = load_graph()
    for weight in ("energy", "duration"):
        for (a, b), path in g.transition_matrix(weight=weight).items():
            assert path == g.shortest_path(g.mode_posture(a), g.mode_posture(b), weight)
    sub = g.transition_matrix(["WALK", "DRIVE"])
    assert set(sub) == {("WALK", "WALK"), ("WALK", "DRIVE"), ("DRIVE", "WALK"), ("DRIVE", "DRIVE")}
