"""The report's figures as PNG bytes (matplotlib, Agg backend, no display needed).

Every plot reads only the report dictionary (``vv.report.build_report``), so each figure's
numbers are in report.json.
"""

from __future__ import annotations

import io
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")  # before pyplot: never look for a display
import matplotlib.lines  # noqa: E402
import matplotlib.patches  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import StrMethodFormatter  # noqa: E402
from matplotlib.transforms import Bbox  # noqa: E402

from vv.page import plain  # noqa: E402

if TYPE_CHECKING:
    from matplotlib.typing import LineStyleType

THOUSANDS = StrMethodFormatter("{x:,.0f}")  # axis figures as 17,500, never 1.75e4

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


def _colour(report: dict[str, Any], label: str) -> str:
    labels = [p["label"] for p in report["policies"]]
    return _COLOURS[labels.index(label) % len(_COLOURS)]


def _far_end(report: dict[str, Any], key: str) -> float:
    """Return the longest distance any plotted trace reaches (traces overshoot the goal)."""
    far: float = report["grid_m"][-1]
    for cell in report["cells"]:
        for t in (*cell["samples"], *cell["worst"].values()):
            far = max(far, max((x for x in t["d"] if x is not None), default=far))
    return far


def envelope_labels(c_lo: float, c_hi: float) -> list[tuple[str, float]]:
    """Return the envelope's lines as (legend label, J/m): one line when both levels agree."""
    if c_lo == c_hi:
        return [(f"cost level of the reference mode: {c_lo:,.4g} J/m", c_lo)]
    return [
        (f"envelope, cheapest reference mode: {c_lo:,.4g} J/m", c_lo),
        (f"envelope, dearest reference mode: {c_hi:,.4g} J/m", c_hi),
    ]


def energy_vs_distance(report: dict[str, Any], energy: str) -> bytes:
    """Return the PNG of :func:`energy_figure`."""
    return _png(energy_figure(report, energy))


def energy_figure(report: dict[str, Any], energy: str) -> Any:
    """Energy vs distance, one panel per noise level (Fig. 8: no noise left, noise right).

    Thin lines: sample runs; thick: the worst case over all runs at each distance;
    black: the envelope spanned by the reference modes' cost levels, drawn over the whole
    distance the traces cover. Panels in rows of two, 1,280 px wide, and one legend below
    them all: a colour per policy, then the line styles (so nine policies need 9 + 4
    entries, not 2 x 9 + 2).
    """
    levels = [n["name"] for n in report["noise_levels"]]
    ncols = 1 if len(levels) == 1 else 2
    nrows = -(-len(levels) // ncols)
    policies = [p["label"] for p in report["policies"]]
    lines = envelope_labels(report["envelope"]["c_lo_j_per_m"], report["envelope"]["c_hi_j_per_m"])
    legend_cols = 4 if ncols == 2 else 3
    legend_rows = -(-(len(policies) + 2 + len(lines)) // legend_cols)
    fig, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(12.8 if ncols == 2 else 9.6, 3.9 * nrows + 0.8 + 0.25 * legend_rows),
        squeeze=False,
        sharey=True,
        sharex=True,
        layout="constrained",
    )
    key = "m" if energy == "mobility" else "e"
    grid = report["grid_m"]
    far = _far_end(report, key)
    for k, ax in enumerate(axes.flat):
        if k >= len(levels):
            ax.set_visible(False)
            continue
        level = levels[k]
        for cell in (c for c in report["cells"] if c["noise"] == level):
            colour = _colour(report, cell["policy"])
            for s in cell["samples"]:
                ax.plot(s["d"], s[key], color=colour, alpha=0.3, linewidth=0.7)
            worst = cell["grid"][f"{energy}_max_j"]
            ax.plot(
                grid, [float("nan") if w is None else w for w in worst], color=colour, linewidth=2.2
            )
        for (_, slope), style in zip(lines, ("k--", "k:"), strict=False):
            ax.plot([0.0, far], [0.0, slope * far], style, linewidth=1.1)
        ax.set_title(f"noise: {level}", fontsize=11)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=10)
        ax.yaxis.set_major_formatter(THOUSANDS)
        ax.set_xlim(0.0, far * 1.02)
        if k % ncols == 0:
            ax.set_ylabel(f"{energy} energy (J)", fontsize=10)
        if k + ncols >= len(levels):
            ax.set_xlabel("distance (m)", fontsize=10)
            ax.tick_params(labelbottom=True)
    Line = matplotlib.lines.Line2D
    handles = [Line([], [], color=_colour(report, p), linewidth=2.2, label=p) for p in policies]
    handles += [
        Line([], [], color="0.3", linewidth=2.2, label="thick: largest energy of any run"),
        Line([], [], color="0.3", alpha=0.5, linewidth=0.8, label="thin: sample runs"),
    ]
    styles: tuple[LineStyleType, ...] = ("--", ":")
    handles += [
        Line([], [], color="k", linestyle=style, linewidth=1.1, label=label)
        for (label, _), style in zip(lines, styles, strict=False)
    ]
    fig.legend(
        handles=handles, loc="outside lower center", ncol=legend_cols, fontsize=10, frameon=False
    )
    fig.suptitle(
        f"{report['campaign']}: {energy} energy vs distance, {report['runs']:,} runs per cell",
        fontsize=12,
    )
    return fig


