"""What the robot sensed during one primitive: one immutable :class:`Observation`.

Proprioception is sampled at ``TRACE_HZ`` inside the primitive (the trace) and summarised
per step (mean and max over the trace); the exteroceptive part is the DEM (``dem.py``)
after the step, as scanned (NaN: missing) and as the height map says (``dem_truth``, for
evaluation only). A plant that cannot see (the surrogate) reports ``None``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TRACE_HZ = 10.0

LIMBS = ("FR", "RR", "RL", "FL")
CHANNELS: tuple[str, ...] = (
    "pitch_rad",  # nose up positive (IMU, with the scenario's noise)
    "roll_rad",  # left side up positive (IMU, with noise)
    "speed_cmd_mps",  # the primitive's commanded speed (unit distance / duration)
    "speed_mps",  # body speed along its heading
    "lateral_speed_mps",  # body speed to its left
    "vertical_speed_mps",  # body speed up
    "body_height_m",  # body centre above the ground under it
    *(f"limb_torque_nm_{limb}" for limb in LIMBS),  # |tau| of joints 1-7 of a limb
    *(f"wheel_torque_nm_{limb}" for limb in LIMBS),  # |tau| of the wheel
)
"""The proprioceptive channels, in trace column order."""


def _frozen(a: np.ndarray | None) -> np.ndarray | None:
    if a is None:
        return None
    a = np.array(a)  # a copy, its dtype kept (the occlusion mask stays boolean)
    a.flags.writeable = False
    return a


@dataclass(frozen=True, slots=True, eq=False)
class Observation:
    """One primitive's senses (arrays read-only).

    Attributes:
        names: the trace's column names (``CHANNELS``).
        trace_t: (T,) sample times since the primitive began, s.
        trace: (T, C) samples at ``TRACE_HZ``.
        mean, max: (C,) per-step summaries over the trace.
        mode: the primitive's mode (None for a transition).
        posture: the posture after the primitive.
        time_in_mode_s: time spent in ``mode`` up to the end of this primitive.
        dem: (rows, cols) scanned DEM, m above the wheel-contact plane, NaN missing
            (real and synthetic occlusion); None when the plant has no scanner.
        dem_truth: the same cells from the height map (evaluation only).
        dem_hidden: the cells synthetic occlusion hid.
        dem_cell_m, dem_x0_m, dem_y0_m: the DEM grid (heading frame).
        rays: rays cast for this DEM.
        stance_height_m: the body height the primitive's postures hold on level ground
            (the lower of start and end; NaN: unknown), for the fall rule.
    """

    names: tuple[str, ...]
    trace_t: np.ndarray
    trace: np.ndarray
    mean: np.ndarray
    max: np.ndarray
    mode: str | None
    posture: str
    time_in_mode_s: float
    dem: np.ndarray | None = None
    dem_truth: np.ndarray | None = None
    dem_hidden: np.ndarray | None = None
    dem_cell_m: float = 0.1
    dem_x0_m: float = 0.0
    dem_y0_m: float = 0.0
    rays: int = 0
    stance_height_m: float = float("nan")

    @classmethod
    def build(
        cls,
        trace_t: np.ndarray,
        trace: np.ndarray,
        *,
        mode: str | None,
        posture: str,
        time_in_mode_s: float,
        **dem: object,
    ) -> Observation:
        """Summarise a trace (mean and max per channel) into a frozen observation."""
        trace = np.asarray(trace, dtype=np.float64).reshape(-1, len(CHANNELS))
        if len(trace):
            mean, top = trace.mean(axis=0), trace.max(axis=0)
        else:
            mean = top = np.full(len(CHANNELS), np.nan)
        arrays = {k: _frozen(v) if isinstance(v, np.ndarray) else v for k, v in dem.items()}
        return cls(
            CHANNELS,
            _frozen(trace_t),  # type: ignore[arg-type]
            _frozen(trace),  # type: ignore[arg-type]
            _frozen(mean),  # type: ignore[arg-type]
            _frozen(top),  # type: ignore[arg-type]
            mode,
            posture,
            float(time_in_mode_s),
            **arrays,  # type: ignore[arg-type]
        )

    def __eq__(self, other: object) -> bool:
        """Return whether two observations hold the same values (NaN equals NaN)."""
        if not isinstance(other, Observation):
            return NotImplemented
        for f in self.__slots__:
            a, b = getattr(self, f), getattr(other, f)
            if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
                if not (
                    isinstance(a, np.ndarray)
                    and isinstance(b, np.ndarray)
                    and a.shape == b.shape
                    and np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
                ):
                    return False
            elif a != b and not (a != a and b != b):  # NaN scalars compare equal here
                return False
        return True

    __hash__ = None  # type: ignore[assignment]

    def channel(self, name: str) -> np.ndarray:
        """Return one channel's trace."""
        return self.trace[:, self.names.index(name)]

    def summary(self) -> dict[str, float]:
        """Return the per-step figures for telemetry: ``obs_<channel>_mean``/``_max``."""
        out: dict[str, float] = {}
        for i, name in enumerate(self.names):
            out[summary_name(name, "mean")] = float(self.mean[i])
            out[summary_name(name, "max")] = float(self.max[i])
        out["obs_time_in_mode_s"] = self.time_in_mode_s
        if self.dem is not None:
            out["obs_dem_coverage"] = float(np.isfinite(self.dem).mean())
        return out


def summary_name(channel: str, stat: str) -> str:
    """Return the telemetry name of a channel's statistic (a limb suffix stays last).

    The dictionary's channel names are lower case with an optional upper-case suffix:
    ``limb_torque_nm_FR`` -> ``obs_limb_torque_nm_mean_FR``.
    """
    head, _, tail = channel.rpartition("_")
    if tail.isupper():
        return f"obs_{head}_{stat}_{tail}"
    return f"obs_{channel}_{stat}"


def summary_channels() -> tuple[str, ...]:
    """Return every telemetry channel :meth:`Observation.summary` can report."""
    names = [summary_name(c, s) for c in CHANNELS for s in ("mean", "max")]
    return (*names, "obs_time_in_mode_s", "obs_dem_coverage")
