"""Seed 000's Tables I-II from recorded episodes (pure): per obstacle, per selector.

Each run (one :class:`EpisodeSteps`: a scenario, a selector — ``AC`` the learned one,
``MC`` the expert's manual sequence, ``RSTAR`` energy feedback alone — and a seed) is
measured over its scenario's **obstacle window** ``[x_start, x_end]`` (metres along the
course), defined spatially so that a slow and a fast run are measured over the same
ground:

- the window opens at the first step whose end position ``x_m`` is at or past
  ``x_start`` (step ``i0``) and closes at the first step at or past ``x_end`` (``i1``);
  its steps are ``i0..i1`` (to the last step if the run never reached ``x_end``);
- **traversal time** = the end time of step ``i1`` minus the start time of step ``i0``
  (``time_s[i0] − duration_s[i0]``); undefined when the run never reached ``x_end``;
- **mean |pitch|, |roll|, |joint torque|**: the duration-weighted mean of the steps'
  means (each step's value is the mean over its 10 Hz trace, so this is the time mean);
- **energy**: the sum of the window's steps' energy (the seed's Ah, here J);
- **mode changes**: changes between consecutive modes of the window's steps, counting
  from the mode the robot arrived in (the last mode before ``i0``); steps without a mode
  (``''``) are skipped;
- **faults**: steps with a fault anywhere in the run; **completed**: the run's own flag.

Over the seeds of a (scenario, selector) cell each figure gets its mean, its sample
standard deviation (0 for one run) and the number of runs it is defined for.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from rstar_exec.learn.transitions import EpisodeSteps

SELECTORS = ("AC", "MC", "RSTAR")
"""The selectors of the evaluation, in table order."""

METRICS = (
    ("abs_pitch_deg", "mean |pitch|", "°"),
    ("abs_roll_deg", "mean |roll|", "°"),
    ("traversal_s", "traversal time", "s"),
    ("abs_torque_nm", "mean |joint torque|", "N·m"),
    ("mode_changes", "mode changes", ""),
    ("energy_j", "energy", "J"),
)
"""Seed 000 Tables I-II's columns: key, label, unit."""


@dataclass(frozen=True, slots=True)
class Window:
    """An obstacle's stretch of the course, m."""

    x_start: float
    x_end: float

    def __post_init__(self) -> None:
        """Refuse a window that is empty or not finite."""
        if not (math.isfinite(self.x_start) and math.isfinite(self.x_end)):
            raise ValueError("an obstacle window needs finite x_start and x_end")
        if self.x_end <= self.x_start:
            raise ValueError(f"x_end {self.x_end} must be past x_start {self.x_start}")


@dataclass(frozen=True, slots=True)
class RunMetrics:
    """One run's figures over its obstacle window (NaN where undefined)."""

    scenario: str
    selector: str
    seed: int
    entered: bool
    crossed: bool
    completed: bool
    faults: int
    values: dict[str, float]


@dataclass(frozen=True, slots=True)
class Spread:
    """A figure over the seeds of one cell: mean, sample std, runs it is defined for."""

    mean: float
    std: float
    n: int


@dataclass(frozen=True, slots=True)
class Cell:
    """One (scenario, selector): runs, completions, faults and every figure's spread."""

    scenario: str
    selector: str
    runs: int
    completed: int
    faulted_runs: int
    faults: int
    metrics: dict[str, Spread]


def _weighted(values: np.ndarray, weights: np.ndarray) -> float:
    total = float(weights.sum())
    if total > 0.0:
        return float((values * weights).sum() / total)
    return float(values.mean())


def _mode_changes(modes: Sequence[str]) -> int:
    seq = [m for m in modes if m]
    return sum(1 for a, b in zip(seq, seq[1:], strict=False) if a != b)


def run_metrics(ep: EpisodeSteps, window: Window) -> RunMetrics:
    """Measure one run over its obstacle window (see the module docstring)."""
    nan = {key: math.nan for key, _, _ in METRICS}
    faults = int(np.count_nonzero(ep.fault != ""))
    past_start = np.flatnonzero(ep.x_m >= window.x_start)
    if past_start.size == 0:
        return RunMetrics(
            ep.scenario, ep.selector, ep.seed, False, False, ep.completed, faults, nan
        )
    i0 = int(past_start[0])
    past_end = np.flatnonzero(ep.x_m[i0:] >= window.x_end)
    crossed = past_end.size > 0
    i1 = i0 + int(past_end[0]) if crossed else ep.x_m.size - 1
    steps = slice(i0, i1 + 1)
    w = ep.duration_s[steps]
    before = [m for m in ep.mode[:i0].tolist() if m][-1:]
    values = {
        "abs_pitch_deg": _weighted(ep.abs_pitch_deg[steps], w),
        "abs_roll_deg": _weighted(ep.abs_roll_deg[steps], w),
        "traversal_s": (
            float(ep.time_s[i1] - (ep.time_s[i0] - ep.duration_s[i0])) if crossed else math.nan
        ),
        "abs_torque_nm": _weighted(ep.abs_torque_nm[steps], w),
        "mode_changes": float(_mode_changes(before + ep.mode[steps].tolist())),
        "energy_j": float(ep.energy_j[steps].sum()),
    }
    return RunMetrics(
        ep.scenario, ep.selector, ep.seed, True, crossed, ep.completed, faults, values
    )


def spread(values: Sequence[float]) -> Spread:
    """Return mean, sample standard deviation (0 for one value) and count of the finite values."""
    v = np.asarray([x for x in values if math.isfinite(x)], dtype=float)
    if v.size == 0:
        return Spread(math.nan, math.nan, 0)
    std = float(v.std(ddof=1)) if v.size > 1 else 0.0
    return Spread(float(v.mean()), std, int(v.size))


def summarise(runs: Sequence[RunMetrics]) -> list[Cell]:
    """Group runs by (scenario, selector) and return one cell each.

    Scenarios are sorted; selectors follow :data:`SELECTORS`, others after them by name.
    """
    order = {s: i for i, s in enumerate(SELECTORS)}
    keys = sorted(
        {(r.scenario, r.selector) for r in runs},
        key=lambda k: (k[0], order.get(k[1], len(order)), k[1]),
    )
    cells = []
    for scenario, selector in keys:
        group = [r for r in runs if r.scenario == scenario and r.selector == selector]
        cells.append(
            Cell(
                scenario,
                selector,
                runs=len(group),
                completed=sum(r.completed for r in group),
                faulted_runs=sum(r.faults > 0 for r in group),
                faults=sum(r.faults for r in group),
                metrics={key: spread([r.values[key] for r in group]) for key, _, _ in METRICS},
            )
        )
    return cells


@dataclass(frozen=True, slots=True)
class Evaluation:
    """Every run's figures and the per-cell summary."""

    windows: dict[str, Window]
    runs: tuple[RunMetrics, ...]
    cells: tuple[Cell, ...]


def evaluate(episodes: Sequence[EpisodeSteps], windows: Mapping[str, Window]) -> Evaluation:
    """Measure every episode over its scenario's window and summarise per cell.

    Raises:
        ValueError: an episode whose scenario has no window.
    """
    missing = sorted({e.scenario for e in episodes} - set(windows))
    if missing:
        raise ValueError(f"no obstacle window for scenario(s) {', '.join(missing)}")
    runs = tuple(run_metrics(e, windows[e.scenario]) for e in episodes)
    used = {e.scenario for e in episodes}
    return Evaluation(
        {k: v for k, v in sorted(windows.items()) if k in used}, runs, tuple(summarise(runs))
    )
