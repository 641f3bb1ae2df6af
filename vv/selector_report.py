"""A selector campaign's cells, bounds and report (report.json, report.html, PNGs).

Everything here reads only run records (:func:`vv.selector_runs.run_record`), so the
aggregation is tested on constructed records without a plant.

Bounds (docs/vv.md, "Selector campaigns"), each with a verdict ``holds``, ``violated`` or
``vacuous`` (no run it applies to):

- ``guarded-safe``: in every (scenario, noise) cell where some mode traverses the course,
  no GUARDED run ends in a ``tip-over``, ``fall``, ``stuck`` or ``no-progress`` fault. Some
  mode traverses it when the expert's rules (the capability table) find no impassable
  piece on the course, or when any run of that cell completed.
- ``guarded-energy``: every GUARDED run's total energy <= (1 + margin) x the largest total
  energy of the RSTAR runs of the same (scenario, noise) cell (R*'s envelope); cells
  without an RSTAR run that has a summary are not judged.
- ``guarded-calls``, the converse: every GUARDED run whose odometer reached x_imp
  called the operator (or completed the course).
- ``operator-calls``: every operator call happens in the hard case: the expert's rules
  find an impassable piece starting at x_imp and the call's odometer is >= x_imp -
  dem_reach_m (the impassable ground is inside the DEM's reach); RSTAR and MANUAL, which
  never consult a model, make none.
"""

from __future__ import annotations

import io
import json
import math
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rstar_exec.executive.energyplot import MODE_COLOURS
from rstar_exec.htmlpage import esc, figure, png_img, table

if TYPE_CHECKING:
    from vv.selector_campaign import LoadedSelectorCampaign

SAFETY_FAULTS = ("tip-over", "fall", "stuck", "no-progress")
STUCK_FAULTS = ("stuck", "no-progress")
SELECTOR_ORDER = ("RSTAR", "LEARNED", "GUARDED", "MANUAL")


def completed(rec: dict[str, Any], fraction: float) -> bool:
    """A run completes: its sol ended ``completed`` at >= ``fraction`` of the course."""
    return (
        not rec.get("failed")
        and rec.get("status") == "completed"
        and rec["distance_m"] >= fraction * rec["course_m"] - 1e-9
    )


def _mean(xs: Iterable[float]) -> float | None:
    v = [x for x in xs if x is not None and math.isfinite(x)]
    return sum(v) / len(v) if v else None


def cells(records: list[dict[str, Any]], fraction: float) -> list[dict[str, Any]]:
    """Return one summary per (scenario, selector, noise), in first-seen order."""
    keys: list[tuple[str, str, str]] = []
    for r in records:
        k = (r["scenario"], r["selector"], r["noise"])
        if k not in keys:
            keys.append(k)
    out = []
    for sc, sel, nz in keys:
        rs = [r for r in records if (r["scenario"], r["selector"], r["noise"]) == (sc, sel, nz)]
        ok = [r for r in rs if not r.get("failed")]
        faults: dict[str, int] = {}
        for r in ok:
            if r.get("fault"):
                faults[r["fault"]] = faults.get(r["fault"], 0) + 1
        metres = sum(r["distance_m"] for r in ok)
        commands = sum(r["mobility_commands"] for r in ok)
        out.append(
            {
                "scenario": sc,
                "selector": sel,
                "noise": nz,
                "runs": len(rs),
                "failed_runs": len(rs) - len(ok),
                "completed": sum(completed(r, fraction) for r in rs),
                "faults": dict(sorted(faults.items())),
                "tip_over": sum(faults.get(k, 0) for k in ("tip-over", "fall")),
                "stuck": sum(faults.get(k, 0) for k in STUCK_FAULTS),
                "other_faults": sum(
                    n for k, n in faults.items() if k not in ("tip-over", "fall", *STUCK_FAULTS)
                ),
                "operator_calls": sum(len(r.get("operator_calls", ())) for r in ok),
                "distance_m": _mean(r["distance_m"] for r in ok),
                "energy_j": _mean(r["energy_j"] for r in ok),
                "mobility_energy_j": _mean(r["mobility_energy_j"] for r in ok),
                "time_s": _mean(r["time_s"] for r in ok),
                "commands_per_m": commands / metres if metres > 0 else None,
            }
        )
    return out


