"""benchmarks/calibrate_pybullet.py --write: the figures land in the YAML, checked, atomically.

No physics here: the measured figures are made up, the writing is the real code on copies
of the shipped files.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

from rstar_exec.errors import InputError
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sim.scenario import MODES, SCENARIO_DIR, load_scenario

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location(
    "calibrate_pybullet", ROOT / "benchmarks" / "calibrate_pybullet.py"
)
assert _spec is not None and _spec.loader is not None
cal = importlib.util.module_from_spec(_spec)
sys.modules["calibrate_pybullet"] = cal
_spec.loader.exec_module(cal)

GRAPH = load_graph()
FIGURES = {
    "DRIVE": cal.ModeFigures(
        31.04, 0.0996, GRAPH.mobility_primitive("DRIVE").duration_s + 0.3, 3.1, -0.41, 12.5
    ),
    "INCHWORM": cal.ModeFigures(2777.7, 0.19, 5.882, 530.0, 0.61, 2.34),
    "SCULL": cal.ModeFigures(1234.5, 0.2, 10.0, 247.0, 0.2, 3.5),
    "WALK": cal.ModeFigures(11111.0, 0.077, 10.0, 855.0, -6.5, 4.0),
}
# odd ones overrun their commanded duration by a settle (kept), even ones match within a
# few physics steps (written)
TRANSITIONS = {
    name: (1000.0 + i, p.duration_s + (0.3 if i % 2 else 0.004))
    for i, (name, p) in enumerate(
        sorted((n, q) for n, q in GRAPH.primitives.items() if q.kind == "transition")
    )
}


def _graph_copy(tmp_path: Path) -> tuple[Path, str]:
    text = cal.graph_text(
        cal.GRAPH_YAML.read_text(encoding="utf-8"), FIGURES, TRANSITIONS, GRAPH, "test figures"
    )
    path = tmp_path / "g.yaml"
    path.write_text(text, encoding="utf-8")
    return path, text


def test_graph_gets_cbar_energy_and_transition_figures(tmp_path: Path) -> None:
    path, text = _graph_copy(tmp_path)
    g = load_graph(path)
    assert g.lower_bounds() == {
        "DRIVE": 31.0,
        "INCHWORM": 2780.0,
        "SCULL": 1230.0,
        "WALK": 11100.0,
    }  # three significant figures
    for mode in MODES:
        prim = g.mobility_primitive(mode)
        assert prim.energy_j == pytest.approx(g.lower_bounds()[mode] * prim.distance_m)
        # the gait is sized from the unit distance: it is never rewritten
        assert prim.distance_m == GRAPH.mobility_primitive(mode).distance_m
    # a duration the gait overruns (settle) keeps the commanded figure; the others are written
    assert g.mobility_primitive("DRIVE").duration_s == GRAPH.mobility_primitive("DRIVE").duration_s
    for i, (name, (_, measured)) in enumerate(sorted(TRANSITIONS.items())):
        assert g.primitives[name].energy_j == float(f"{1000.0 + i:.3g}")
        want = GRAPH.primitives[name].duration_s if i % 2 else float(f"{measured:.4g}")
        assert g.primitives[name].duration_s == want
    assert g.postures == GRAPH.postures  # nothing else moved
    assert text.count(cal.MARK) == 1 and "test figures" in text


def test_rewriting_replaces_the_figures_and_the_stamp(tmp_path: Path) -> None:
    _, once = _graph_copy(tmp_path)
    twice = cal.graph_text(once, FIGURES, TRANSITIONS, GRAPH, "second run")
    assert twice.count(cal.MARK) == 1 and "second run" in twice and "test figures" not in twice
    assert twice.replace("second run", "test figures") == once


def test_pull_scenarios_get_progress_and_energy_factor(tmp_path: Path) -> None:
    for name in cal.PULL_SCENARIOS:
        src = (SCENARIO_DIR / f"{name}.yaml").read_text(encoding="utf-8")
        text = cal.scenario_text(src, FIGURES, "test pulls")
        assert cal.scenario_text(text, FIGURES, "test pulls") == text  # idempotent
        path = tmp_path / f"{name}.yaml"
        path.write_text(text, encoding="utf-8")
        sc = load_scenario(path)
        assert sc.slips and all(
            s.progress == {"DRIVE": -0.41, "INCHWORM": 0.61, "SCULL": 0.2, "WALK": -6.5}
            for s in sc.slips
        )
        assert all(
            s.energy_factor == {"DRIVE": 12.5, "INCHWORM": 2.34, "SCULL": 3.5, "WALK": 4.0}
            for s in sc.slips
        )
        # only the pulls' figures changed
        assert sc.surfaces == load_scenario(name).surfaces
        assert [s.at_m for s in sc.slips] == [s.at_m for s in load_scenario(name).slips]


def test_a_figure_the_loader_refuses_changes_nothing(tmp_path: Path) -> None:
    target = tmp_path / "slip-rope.yaml"
    original = (SCENARIO_DIR / "slip-rope.yaml").read_text(encoding="utf-8")
    target.write_text(original, encoding="utf-8")
    wild = {**FIGURES, "WALK": cal.ModeFigures(9000.0, 0.07, 10.0, 700.0, -60.0, 4.0)}
    with pytest.raises(InputError):
        cal._replace_checked(target, cal.scenario_text(original, wild, "x"), load_scenario)
    assert target.read_text(encoding="utf-8") == original
    assert [p.name for p in tmp_path.iterdir()] == ["slip-rope.yaml"]  # no temp left
