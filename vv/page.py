"""report.html: one self-contained page (tables, sentences, every PNG inline) from report.json.

The page reads only the report dictionary, so every figure it shows is in report.json.
Numbers are plain figures with thousands separators (``23,090 J``, never ``2.309e+04``);
nothing on it is wider than the window (tables scroll inside their box, images shrink).
"""

from __future__ import annotations

import base64
import html
import math
from typing import Any

# What each figure shows, in a sentence, under its heading.
CAPTIONS = {
    "energy_vs_distance_mobility.png": (
        "Energy of the mobility primitives against distance, one panel per noise level. "
        "Thin lines: sample runs; thick: the largest energy any run had at each distance; "
        "black lines: the envelope spanned by the reference modes' cost levels."
    ),
    "energy_vs_distance_total.png": (
        "As above, with the posture transitions' energy included (the envelope is checked "
        "on the mobility energy unless a bound says total)."
    ),
    "final_energy.png": "Each run's total energy, per policy and noise level.",
    "mode_switches.png": "Mode switches per run: mean (bar) and largest (marker).",
    "bounds.png": "The bound verdicts as a table (the same as the table above).",
    "return_distance.png": (
        "Distance from the first switch away from the reference mode to the first switch "
        "back, over the runs that returned."
    ),
}


def plain(x: float | None, unit: str = "") -> str:
    """Return ``x`` as a plain figure with thousands separators and an optional unit.

    Three significant figures at least, no exponent: 23,090 / 150 / 50.04 / 0.0125.
    """
    if x is None or not math.isfinite(x):
        return "-"
    a = abs(x)
    if a >= 100 or x == int(x) and a < 1e15:
        text = f"{x:,.0f}"
    elif a >= 10:
        text = f"{x:,.1f}"
    elif a >= 1:
        text = f"{x:,.2f}"
    elif a >= 0.001:
        text = f"{x:.4f}".rstrip("0")
    else:
        text = "0.000" if x >= 0 else "-0.000"
    return f"{text} {unit}".rstrip()


def _bound_rows(report: dict[str, Any]) -> str:
    esc = html.escape
    rows = []
    for b in report["bounds"]:
        unit = b["worst_unit"] or ""
        for v in b["cells"]:
            rows.append(
                f"<tr><td>{esc(b['name'])}</td><td>{esc(v['policy'])}</td>"
                f"<td>{esc(v['noise'])}</td><td class='n'>{plain(v['violating_runs'])} of "
                f"{plain(v['runs'])}</td><td class='n'>"
                f"{plain(v['worst'], unit) if b['worst_unit'] else ''}</td>"
                f"<td class='{esc(b['status'])}'>{esc(b['status'])}</td></tr>"
            )
    return "".join(rows)


def _bound_sentences(report: dict[str, Any]) -> str:
    esc = html.escape
    items = []
    for b in report["bounds"]:
        expect = (
            "must hold"
            if b["expect"] == "hold"
            else "is expected to FAIL (a baseline shown unbounded); "
            "'demonstrated' means it failed on every cell it names"
        )
        items.append(
            f"<li><b>{esc(b['name'])}</b> ({esc(b['kind'])}, {esc(expect)}): "
            f"{esc(b['explanation'])}</li>"
        )
    return "".join(items)


def _cell_rows(report: dict[str, Any]) -> str:
    esc = html.escape
    return "".join(
        f"<tr><td>{esc(c['policy'])}</td><td>{esc(c['noise'])}</td>"
        f"<td class='n'>{plain(c['runs'])}</td>"
        f"<td class='n'>{plain(c['final_energy_j']['mean'])}</td>"
        f"<td class='n'>{plain(c['final_energy_j']['max'])}</td>"
        f"<td class='n'>{plain(c['mobility_energy_j']['max'])}</td>"
        f"<td class='n'>{plain(c['seen_cost_j_per_m']['mean'])}</td>"
        f"<td class='n'>{plain(c['switches']['mean'])}</td>"
        f"<td class='n'>{plain(c['switches']['max'])}</td>"
        f"<td class='n'>{plain(c['completed_runs'])}</td>"
        f"<td class='n'>{plain(c['return_distance_m']['mean'])}</td></tr>"
        for c in report["cells"]
    )