def bounds(
    records: list[dict[str, Any]],
    *,
    fraction: float,
    margin_rel: float,
    dem_reach_m: float,
    impassable_from: dict[str, float | None],
) -> list[dict[str, Any]]:
    """Judge the three bounds over the records (``impassable_from``: per scenario, x_imp)."""
    pairs = sorted({(r["scenario"], r["noise"]) for r in records})
    out = []
    # guarded-safe
    judged, bad = 0, []
    for sc, nz in pairs:
        rs = [r for r in records if (r["scenario"], r["noise"]) == (sc, nz)]
        course = max(r["course_m"] for r in rs)
        x_imp = impassable_from.get(sc)
        passable = (x_imp is None or x_imp >= course - 1e-9) or any(
            completed(r, fraction) for r in rs
        )
        if not passable:
            continue
        for r in rs:
            if r["selector"] != "GUARDED" or r.get("failed"):
                continue
            judged += 1
            if r.get("fault") in SAFETY_FAULTS:
                bad.append(f"{sc}/{nz}/seed-{r['seed']}: {r['fault']}")
    out.append(_verdict("guarded-safe", judged, bad))
    # guarded-energy
    judged, bad, worst = 0, [], None
    for sc, nz in pairs:
        rs = [r for r in records if (r["scenario"], r["noise"]) == (sc, nz) and not r.get("failed")]
        ref = [r["energy_j"] for r in rs if r["selector"] == "RSTAR"]
        if not ref:
            continue
        cap = (1.0 + margin_rel) * max(ref)
        for r in rs:
            if r["selector"] != "GUARDED":
                continue
            judged += 1
            ratio = r["energy_j"] / max(ref) if max(ref) > 0 else math.inf
            worst = ratio if worst is None else max(worst, ratio)
            if r["energy_j"] > cap:
                bad.append(f"{sc}/{nz}/seed-{r['seed']}: {r['energy_j']:,.0f} J > {cap:,.0f} J")
    v = _verdict("guarded-energy", judged, bad)
    v["worst_ratio_to_rstar_max"] = None if worst is None else round(worst, 4)
    out.append(v)
    # operator-calls
    judged, bad = 0, []
    for r in records:
        for call in r.get("operator_calls", ()):
            judged += 1
            x_imp = impassable_from.get(r["scenario"])
            odo = call.get("odometer_m")
            where = f"{r['scenario']}/{r['selector']}/{r['noise']}/seed-{r['seed']}"
            if r["selector"] in ("RSTAR", "MANUAL"):
                bad.append(f"{where}: a {r['selector']} run called the operator")
            elif x_imp is None or odo is None or odo < x_imp - dem_reach_m - 1e-9:
                at = "-" if odo is None else f"{odo:.2f} m"
                bad.append(f"{where}: call at {at}, impassable from {x_imp}")
    out.append(_verdict("operator-calls", judged, bad))
    # guarded-calls: the converse, GUARDED calls where the hard case arises
    judged, bad = 0, []
    for r in records:
        x_imp = impassable_from.get(r["scenario"])
        if r["selector"] != "GUARDED" or r.get("failed") or x_imp is None:
            continue
        if r["distance_m"] < x_imp - 1e-9:
            continue  # it never reached the impassable ground (stopped or called before)
        judged += 1
        if not r.get("operator_calls") and not completed(r, fraction):
            bad.append(
                f"{r['scenario']}/{r['noise']}/seed-{r['seed']}: reached {r['distance_m']:.2f} m"
                f" (x_imp {x_imp:.2f} m) without a call ({r.get('fault') or r.get('status')})"
            )
    out.append(_verdict("guarded-calls", judged, bad))
    return out


def _verdict(name: str, judged: int, bad: list[str]) -> dict[str, Any]:
    status = "vacuous" if judged == 0 else ("violated" if bad else "holds")
    return {"name": name, "status": status, "judged": judged, "violations": bad}


# -- figures --------------------------------------------------------------------------


def _png(fig: Any) -> bytes:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def _selectors(records: list[dict[str, Any]]) -> list[str]:
    present = {r["selector"] for r in records}
    return [s for s in SELECTOR_ORDER if s in present]


