"""The evaluation report: report.json holds every figure, the page and Fig. 5 come from it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rstar_exec.errors import RunRefused
from rstar_exec.learn.evaluation import Window, evaluate
from rstar_exec.learn.evaluation_report import build_report, fig5_name, write_report
from rstar_exec.learn.transitions import EpisodeSteps


def course(selector: str, seed: int, switch_at: float, *, completed: bool = True) -> EpisodeSteps:
    """A 3 m course with a bump between 1.0 and 1.6 m; WALK from ``switch_at`` to 1.8 m."""
    x = np.round(np.arange(1, 31) * 0.1, 3)
    walk = (x >= switch_at) & (x < 1.8)
    modes = np.where(walk, "WALK", "DRIVE")
    modes[np.flatnonzero(np.diff(walk.astype(int)) != 0) + 1] = ""  # the transitions
    bump = (x > 1.0) & (x < 1.6)
    rng = np.random.default_rng(seed)
    pitch = np.where(bump, 9.0 if selector == "MC" else 6.0, 1.0) + rng.uniform(0, 0.5, x.size)
    dur = np.where(walk, 3.0, 1.0)
    return EpisodeSteps.build(
        "bump",
        seed,
        "autonomous" if selector == "AC" else "expert",
        selector,
        completed,
        x_m=x,
        time_s=np.cumsum(dur),
        duration_s=dur,
        energy_j=np.where(walk, 300.0, 80.0),
        mode=modes,
        abs_pitch_deg=pitch,
        abs_roll_deg=pitch / 3,
        abs_torque_nm=np.where(walk, 12.0, 6.0),
        fault=[""] * x.size,
    )


EPISODES = [
    course("AC", 0, 1.0),
    course("AC", 1, 1.1),
    course("MC", 0, 0.8),
    course("MC", 1, 0.8),
    course("RSTAR", 0, 1.4),
]
WINDOWS = {"bump": Window(1.0, 1.6)}


def test_report_json_holds_cells_runs_and_the_fig5_traces() -> None:
    r = build_report(evaluate(EPISODES, WINDOWS), EPISODES, model_sha256="ab" * 32)
    assert r["format"] == "rstar-exec-learn-evaluation" and r["version"] == 1
    assert [c["selector"] for c in r["cells"]] == ["AC", "MC", "RSTAR"]
    assert len(r["runs"]) == 5 and r["windows"]["bump"] == {"x_start_m": 1.0, "x_end_m": 1.6}
    f5 = r["fig5"]["bump"]
    assert f5["seed"] == 0 and sorted(f5["selectors"]) == ["AC", "MC", "RSTAR"]
    assert f5["selectors"]["MC"]["fault"] == [""] * 30  # drawn as crosses where set
    assert r["cells"][2]["metrics"]["traversal_s"]["std"] == 0.0  # one run
    assert [(t["selector"], t["seed"]) for t in r["traces"]] == [
        ("AC", 0),
        ("AC", 1),
        ("MC", 0),
        ("MC", 1),
        ("RSTAR", 0),
    ]
    assert r["traces"][4]["x_m"] == EPISODES[4].x_m.tolist()
    json.dumps(r, allow_nan=False)  # no NaN anywhere


def test_write_report_writes_a_fresh_folder_and_refuses_an_existing_one(tmp_path: Path) -> None:
    out = tmp_path / "eval"
    written = write_report(evaluate(EPISODES, WINDOWS), EPISODES, out)
    assert sorted(p.name for p in written) == ["fig5_bump.png", "report.html", "report.json"]
    assert (out / fig5_name("bump")).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    page = (out / "report.html").read_text()
    assert "mean |pitch| (°)" in page and "traversal time AC/MC = " in page
    assert "data:image/png;base64," in page
    with pytest.raises(RunRefused, match="already exists"):
        write_report(evaluate(EPISODES, WINDOWS), EPISODES, out)


def test_a_run_that_never_crosses_shows_as_undefined_not_as_zero() -> None:
    eps = [*EPISODES, course("AC", 2, 1.0, completed=False)]
    x = eps[-1].x_m.copy()
    short = EpisodeSteps.build(
        "bump",
        2,
        "autonomous",
        "AC",
        False,
        **{
            k: getattr(eps[-1], k)[x < 1.3]
            for k in (
                "x_m",
                "time_s",
                "duration_s",
                "energy_j",
                "mode",
                "abs_pitch_deg",
                "abs_roll_deg",
                "abs_torque_nm",
                "fault",
            )
        },
    )
    r = build_report(evaluate([*EPISODES, short], WINDOWS), [*EPISODES, short])
    run = r["runs"][-1]
    assert run["crossed"] is False and run["values"]["traversal_s"] is None
    assert r["cells"][0]["metrics"]["traversal_s"]["n"] == 2 and r["cells"][0]["runs"] == 3


def test_write_fresh_folder_never_writes_into_an_existing_path(tmp_path: Path) -> None:
    from rstar_exec.atomicfile import write_fresh_folder

    target = tmp_path / "a" / "b"
    assert write_fresh_folder(target, [("x.txt", b"1")]) == [target / "x.txt"]
    with pytest.raises(FileExistsError):
        write_fresh_folder(target, [("y.txt", b"2")])
    (tmp_path / "link").symlink_to(tmp_path / "nowhere")
    with pytest.raises(FileExistsError):
        write_fresh_folder(tmp_path / "link", [("y.txt", b"2")])
    assert sorted(p.name for p in target.iterdir()) == ["x.txt"]
