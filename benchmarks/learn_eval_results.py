"""Seed 000's Tables I-II from an `rstar learn evaluate` report: a small JSON and the docs tables.

    python benchmarks/learn_eval_results.py REPORT_DIR [--json OUT.json] [--img DIR]

Reads REPORT_DIR/report.json (written by `rstar learn evaluate`), prints the per-obstacle
tables of docs/learning.md ("Evaluation reports", results) as Markdown, and with ``--json``
writes the cells, the runs and a one-line account of every run (how far it got, its
modes in order, where it faulted) without the per-step traces, so the file stays small.
``--img DIR`` copies the Fig. 5 PNGs into DIR as ``learn-fig5-<scenario>.png``.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path
from typing import Any

SELECTORS = ("AC", "MC", "RSTAR")
COLUMNS = (
    ("abs_pitch_deg", "\\|pitch\\| °", 1),
    ("abs_roll_deg", "\\|roll\\| °", 1),
    ("traversal_s", "time s", 0),
    ("abs_torque_nm", "\\|torque\\| N·m", 0),
    ("mode_changes", "mode changes", 1),
    ("energy_j", "energy J", 0),
)


def _runs_of_modes(modes: list[str]) -> str:
    out: list[str] = []
    for m in modes:
        if m and (not out or out[-1] != m):
            out.append(m)
    return " > ".join(out)


def account(trace: dict[str, Any]) -> dict[str, Any]:
    """Return one run's account: how far, which modes, where it faulted (step, x, kind)."""
    faults = [
        {"step": i, "x_m": round(trace["x_m"][i], 3), "kind": k}
        for i, k in enumerate(trace["fault"])
        if k
    ]
    return {
        "scenario": trace["scenario"],
        "selector": trace["selector"],
        "seed": trace["seed"],
        "completed": trace["completed"],
        "steps": len(trace["x_m"]),
        "x_final_m": round(trace["x_m"][-1], 3) if trace["x_m"] else None,
        "x_max_m": round(max(trace["x_m"]), 3) if trace["x_m"] else None,
        "energy_j": round(sum(trace["energy_j"]), 1),
        "modes": _runs_of_modes(trace["mode"]),
        "faults": faults,
    }


def _fmt(spread: dict[str, Any], digits: int) -> str:
    if spread["n"] == 0 or spread["mean"] is None:
        return "—"
    text = f"{spread['mean']:,.{digits}f}"
    if spread["n"] > 1:
        text += f" ± {spread['std']:,.{digits}f}"
    return text if spread["n"] == spread.get("_runs", spread["n"]) else f"{text} ({spread['n']})"


def _ends(accounts: list[dict[str, Any]]) -> str:
    """Return how the runs of one cell ended: the fault (or the plan's end) and where."""
    out = []
    for a in accounts:
        how = a["faults"][0]["kind"] if a["faults"] else ("done" if a["completed"] else "stops")
        out.append(f"{how} {a['x_final_m']:.2f}")
    return ", ".join(dict.fromkeys(out)) if out else "—"


def tables(report: dict[str, Any], accounts: list[dict[str, Any]]) -> str:
    """Return the Markdown table: one row per (obstacle, selector)."""
    head = ["obstacle (window m)", "sel."] + [c[1] for c in COLUMNS]
    head += ["faulted", "completed", "ended (m)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for c in report["cells"]:
        w = report["windows"][c["scenario"]]
        name = f"{c['scenario']} ({w['x_start_m']:.1f}–{w['x_end_m']:.1f})"
        row = [name, "R*" if c["selector"] == "RSTAR" else c["selector"]]
        for key, _, digits in COLUMNS:
            s = dict(c["metrics"][key])
            s["_runs"] = c["runs"]
            row.append(_fmt(s, digits))
        mine = [
            a for a in accounts if a["scenario"] == c["scenario"] and a["selector"] == c["selector"]
        ]
        row += [f"{c['faulted_runs']}/{c['runs']}", f"{c['completed']}/{c['runs']}", _ends(mine)]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def main() -> None:
    """Print the tables; write the small JSON and copy the PNGs when asked."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("report_dir", type=Path)
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--img", type=Path, default=None)
    ap.add_argument("--scenarios", default=None, help="comma-separated PNGs to copy (default all)")
    a = ap.parse_args()
    report = json.loads((a.report_dir / "report.json").read_text())
    accounts = [account(t) for t in report.get("traces", [])]
    print(tables(report, accounts))
    print()
    for r in accounts:
        where = "; ".join(f"{f['kind']} at step {f['step']} (x {f['x_m']} m)" for f in r["faults"])
        print(
            f"{r['scenario']} {r['selector']} s{r['seed']}: {r['steps']} steps to "
            f"{r['x_final_m']} m, {'completed' if r['completed'] else 'not completed'}, "
            f"{r['modes']}{', ' + where if where else ''}"
        )
    if a.json is not None:
        small = {
            "source": "benchmarks/learn_eval_results.py from `rstar learn evaluate` report.json",
            "model_sha256": report["model_sha256"],
            "window_definition": report["window_definition"],
            "metrics": report["metrics"],
            "windows": report["windows"],
            "cells": report["cells"],
            "runs": report["runs"],
            "accounts": accounts,
        }
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps(small, indent=1, allow_nan=False) + "\n")
        print(f"wrote {a.json}")
    if a.img is not None:
        wanted = None if a.scenarios is None else set(a.scenarios.split(","))
        a.img.mkdir(parents=True, exist_ok=True)
        for png in sorted(a.report_dir.glob("fig5_*.png")):
            scenario = png.stem[len("fig5_") :]
            if wanted is None or scenario in wanted:
                dest = a.img / f"learn-fig5-{scenario}.png"
                shutil.copyfile(png, dest)
                print(f"wrote {dest}")


if __name__ == "__main__":
    main()
