"""The reward of one unit step for the terrain-aware selectors (seeds 000 and 001).

A weighted sum (seed 000 §III, seed 001 §III-A), weights in one config file
(``rstar_exec/learn/data/reward.yaml``, loaded once at the edge):

1. operator label ``ℓ ∈ {−1, 0, +1}``: −1 dangerous (a fault, tip-over, stuck, or the
   expert's mark), +1 marked acceptable, 0 unmarked — weight ``label``;
2. tilt: ``−tilt · Σ_{θ ∈ {pitch, roll}} (exp(min(|θ|, θ_clip)/θ0) − 1)`` for
   ``|θ| > θ_thr``, 0 below. The clip (ours; the seeds' robot never turned over) bounds
   the term at the tip-over angle: past it the step is a fault, labelled −1, and how far
   past says nothing more — unclipped, one upside-down transition (|θ| ≈ 130°) scored
   −29,043 and set a whole Q bin;
3. mode change: ``−switch_per_kj · E_transition / 1000`` (the transition path's energy);
4. progress: ``progress_per_m · Δx`` (metres gained along the heading);
5. roughness: ``−roughness_s_per_m · sqrt(v_y² + v_z²)`` (seed 000 §IV-A);
6. energy (ours): ``−energy_per_kj_per_m · C / 1000``, C the step's J/m, what R* minimises.

Every component is kept, and a dataset keeps what each step's facts are made of (label,
transition and mobility energy, progress, the step's 10 Hz trace), so
:func:`step_facts` rebuilds them and a dataset is re-scored under any reward file
without recollecting (``dataset.load_dataset(..., reward=...)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from rstar_exec.schema_errors import load_section

DEFAULT_REWARD_FILE = Path(__file__).parent / "data" / "reward.yaml"

_W = Field(ge=0.0, le=1e6, allow_inf_nan=False)


class RewardConfig(BaseModel):
    """The reward weights (frozen, strict)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    version: Literal[2] = Field(description="format version of the reward file")
    label: float = _W
    tilt: float = _W
    tilt_scale_deg: float = Field(gt=0.0, le=90.0, allow_inf_nan=False)
    tilt_threshold_deg: float = Field(ge=0.0, le=90.0, allow_inf_nan=False)
    tilt_clip_deg: float = Field(gt=0.0, le=180.0, allow_inf_nan=False)
    switch_per_kj: float = _W
    progress_per_m: float = _W
    roughness_s_per_m: float = _W
    energy_per_kj_per_m: float = _W

    @model_validator(mode="after")
    def _clip_above_threshold(self) -> RewardConfig:
        if self.tilt_clip_deg <= self.tilt_threshold_deg:
            raise ValueError(
                f"tilt_clip_deg ({self.tilt_clip_deg}) must be above tilt_threshold_deg "
                f"({self.tilt_threshold_deg})"
            )
        return self


def load_reward_config(path: Path | str | None = None) -> RewardConfig:
    """Read a reward file (``reward:`` mapping) through the YAML door.

    Raises:
        InputError: located diagnostics for every problem of the file.
    """
    p = Path(path) if path is not None else DEFAULT_REWARD_FILE
    return load_section(p, "reward", RewardConfig, "reward-schema")


@dataclass(frozen=True, slots=True)
class StepFacts:
    """What one unit step did, as the reward needs it."""

    label: int
    pitch_deg: float
    roll_deg: float
    transition_j: float
    progress_m: float
    lateral_speed: float
    vertical_speed: float
    cost_j_per_m: float


XI_MIN_M = 0.01
"""The J/m of a step that hardly moved is taken over 1 cm (R*'s ``xi_min`` role)."""


def step_facts(
    *,
    label: int,
    trace: np.ndarray,
    names: tuple[str, ...] | list[str],
    transition_j: float,
    progress_m: float,
    mobility_j: float,
) -> StepFacts:
    """Return one decision's :class:`StepFacts` from what an episode records of it.

    Args:
        label: −1, 0 or +1.
        trace: (T, channels) the step's 10 Hz trace (the last primitive's); T may be 0.
        names: the trace's channel names (``pitch_rad``, ``roll_rad``,
            ``lateral_speed_mps``, ``vertical_speed_mps`` are read).
        transition_j: energy of the transition path walked before the step.
        progress_m: metres gained along the heading (NaN: no odometry, taken as 0).
        mobility_j: energy of the step's mobility primitive (0 if it did not run).
    """
    tr = np.asarray(trace, np.float64)
    cols = list(names)

    def mean_abs(name: str) -> float:
        if tr.shape[0] == 0:
            return 0.0
        return float(np.abs(tr[:, cols.index(name)]).mean())

    moved = progress_m if math.isfinite(progress_m) else 0.0
    return StepFacts(
        label=label,
        pitch_deg=math.degrees(mean_abs("pitch_rad")),
        roll_deg=math.degrees(mean_abs("roll_rad")),
        transition_j=transition_j,
        progress_m=moved,
        lateral_speed=mean_abs("lateral_speed_mps"),
        vertical_speed=mean_abs("vertical_speed_mps"),
        cost_j_per_m=mobility_j / max(abs(moved), XI_MIN_M),
    )


COMPONENTS = ("label", "tilt", "switch", "progress", "roughness", "energy")
"""The reward's components, in the order :func:`reward_components` returns them."""


def _tilt(theta_deg: float, cfg: RewardConfig) -> float:
    a = abs(theta_deg)
    if a <= cfg.tilt_threshold_deg:
        return 0.0
    return math.expm1(min(a, cfg.tilt_clip_deg) / cfg.tilt_scale_deg)


def reward_components(step: StepFacts, cfg: RewardConfig) -> tuple[float, ...]:
    """Return the six weighted components (see :data:`COMPONENTS`); the reward is their sum."""
    if step.label not in (-1, 0, 1):
        raise ValueError(f"label must be -1, 0 or +1, got {step.label!r}")
    return (
        cfg.label * step.label,
        -cfg.tilt * (_tilt(step.pitch_deg, cfg) + _tilt(step.roll_deg, cfg)),
        -cfg.switch_per_kj * step.transition_j / 1000.0,
        cfg.progress_per_m * step.progress_m,
        -cfg.roughness_s_per_m * math.hypot(step.lateral_speed, step.vertical_speed),
        -cfg.energy_per_kj_per_m * step.cost_j_per_m / 1000.0,
    )


def reward(step: StepFacts, cfg: RewardConfig) -> float:
    """Return the step's reward: the sum of :func:`reward_components`."""
    return math.fsum(reward_components(step, cfg))