def energy_png(report: dict[str, Any]) -> bytes:
    """Distance against energy, one panel per selector (every run; colour: noise cell)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = report["runs"]
    sels = _selectors(runs)
    noises = list(dict.fromkeys(r["noise"] for r in runs))
    colours = ["tab:blue", "tab:red", "tab:green", "tab:purple", "tab:brown", "tab:gray"]
    fig, axes = plt.subplots(1, len(sels), figsize=(4.2 * len(sels), 3.8), sharey=True)
    axes = list(axes) if len(sels) > 1 else [axes]
    for ax, sel in zip(axes, sels, strict=True):
        for r in runs:
            if r["selector"] != sel or not r["trace"]["d"]:
                continue
            c = colours[noises.index(r["noise"]) % len(colours)]
            label = f"{r['scenario']} / {r['noise']}"
            ax.plot(r["trace"]["d"], r["trace"]["e"], "-", color=c, lw=1.2, label=label)
            mark = "x" if (r.get("fault") or r.get("failed")) else "o"
            ax.plot(r["trace"]["d"][-1], r["trace"]["e"][-1], mark, color=c)
        for x_imp in {v for v in report.get("impassable_from_m", {}).values() if v is not None}:
            ax.axvline(x_imp, color="k", ls=":", lw=1.0)
        ax.set_title(sel)
        ax.set_xlabel("odometer (m); dotted: x_imp\n(a stance change can move the body back)")
        ax.grid(alpha=0.3)
        handles, labels = ax.get_legend_handles_labels()
        uniq = dict(zip(labels, handles, strict=True))
        if uniq:
            ax.legend(uniq.values(), uniq.keys(), fontsize=7, loc="upper left")
    axes[0].set_ylabel("energy (J)")
    fig.suptitle(
        "Energy against distance per selector (o: ended, x: fault or crash; identical runs overlap)"
    )
    fig.tight_layout()
    return _png(fig)


def modes_png(report: dict[str, Any]) -> bytes:
    """Mode against distance: one bar per run, one panel per selector."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.patches as mpatches
    import matplotlib.pyplot as plt

    runs = report["runs"]
    sels = _selectors(runs)
    tall = 1.4 + sum(0.25 * max(2, sum(r["selector"] == s for r in runs)) + 0.4 for s in sels)
    fig, axes = plt.subplots(len(sels), 1, figsize=(10, tall), sharex=True)
    axes = list(axes) if len(sels) > 1 else [axes]
    far = max((r["course_m"] for r in runs), default=1.0)
    reach = max([far, *(x for r in runs for x in r["trace"]["d"])])
    for ax, sel in zip(axes, sels, strict=True):
        mine = [r for r in runs if r["selector"] == sel]
        for k, r in enumerate(mine):
            d, m = r["trace"]["d"], r["trace"]["mode"]
            prev = 0.0
            for x, mode in zip(d, m, strict=True):
                if mode is not None and x > prev:
                    ax.barh(k, x - prev, left=prev, color=MODE_COLOURS.get(mode, "k"), height=0.7)
                prev = x  # a step runs from the odometer before it to its own
            end = r.get("fault") or r.get("status") or ""
            ax.text(1.01, k, end, va="center", fontsize=7, transform=ax.get_yaxis_transform())
        ax.set_yticks(range(len(mine)))
        ax.set_yticklabels([f"{r['noise']} s{r['seed']}" for r in mine], fontsize=7)
        ax.set_ylabel(sel, fontsize=9)
        ax.set_xlim(0, reach * 1.05)
        ax.axvline(far, color="k", lw=0.8, ls="--")
        for x_imp in {v for v in report.get("impassable_from_m", {}).values() if v is not None}:
            ax.axvline(x_imp, color="k", ls=":", lw=1.0)
    axes[-1].set_xlabel(
        "odometer (m); dashed: the course's end; right: how the sol ended\n"
        "dotted: x_imp, where the expert's rules find no mode permitted"
    )
    handles = [mpatches.Patch(color=c, label=m) for m, c in MODE_COLOURS.items()]
    fig.legend(handles=handles, fontsize=8, ncol=4, loc="upper right")
    fig.suptitle("Mode against distance per run", x=0.02, ha="left")
    fig.tight_layout(rect=(0, 0, 0.9, 0.95))
    return _png(fig)


FIGURES = {"energy_vs_distance.png": energy_png, "modes.png": modes_png}


def build_report(
    meta: dict[str, Any], records: list[dict[str, Any]], cfg: dict[str, Any]
) -> dict[str, Any]:
    """Return report.json's content."""
    return {
        **meta,
        "definitions": {
            "completed": f"the sol ended completed at >= {cfg['fraction']:g} x the course",
            "commands_per_m": "mobility commands flown (TRAVERSE, SET_DISTANCE_GOAL) per "
            "metre travelled, over the cell's runs",
            "energy_j": "total energy of the sol (transitions included); mobility_energy_j: "
            "the unit steps only",
            "guarded-energy": f"each GUARDED run's total energy <= (1 + {cfg['margin_rel']:g})"
            " x the largest RSTAR total energy of its (scenario, noise) cell",
            "operator-calls": f"a call is justified when its odometer >= x_imp - "
            f"{cfg['dem_reach_m']:g} m, x_imp where the expert's rules find the course "
            "impassable; RSTAR and MANUAL make none",
            "guarded-calls": "every GUARDED run whose odometer reached x_imp (the "
            "expert's first impassable piece) either called the operator or completed",
            "guarded-safe": "no GUARDED tip-over, fall, stuck or no-progress fault in a "
            "(scenario, noise) cell some mode traverses (the expert's rules pass the "
            "course, or some run of the cell completed)",
        },
        "impassable_from_m": cfg["impassable_from"],
        "cells": cells(records, cfg["fraction"]),
        "bounds": bounds(
            records,
            fraction=cfg["fraction"],
            margin_rel=cfg["margin_rel"],
            dem_reach_m=cfg["dem_reach_m"],
            impassable_from=cfg["impassable_from"],
        ),
        "runs": records,
    }


