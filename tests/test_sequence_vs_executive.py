"""Differential: the checker's nominal estimate equals what the executive spends.

On flat
ground (the ``flat`` scenario runs every mode at the graph's nominal figures, no noise).

Two independent walks of the same sequence through the same graph: the checker's
(``Plan.estimated_*``, ``Plan.end_posture``) and the executive's on the surrogate plant.
A slip in either (a transition path, a unit-step count, a WAIT) shows up here.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rstar_exec.cli import main
from rstar_exec.dictionary import load_dictionary
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.sequence import check_file

SEQUENCES = sorted((Path(__file__).parent.parent / "sequences").glob("*.yaml"))


@pytest.mark.parametrize("path", SEQUENCES, ids=[p.stem for p in SEQUENCES])
def test_estimate_matches_flat_ground_run(
    path: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    plan = check_file(path, load_dictionary(), load_graph()).plan
    assert plan is not None
    out = tmp_path / "run"
    with pytest.raises(SystemExit) as exc:
        main(
            [
                "uplink",
                str(path),
                "--plant",
                "surrogate",
                "--scenario",
                "flat",
                "--seed",
                "1",
                "--out",
                str(out),
                "--state",
                str(tmp_path / "state.json"),
                "--no-plot",
            ]
        )
    capsys.readouterr()
    assert exc.value.code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["rstar_switches"] == 0
    # The summary rounds energy to 0.1 J and time to the millisecond.
    assert summary["energy_j"] == pytest.approx(plan.estimated_energy_j, abs=0.05)
    assert summary["time_s"] == pytest.approx(plan.estimated_duration_s, abs=5e-4)
    assert summary["final_state"]["posture"] == plan.end_posture
