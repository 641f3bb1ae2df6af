"""The operator call (seed 001 §III-C): no mode is permitted, so the robot halts and asks.

When the QPDF gate permits no mode (every ``P(Q_c > 0) <= 0.8``), neither LEARNED nor
GUARDED may choose, and nor may the executive's own fault response: stowing over an
obstacle can be the dangerous act. :func:`halt` therefore commands no primitive at all:
the robot holds its posture, brakes on. It downlinks what the model saw — the DEM
(``operator_call_<n>_dem.npy`` / ``.png``, :mod:`dem_product`) and the QPDF plot
(``operator_call_<n>_qpdf.png``: each mode's Q distribution against 0 and its ``P(Q > 0)``
against the 0.8 threshold) — into the sol's output folder through the atomic writer, and
writes ``OPERATOR_CALL`` (per-mode ``P(Q > 0)`` and means, the files) and ``CMD_FAILED``.
The session then saves the on-board state with status ``halted`` (the plant's snapshot
kept, so the next sol continues from where the robot stands) and ends the sol with exit 5.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Any

import numpy as np

from rstar_exec.atomicfile import write_atomic
from rstar_exec.errors import OutputError
from rstar_exec.executive.eventlog import Event
from rstar_exec.executive.faults import Fault
from rstar_exec.learn.gate import THRESHOLD


def qpdf_png(
    modes: tuple[str, ...],
    mean: dict[str, float | None],
    p_positive: dict[str, float],
    title: str,
    sd: dict[str, float] | None = None,
) -> bytes:
    """Return the QPDF plot: per mode its Q distribution (a spike for a zero variance).

    Args:
        modes: the mode names, in order.
        mean: the mixture mean of each mode (None: the model has no Q for it).
        p_positive: ``P(Q > 0)`` of each mode.
        title: the figure's title.
        sd: per mode the standard deviation of a single-Gaussian view (default 0: PWC).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bars) = plt.subplots(1, 2, figsize=(9, 3.8), gridspec_kw={"width_ratios": [3, 2]})
    known = [v for v in mean.values() if v is not None and math.isfinite(v)]
    span = max([abs(v) for v in known] + [1.0]) * 1.3
    x = np.linspace(-span, span, 400)
    ax.axvspan(0.0, span, color="0.92", zorder=0, label="Q > 0")
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, m in enumerate(modes):
        mu, s = mean.get(m), (sd or {}).get(m, 0.0)
        colour = colours[k % len(colours)]
        if mu is None:
            ax.plot([], [], color=colour, label=f"{m}: no learned Q")
        elif s > 0:
            ax.plot(
                x,
                np.exp(-0.5 * ((x - mu) / s) ** 2) / (s * math.sqrt(2 * math.pi)),
                color=colour,
                label=m,
            )
        else:
            ax.axvline(mu, color=colour, linewidth=2.5, label=f"{m}: Q = {mu:.2f} (point value)")
    ax.axvline(0.0, color="k", linewidth=0.8)
    ax.set_xlim(-span, span)
    ax.set_xlabel("Q (expected discounted reward)")
    ax.set_ylabel("QPDF density (a point value: a spike)")
    ax.legend(fontsize=7, loc="upper left")
    p = [float(p_positive.get(m, 0.0)) for m in modes]
    bars.bar(modes, p, color=[colours[k % len(colours)] for k in range(len(modes))])
    for k, pk in enumerate(p):  # a zero bar is invisible: its value is written on the axis
        bars.text(k, pk + 0.02, f"{pk:.2f}", ha="center", va="bottom", fontsize=8)
    bars.axhline(THRESHOLD, color="r", linestyle="--", label=f"threshold {THRESHOLD}")
    bars.set_ylim(0.0, 1.05)
    bars.set_ylabel("P(Q > 0): permitted above the threshold")
    bars.legend(fontsize=7, loc="upper right")
    bars.tick_params(axis="x", labelsize=8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return buf.getvalue()


def write_products(ex: Any, index: int, call: Fault) -> tuple[list[str], str]:
    """Write the DEM and the QPDF plot into the output folder; return (names, problem)."""
    out: Path | None = ex.out_dir
    if out is None:
        return [], "no output folder: products not written"
    stem = f"operator_call_{index + 1:03d}"
    ob = ex.onboard
    title = f"sol {ex.sol} command {index + 1}: operator call at {ob.distance_m:.2f} m"
    files: list[str] = []
    try:
        if ex.last_observation is not None:
            from rstar_exec.executive.dem_product import write_dem_product

            files += write_dem_product(out, f"{stem}_dem", ex.last_observation, title)
        png = qpdf_png(
            tuple(ex.graph.modes),
            call.details.get("mean", {}),
            call.details.get("p_positive", {}),
            f"{title} ({call.details.get('selector', '')}): no mode has P(Q > 0) > {THRESHOLD}",
        )
        write_atomic(out / f"{stem}_qpdf.png", png)
        files.append(f"{stem}_qpdf.png")
    except Exception as exc:  # noqa: BLE001 - the robot is halted; name the loss, go on
        return files, f"{type(exc).__name__}: {exc}"
    return files, ""


def halt(ex: Any, index: int, name: str, call: Fault) -> Any:
    """Answer an ``operator-call``: hold, brakes on, products, events; a ``halted`` result.

    Args:
        ex: the executive.
        index: the command whose decision found nothing permitted.
        name: its mnemonic.
        call: the ``operator-call`` fault (details: selector, p_positive, mean).
    """
    from rstar_exec.executive.runner import SolResult

    files, problem = write_products(ex, index, call)
    ex.onboard.failed += 1
    ob = ex.onboard
    records = (
        (
            Event.OPERATOR_CALL,
            {
                "selector": call.details.get("selector", ""),
                "product": getattr(ex.selector, "product", ""),
                "p_positive": call.details.get("p_positive", {}),
                "mean": call.details.get("mean", {}),
                "threshold": THRESHOLD,
                "posture": str(ex.plant.posture),
                "mode": ob.mode,
                "brakes_on": True,
                "odometer_m": ob.distance_m,
                "files": files,
                "problem": problem,
            },
        ),
        (
            Event.CMD_FAILED,
            {
                "command": index + 1,
                "cmd": name,
                "reason": call.message,
                "fault": call.kind,
                "response": "OPERATOR_CALL",
            },
        ),
    )
    for event, args in records:
        try:
            ex.emit(event, **args)
        except OutputError:
            pass  # the log failed now: the record went to stderr
    ex.cmd_index = None
    return SolResult("halted", index, call)
