"""The report's figures as PNG bytes (matplotlib, Agg backend, no display needed).

Every plot reads only the report dictionary (``vv.report.build_report``), so each figure's
numbers are in report.json.
"""

from __future__ import annotations

import io
from typing import Any

import matplotlib

matplotlib.use("Agg")  # before pyplot: never look for a display
import matplotlib.pyplot as plt  # noqa: E402

_COLOURS = (
    "tab:red",
    "tab:blue",
    "tab:green",
    "tab:orange",
    "tab:purple",
    "tab:brown",
    "tab:pink",
    "tab:gray",
    "tab:olive",
    "tab:cyan",
)


def _png(fig: Any) -> bytes:
    buf = io.BytesIO()
    # Fixed metadata: the same report gives the same bytes.
    fig.savefig(buf, format="png", dpi=100, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def _colour(report: dict, label: str) -> str:
    labels = [p["label"] for p in report["policies"]]
    return _COLOURS[labels.index(label) % len(_COLOURS)]


def energy_vs_distance(report: dict, energy: str) -> bytes:
    """Energy vs distance, one panel per noise level (Fig. 8: no noise left, noise right).

    Thin lines: sample runs; thick: the worst case over all runs at each distance;
    dashed: the envelope spanned by the reference modes' cost levels.
    """
    levels = [n["name"] for n in report["noise_levels"]]
    fig, axes = plt.subplots(
        1, len(levels), figsize=(5.2 * len(levels), 4.2), squeeze=False, sharey=True
    )
    key = "m" if energy == "mobility" else "e"
    grid = report["grid_m"]
    for ax, level in zip(axes[0], levels, strict=True):
        for cell in (c for c in report["cells"] if c["noise"] == level):
            colour = _colour(report, cell["policy"])
            for s in cell["samples"]:
                ax.plot(s["d"], s[key], color=colour, alpha=0.25, linewidth=0.6)
            worst = cell["grid"][f"{energy}_max_j"]
            ax.plot(
                grid,
                [float("nan") if w is None else w for w in worst],
                color=colour,
                linewidth=2.2,
                label=f"{cell['policy']}: worst case",
            )
        env = report["envelope"]
        ax.plot(
            grid,
            [env["c_lo_j_per_m"] * x for x in grid],
            "k--",
            linewidth=0.9,
            label=f"{env['c_lo_j_per_m']:g} J/m",
        )
        ax.plot(
            grid,
            [env["c_hi_j_per_m"] * x for x in grid],
            "k:",
            linewidth=0.9,
            label=f"{env['c_hi_j_per_m']:g} J/m",
        )
        ax.set_title(f"noise: {level}")
        ax.set_xlabel("distance (m)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel(f"{energy} energy (J)")
    axes[0][-1].legend(fontsize=7, loc="upper left")
    fig.suptitle(f"{report['campaign']}: {energy} energy vs distance, {report['runs']} runs")
    fig.tight_layout()
    return _png(fig)


def final_energy(report: dict) -> bytes:
    """Distribution of each run's total energy, per policy and noise level (box: p5-p95)."""
    cells = report["cells"]
    fig, ax = plt.subplots(figsize=(max(5.0, 1.1 * len(cells) + 2), 4.2))
    stats = []
    for c in cells:
        q = c["final_energy_j"]
        stats.append(
            {
                "label": f"{c['policy']}\n{c['noise']}",
                "med": q["p50"],
                "q1": q["p5"],
                "q3": q["p95"],
                "whislo": q["min"],
                "whishi": q["max"],
                "mean": q["mean"],
                "fliers": [],
            }
        )
    boxes = ax.bxp(stats, showmeans=True, patch_artist=True)
    for patch, c in zip(boxes["boxes"], cells, strict=True):
        patch.set_facecolor(_colour(report, c["policy"]))
        patch.set_alpha(0.5)
    ax.set_ylabel("total energy of a run (J)")
    ax.set_title("final energy: box p5-p95, whiskers min-max, triangle mean")
    ax.tick_params(axis="x", labelsize=7)
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return _png(fig)


def mode_switches(report: dict) -> bytes:
    """Mode switches per run: mean (bar) and maximum (marker), per cell."""
    cells = report["cells"]
    fig, ax = plt.subplots(figsize=(max(5.0, 1.1 * len(cells) + 2), 4.0))
    xs = list(range(len(cells)))
    ax.bar(
        xs,
        [c["switches"]["mean"] for c in cells],
        color=[_colour(report, c["policy"]) for c in cells],
        alpha=0.6,
        label="mean",
    )
    ax.plot(xs, [c["switches"]["max"] for c in cells], "kv", label="max")
    ax.set_xticks(xs, [f"{c['policy']}\n{c['noise']}" for c in cells], fontsize=7)
    ax.set_ylabel("mode switches per run")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return _png(fig)


def bounds_table(report: dict) -> bytes:
    """The pass/fail table of the bounds, one row per (bound, cell)."""
    rows = [
        [
            b["name"],
            b["expect"],
            v["policy"],
            v["noise"],
            str(v["violating_runs"]),
            "" if v["worst"] is None else f"{v['worst']:.3g}",
            b["status"],
        ]
        for b in report["bounds"]
        for v in b["cells"]
    ] or [["(no bounds)"] + [""] * 6]
    fig, ax = plt.subplots(figsize=(12.0, 0.28 * (len(rows) + 1) + 0.2))
    ax.axis("off")
    table = ax.table(
        cellText=rows,
        colLabels=["bound", "expect", "policy", "noise", "violating runs", "worst", "status"],
        cellLoc="left",
        bbox=[0.0, 0.0, 1.0, 1.0],
        colWidths=[0.32, 0.06, 0.12, 0.16, 0.1, 0.09, 0.15],
    )
    table.auto_set_font_size(False)
    table.set_fontsize(8)
    ok = {"holds": "#c8f0c8", "demonstrated": "#c8e0f8"}
    for i, r in enumerate(rows, 1):
        table[i, 6].set_facecolor(ok.get(r[6], "#f8c8c8"))
    fig.subplots_adjust(left=0.01, right=0.99, top=0.99, bottom=0.01)
    return _png(fig)


def return_distance(report: dict) -> bytes:
    """Distance from leaving the reference to returning to it, per policy (slip recovery)."""
    cells = [c for c in report["cells"] if c["return_distance_m"]["count"]]
    fig, ax = plt.subplots(figsize=(max(5.0, 1.1 * len(cells) + 2), 4.0))
    if cells:
        stats = [
            {
                "label": f"{c['policy']}\n{c['noise']}",
                "med": c["return_distance_m"]["p50"],
                "q1": c["return_distance_m"]["min"],
                "q3": c["return_distance_m"]["max"],
                "whislo": c["return_distance_m"]["min"],
                "whishi": c["return_distance_m"]["max"],
                "mean": c["return_distance_m"]["mean"],
                "fliers": [],
            }
            for c in cells
        ]
        ax.bxp(stats, showmeans=True)
        ax.tick_params(axis="x", labelsize=7)
    ax.set_ylabel("return distance (m)")
    ax.set_title("leave the reference -> return to it (box: min-max, line: median)")
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return _png(fig)


FIGURES = {
    "energy_vs_distance_mobility.png": lambda r: energy_vs_distance(r, "mobility"),
    "energy_vs_distance_total.png": lambda r: energy_vs_distance(r, "total"),
    "final_energy.png": final_energy,
    "mode_switches.png": mode_switches,
    "bounds.png": bounds_table,
    "return_distance.png": return_distance,
}
