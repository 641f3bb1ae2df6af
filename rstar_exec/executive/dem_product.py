"""The ``DEM`` downlink product: the last DEM as ``.npy`` and a PNG heat map (seed 001 Fig. 3).

The heat map draws the cells in the robot's heading frame (forward up, left to the
left), missing cells (no ray hit, or hidden by synthetic occlusion) cross-hatched black
on white so they never read as flat ground, and the robot's footprint (torso, wheels).
Both files go through the one atomic writer.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from rstar_exec.atomicfile import write_atomic
from rstar_exec.sim.observation import Observation

# the drive stance's footprint (robosimian.md): wheels at x +-0.463, y +-0.743
TORSO = (0.94, 0.53)
WHEELS = tuple((sx * 0.463, sy * 0.743) for sx in (1, -1) for sy in (1, -1))
WHEEL_SIZE = (0.24, 0.123)


def _png(obs: Observation, title: str) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    assert obs.dem is not None
    rows, cols = obs.dem.shape
    c = obs.dem_cell_m
    x0, y0 = obs.dem_x0_m, obs.dem_y0_m
    # image axes: horizontal = -y (left of the robot on the left), vertical = x forward
    extent = (-(y0 + cols * c), -y0, x0, x0 + rows * c)
    fig, ax = plt.subplots(figsize=(5, 6.5))
    ax.add_patch(
        Rectangle(
            extent[:1] + extent[2:3],
            extent[1] - extent[0],
            extent[3] - extent[2],
            facecolor="white",
            hatch="xxx",
            edgecolor="0.2",
            linewidth=0,
            zorder=0,
        )
    )
    finite = obs.dem[np.isfinite(obs.dem)]
    span = max(float(np.abs(finite).max()) if finite.size else 0.0, 0.05)
    img = ax.imshow(
        np.ma.masked_invalid(obs.dem[:, ::-1]),
        origin="lower",
        extent=extent,
        cmap="coolwarm",
        vmin=-span,
        vmax=span,
        zorder=1,
    )
    fig.colorbar(img, ax=ax, label="height above the wheel-contact plane (m)")
    ax.add_patch(
        Rectangle(
            (-TORSO[1] / 2, -TORSO[0] / 2),
            TORSO[1],
            TORSO[0],
            fill=False,
            edgecolor="k",
            linewidth=1.5,
            zorder=2,
        )
    )
    for wx, wy in WHEELS:
        ax.add_patch(
            Rectangle(
                (-wy - WHEEL_SIZE[1] / 2, wx - WHEEL_SIZE[0] / 2),
                WHEEL_SIZE[1],
                WHEEL_SIZE[0],
                facecolor="k",
                zorder=2,
            )
        )
    missing = int(np.isnan(obs.dem).sum())
    ax.set_xlim(-1.0, 1.0)
    ax.set_ylim(-0.7, x0 + rows * c + 0.05)
    ax.set_aspect("equal")
    ax.set_xlabel("left <- y (m) -> right")
    ax.set_ylabel("x ahead of the body centre (m)")
    ax.set_title(f"{title}\nmissing cells (hatched): {missing} of {obs.dem.size}", fontsize=9)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return buf.getvalue()


def write_dem_product(out_dir: Path, stem: str, obs: Observation, title: str) -> list[str]:
    """Write ``<stem>.npy`` (the DEM, NaN missing) and ``<stem>.png``; return the names."""
    assert obs.dem is not None
    buf = io.BytesIO()
    np.save(buf, np.asarray(obs.dem, dtype=np.float64), allow_pickle=False)
    names = [f"{stem}.npy", f"{stem}.png"]
    write_atomic(out_dir / names[0], buf.getvalue(), sync_dir=False)
    write_atomic(out_dir / names[1], _png(obs, title))
    return names