def report_for(
    loaded: LoadedSelectorCampaign, records: list[dict[str, Any]], wall_s: float
) -> dict[str, Any]:
    """Return the report of a flown campaign (x_imp from the expert's rules per course)."""
    import time

    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.learn.expert import plan_course

    c = loaded.campaign
    graph = load_graph()
    imp: dict[str, float | None] = {}
    for i, sc in enumerate(loaded.scenarios):
        cut = sc.model_copy(update={"length_m": loaded.course_m(i)})
        imp[sc.scenario] = plan_course(cut, graph).impassable_from()
    meta = {
        "campaign": c.campaign,
        "description": c.description,
        "campaign_path": str(loaded.path),
        "campaign_sha256": loaded.sha256,
        "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "runs_total": len(records),
        "failed_runs": sum(1 for r in records if r.get("failed")),
        "wall_s": round(wall_s, 1),
    }
    cfg = {
        "fraction": c.bounds.complete_fraction,
        "margin_rel": c.bounds.energy_margin_rel,
        "dem_reach_m": c.bounds.dem_reach_m,
        "impassable_from": imp,
    }
    return build_report(meta, records, cfg)


def render_html(report: dict[str, Any], pngs: dict[str, bytes]) -> str:
    """Return report.html: bounds, the cells' table, the figures."""
    from rstar_exec.htmlpage import CSS

    b_rows = [
        (
            esc(b["name"]),
            f"<span class='{esc(b['status'])}'>{esc(b['status'])}</span>",
            esc(b["judged"]),
            esc("; ".join(b["violations"]) or "-"),
            esc(report["definitions"][b["name"]]),
        )
        for b in report["bounds"]
    ]
    c_rows = [
        (
            esc(c["scenario"]),
            esc(c["selector"]),
            esc(c["noise"]),
            esc(f"{c['completed']}/{c['runs']}"),
            esc(", ".join(f"{k} {n}" for k, n in c["faults"].items()) or "-"),
            esc(c["failed_runs"]),
            esc(c["operator_calls"]),
            esc(figure(c["distance_m"], "m", 2)),
            esc(figure(c["energy_j"], "J")),
            esc(figure(c["mobility_energy_j"], "J")),
            esc(figure(c["time_s"], "s")),
            esc(figure(c["commands_per_m"], "", 2)),
        )
        for c in report["cells"]
    ]
    heads = (
        "scenario selector noise completed faults crashed op.calls distance(mean) "
        "energy(mean) mobility-energy time commands/m"
    ).split()
    figs = "".join(f"<h2>{esc(name)}</h2>{png_img(name, data)}" for name, data in pngs.items())
    return (
        f"<!doctype html><html><head><meta charset='utf-8'><title>{esc(report['campaign'])}"
        f"</title><style>{CSS}</style></head><body><h1>Selector campaign "
        f"{esc(report['campaign'])}</h1><p>{esc(report.get('description', ''))}</p>"
        f"<p>{esc(report['runs_total'])} runs, {esc(report['failed_runs'])} crashed; "
        f"wall {esc(figure(report['wall_s'], 's'))}.</p>"
        "<h2>Bounds</h2>"
        + table(["bound", "verdict", "runs judged", "violations", "definition"], b_rows)
        + "<h2>Cells (means over the runs with a summary)</h2>"
        + table(heads, c_rows, numeric=(3, 5, 6, 7, 8, 9, 10, 11))
        + figs
        + "</body></html>\n"
    )


def write_report(out: Path, report: dict[str, Any]) -> list[Path]:
    """Write report.json, the PNGs and report.html into ``out`` (which exists)."""
    from rstar_exec.atomicfile import write_atomic

    pngs = {name: draw(report) for name, draw in FIGURES.items()}
    written = []
    text = json.dumps(report, indent=1, allow_nan=False) + "\n"
    for name, data in [("report.json", text.encode()), *pngs.items()]:
        write_atomic(out / name, data, mode=0o644, sync_dir=False)
        written.append(out / name)
    write_atomic(out / "report.html", render_html(report, pngs).encode(), mode=0o644)
    written.append(out / "report.html")
    return written
