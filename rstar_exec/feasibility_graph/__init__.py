"""The feasibility graph: verified postures (nodes) and primitives (edges), seed 002 §4.

Public API::

    from rstar_exec.feasibility_graph import load_graph
    g = load_graph()                       # the shipped RoboSimian graph
    g.shortest_path("DRIVE_STANCE", "WALK_STANCE", weight="energy")  # -> Path
    g.path_to_mode("STOWED", "SCULL"); g.transition_matrix(); g.lower_bounds()
"""

from rstar_exec.feasibility_graph.dictionary_check import check_against_dictionary
from rstar_exec.feasibility_graph.graph import FeasibilityGraph
from rstar_exec.feasibility_graph.loader import (
    build_graph,
    check_graph_file,
    load_graph,
    parse_document,
    shipped_path,
)
from rstar_exec.feasibility_graph.model import N_JOINTS, Posture, Primitive
from rstar_exec.feasibility_graph.planner import WEIGHTS, GraphPath

Path = GraphPath  # the name docs/feasibility-graph.md gives the path value

__all__ = [
    "N_JOINTS",
    "WEIGHTS",
    "FeasibilityGraph",
    "GraphPath",
    "Path",
    "Posture",
    "Primitive",
    "build_graph",
    "check_against_dictionary",
    "check_graph_file",
    "load_graph",
    "parse_document",
    "shipped_path",
]