def _footer(report: dict[str, Any]) -> str:
    esc = html.escape
    versions = ", ".join(
        f"{esc(k)} {esc(str(v) if v is not None else 'not installed')}"
        for k, v in report["versions"].items()
    )
    return (
        f"<footer><p>Produced by {versions}. Campaign file "
        f"{esc(report['campaign_file'])}, sha256 <code>{esc(report['campaign_sha256'])}"
        f"</code>; report format {report['report_version']}. "
        f"{esc(report['tolerance']['rule'])}</p></footer>"
    )


STYLE = """body{font-family:sans-serif;margin:1.5em auto;max-width:1200px;padding:0 1em;
line-height:1.4}.scroll{overflow-x:auto;max-width:100%}
table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #aaa;padding:3px 8px}
td.n{text-align:right;white-space:nowrap}.holds{background:#c8f0c8}
.demonstrated{background:#c8e0f8}.violated,.not-demonstrated{background:#f8c8c8}
img{max-width:100%;height:auto;display:block}figure{margin:1em 0}
figcaption{color:#333;margin:0.3em 0}footer{margin-top:2em;border-top:1px solid #aaa;
color:#444;font-size:90%;overflow-wrap:anywhere}code{overflow-wrap:anywhere}"""


def _envelope(env: dict[str, Any]) -> str:
    lo, hi = env["c_lo_j_per_m"], env["c_hi_j_per_m"]
    if lo == hi:
        return f"envelope: the reference mode's cost level, {plain(lo, 'J/m')}"
    return f"envelope from {plain(lo, 'J/m')} (cheapest reference mode) to {plain(hi, 'J/m')}"


def render_html(report: dict[str, Any], pngs: dict[str, bytes]) -> str:
    """Return a self-contained HTML page: tables, sentences and every PNG inline (base64)."""
    esc = html.escape
    imgs = "".join(
        f"<figure><h3>{esc(name)}</h3><img alt='{esc(name)}' src='data:image/png;base64,"
        f"{base64.b64encode(data).decode('ascii')}'/>"
        f"<figcaption>{esc(CAPTIONS.get(name, ''))}</figcaption></figure>"
        for name, data in pngs.items()
    )
    verdict = "PASSED: every bound holds" if report["passed"] else "FAILED: a bound is violated"
    legs = ", ".join(
        f"{leg['mode']} {plain(leg['distance_m'], 'm')}" for leg in report["reference"]
    )
    env = report["envelope"]
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>V&amp;V: {esc(report["campaign"])}</title><style>{STYLE}</style></head><body>
<h1>V&amp;V campaign {esc(report["campaign"])}: {verdict}</h1>
<p>{esc(report["description"])}</p>
<p>Plant <b>{esc(report["plant"])}</b>, scenario <b>{esc(report["scenario"])}</b>; reference
{esc(legs)}; {plain(report["runs"])} runs per cell, master seed {report["master_seed"]};
{_envelope(env)}.</p>
<h2>Bounds</h2><ul>{_bound_sentences(report)}</ul>
<p>{esc(report["tolerance"]["rule"])}</p>
<div class="scroll"><table><tr><th>bound</th><th>policy</th><th>noise</th>
<th>violating runs</th><th>worst figure</th><th>status</th></tr>{_bound_rows(report)}</table></div>
<h2>Cells</h2><div class="scroll"><table><tr><th>policy</th><th>noise</th><th>runs</th>
<th>mean energy (J)</th><th>max energy (J)</th><th>max mobility energy (J)</th>
<th>mean cost seen by the policy (J/m)</th><th>mean switches</th><th>max switches</th>
<th>completed runs</th><th>mean return distance (m)</th></tr>{_cell_rows(report)}</table></div>
<h2>Figures</h2>{imgs}
{_footer(report)}</body></html>
"""