def _box_legend(ax: Any, box: str) -> None:
    """Say what a box plot's parts are: matplotlib's median line and mean triangle."""
    ax.legend(
        handles=[
            matplotlib.lines.Line2D([], [], color="tab:orange", label="median"),
            matplotlib.lines.Line2D(
                [], [], color="tab:green", marker="^", linestyle="none", label="mean"
            ),
            matplotlib.patches.Patch(facecolor="none", edgecolor="black", label=box),
        ],
        fontsize=8,
        loc="best",
    )


def final_energy(report: dict[str, Any]) -> bytes:
    """Distribution of each run's total energy, per policy and noise level (box: p5-p95)."""
    cells = report["cells"]
    fig, ax = plt.subplots(figsize=(min(12.8, max(7.0, 1.1 * len(cells) + 2)), 4.2))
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
    ax.yaxis.set_major_formatter(THOUSANDS)
    ax.set_title("final energy of each run")
    _box_legend(ax, "box: 5th-95th percentile, whiskers: min-max")
    ax.tick_params(axis="x", labelsize=7)
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return _png(fig)


def mode_switches(report: dict[str, Any]) -> bytes:
    """Mode switches per run: mean (bar) and maximum (marker), per cell."""
    cells = report["cells"]
    fig, ax = plt.subplots(figsize=(min(12.8, max(7.0, 1.1 * len(cells) + 2)), 4.0))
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


def bounds_table(report: dict[str, Any]) -> bytes:
    """The pass/fail table of the bounds, one row per (bound, cell)."""
    rows = [
        [
            b["name"],
            b["expect"],
            v["policy"],
            v["noise"],
            f"{v['violating_runs']:,} of {v['runs']:,}",
            "" if v["worst"] is None else plain(v["worst"], b["worst_unit"] or ""),
            b["status"],
        ]
        for b in report["bounds"]
        for v in b["cells"]
    ] or [["(no bounds)"] + [""] * 6]
    fig, ax = plt.subplots(figsize=(12.0, 0.28 * (len(rows) + 1) + 0.2))
    ax.axis("off")
    table = ax.table(
        cellText=rows,
        colLabels=[
            "bound",
            "expect",
            "policy",
            "noise",
            "violating runs",
            "worst figure",
            "status",
        ],
        cellLoc="left",
        bbox=Bbox.from_bounds(0.0, 0.0, 1.0, 1.0),  # the whole axes, as [0, 0, 1, 1] was
        colWidths=[0.32, 0.06, 0.12, 0.16, 0.1, 0.09, 0.15],
    )
    table.auto_set_font_size(False)
    table.set_fontsize(8)
    ok = {"holds": "#c8f0c8", "demonstrated": "#c8e0f8"}
    for i, r in enumerate(rows, 1):
        table[i, 6].set_facecolor(ok.get(r[6], "#f8c8c8"))
    fig.subplots_adjust(left=0.01, right=0.99, top=0.99, bottom=0.01)
    return _png(fig)


def return_distance(report: dict[str, Any]) -> bytes:
    """Distance from leaving the reference to returning to it, per policy (slip recovery)."""
    cells = [c for c in report["cells"] if c["return_distance_m"]["count"]]
    fig, ax = plt.subplots(figsize=(min(12.8, max(7.0, 1.1 * len(cells) + 2)), 4.0))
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
        _box_legend(ax, "box: min-max")
    ax.set_ylabel("return distance (m)")
    ax.set_title("distance from leaving the reference mode to returning to it")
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
