"""The report a person reads: plain figures, units, sentences, versions, layout, fresh folders."""

from __future__ import annotations

import html
import json
import os
import re
import struct
import subprocess
from pathlib import Path

import pytest

from vv.campaign import load_campaign
from vv.page import plain
from vv.plots import FIGURES, energy_vs_distance, envelope_labels
from vv.report import build_report
from vv.runner import run_campaign
from vv.versions import package_versions

RSTAR = str(Path(os.environ.get("VIRTUAL_ENV", "/work/venv")) / "bin" / "rstar")
SMOKE = load_campaign("ci-smoke")


@pytest.fixture(scope="module")
def report() -> dict:
    return build_report(run_campaign(SMOKE, runs=12, workers=1))


def _png_size(data: bytes) -> tuple[int, int]:
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


def _rstar(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([RSTAR, *args], capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize(
    ("x", "unit", "text"),
    [
        (23090.4, "J", "23,090 J"),
        (-150.0, "J", "-150 J"),
        (3500.0, "", "3,500"),
        (50.04, "J", "50.0 J"),
        (1.517, "m", "1.52 m"),
        (0.0125, "m", "0.0125 m"),
        (1.7e-15, "J", "0.000 J"),
        (10000000, "", "10,000,000"),
        (None, "J", "-"),
        (float("nan"), "", "-"),
    ],
)
def test_plain_figures_have_separators_and_no_exponent(x, unit, text) -> None:
    assert plain(x, unit) == text


def test_report_records_the_versions_and_the_tolerance(report: dict) -> None:
    v = report["versions"]
    assert v["python"] and v["platform"] and v["numpy"]
    assert {k: v[k] for k in package_versions()} == package_versions()
    assert v["rstar-exec"] == __import__("rstar_exec").__version__
    assert "dask" not in v  # a local run
    tol = report["tolerance"]
    assert (tol["abs_j"], tol["abs_m"], tol["rel"]) == (1e-9, 1e-9, 1e-12)
    assert "1e-9 J" in tol["rule"] and "1e-12" in tol["rule"]


def test_every_bound_says_what_it_compares_with_units(report: dict) -> None:
    by_name = {b["name"]: b for b in report["bounds"]}
    env = by_name["rstar-inside-envelope"]
    assert env["worst_unit"] == "J" and env["worst_is"] == "largest excess beyond the envelope"
    assert "30.8 J/m x d - 150 J" in env["explanation"]
    assert "2,640 J/m x d + 150 J" in env["explanation"]
    done = by_name["rstar-completes"]
    assert done["worst_unit"] is None and all(c["worst"] is None for c in done["cells"])
    assert "goal distance" in done["explanation"]


def test_the_page_reads_at_1280_px(report: dict) -> None:
    from vv.page import render_html

    pngs = {name: draw(report) for name, draw in FIGURES.items()}
    page = render_html(report, pngs)
    text = re.sub(r"data:image/png;base64,[A-Za-z0-9+/=]+", "", page)
    body = (
        text.split("<body>")[1]
        .split("<footer>")[0]
        .replace(html.escape(report["tolerance"]["rule"]), "")
    )
    assert not re.search(
        r"\b\d+(\.\d+)?[eE][+-]?\d+\b", body
    )  # no 2.309e+04 (the tolerance says 1e-9)
    assert "23,090" in text or re.search(r"\d,\d\d\d", text)
    # every image inline, none wider than the window; no fixed widths beyond 1280 px
    assert page.count("data:image/png;base64,") == len(pngs) and "src='http" not in page
    for data in pngs.values():
        assert _png_size(data)[0] <= 1280
    widths = [int(w) for w in re.findall(r"(?<!max-)width:\s*(\d+)px", text)]
    assert all(w <= 1280 for w in widths)
    footer = text.split("<footer>")[1]
    for key, value in report["versions"].items():
        assert key in footer and str(value) in footer
    assert "worst figure" in text and "-150 J" in text


def test_energy_plot_of_four_levels_is_a_two_by_two_grid_1280_px_wide() -> None:
    rep = build_report(run_campaign(load_campaign("fig8-noise"), runs=8, workers=1))
    assert len(rep["noise_levels"]) == 4
    w, h = _png_size(energy_vs_distance(rep, "mobility"))
    assert w == 1280 and 700 < h < 1000  # two rows of two, not 2080 x 420 in a row


def test_an_envelope_of_one_level_gets_one_legend_entry() -> None:
    assert envelope_labels(29.6, 29.6) == [("cost level of the reference mode: 29.6 J/m", 29.6)]
    assert [x for _, x in envelope_labels(29.6, 2640.0)] == [29.6, 2640.0]


def test_envelope_lines_reach_the_end_of_the_longest_trace(report: dict) -> None:
    from vv.plots import _far_end

    longest = max(max(s["d"]) for c in report["cells"] for s in c["samples"])
    assert longest > report["grid_m"][-1]  # traces overshoot the goal: the case at hand
    assert _far_end(report, "m") == longest


@pytest.mark.parametrize("kind", ["folder", "file", "dangling-symlink", "symlink-to-folder"])
def test_vv_run_refuses_an_existing_out_and_changes_nothing(tmp_path: Path, kind: str) -> None:
    out = tmp_path / "out"
    target = tmp_path / "elsewhere"
    if kind == "folder":
        out.mkdir()
        (out / "report.json").write_text("theirs")
    elif kind == "file":
        out.write_text("theirs")
    elif kind == "dangling-symlink":
        out.symlink_to(target)
    else:
        target.mkdir()
        out.symlink_to(target)
    before = sorted(str(p) for p in tmp_path.rglob("*"))
    proc = _rstar("vv", "run", "ci-smoke", "--runs", "4", "--workers", "1", "--out", str(out))
    assert proc.returncode == 1, proc.stderr
    assert f"--out {out} already exists; give a new --out" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert sorted(str(p) for p in tmp_path.rglob("*")) == before
    if kind == "folder":
        assert (out / "report.json").read_text() == "theirs"
    if kind == "symlink-to-folder":
        assert list(target.iterdir()) == []


def test_the_default_out_is_always_a_fresh_folder(tmp_path: Path) -> None:
    taken = tmp_path / "vv-out" / "ci-smoke"
    taken.mkdir(parents=True)
    (taken / "report.json").write_text("theirs")
    args = [RSTAR, "vv", "run", "ci-smoke", "--runs", "4", "--workers", "1", "--quiet"]
    for _ in range(2):
        proc = subprocess.run(args, capture_output=True, text=True, timeout=300, cwd=tmp_path)
        assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    # verdicts with units and what the figure is, never a bare "worst -150"
    assert (
        "holds  rstar-inside-envelope (envelope, expect hold): 0 of 8 runs violate it; "
        "every run stayed inside, the closest 150 J from its edge"
    ) in lines[0]
    assert lines[1].endswith("rstar-completes (completes, expect hold): 0 of 8 runs violate it")
    assert "worst" not in proc.stdout
    assert (taken / "report.json").read_text() == "theirs"
    for name in ("ci-smoke-2", "ci-smoke-3"):
        assert json.loads((tmp_path / "vv-out" / name / "report.json").read_text())["passed"]


def test_energy_panels_are_titled_by_level_with_one_shared_legend(report: dict) -> None:
    import matplotlib.pyplot as plt

    from vv.plots import _far_end, energy_figure

    fig = energy_figure(report, "mobility")
    try:
        shown = [ax for ax in fig.axes if ax.get_visible()]
        assert [ax.get_title() for ax in shown] == [
            f"noise: {n['name']}" for n in report["noise_levels"]
        ]
        assert all(ax.get_legend() is None for ax in shown)  # no per-panel legend
        (legend,) = fig.legends
        labels = [t.get_text() for t in legend.get_texts()]
        assert len(labels) == len(set(labels))
        assert "envelope, dearest reference mode: 2,640 J/m" in labels
        far = _far_end(report, "m")
        for ax in shown:  # the envelope lines run to the longest trace's end
            ends = [line.get_xdata()[-1] for line in ax.get_lines() if line.get_color() == "k"]
            assert ends and all(e == far for e in ends)
    finally:
        plt.close(fig)


@pytest.mark.parametrize("name", ["noise-kinds", "slip-recovery", "fig8-noise"])
def test_no_figure_of_a_shipped_campaign_is_wider_than_1280_px(name: str) -> None:
    rep = build_report(run_campaign(load_campaign(name), runs=4, workers=1))
    for fig, draw in FIGURES.items():
        width, _ = _png_size(draw(rep))
        assert width <= 1280, (fig, width)


def test_a_one_level_envelope_is_named_once_on_the_page(report: dict) -> None:
    from vv.page import render_html

    one = dict(report, envelope={"c_lo_j_per_m": 29.6, "c_hi_j_per_m": 29.6})
    page = render_html(one, {})
    assert "cost level, 29.6 J/m" in page and "29.6 J/m to 29.6 J/m" not in page
    assert "from 30.8 J/m (cheapest reference mode) to 2,640 J/m" in render_html(report, {})
