"""Noise injected into the COST FEEDBACK a policy sees (seed 002, section 5, Fig. 8).

The energy a plant spends is what it says; only the measured cost ``C`` handed to
``update`` is perturbed. A noise level is an ordered list of components, each with the
one ``magnitude`` a campaign sweeps:

============== =========================================================================
kind           ``magnitude`` means
============== =========================================================================
additive       sigma of ``C + m z`` (J/m)
multiplicative sigma of ``C (1 + m z)`` (relative)
outliers       scale of a standard-Cauchy spike ``C + m t`` (J/m), on a step with
               probability ``rate``: heavy tails, both signs
dropout        probability that the step gives no measurement at all: the policy is
               not updated and keeps its action
drift          slow bias ``C + m d`` growing with the distance ``d`` travelled (J/m per m;
               negative: the sensor drifts low)
============== =========================================================================

After every component the cost is clipped at 0 (a cost is never negative). Random draws:
five uniforms per step per run, from the run's own generator, turned into two normals
(Box-Muller), a Cauchy variate and two trigger uniforms a block at a time, so a scalar
loop and a batched one (same generators) see the same numbers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from rstar_exec.sim.draws import BlockDraws, Cursor

NOISE_KINDS: tuple[str, ...] = ("additive", "multiplicative", "outliers", "dropout", "drift")
_PER_STEP = 5  # u0, u1 -> two normals; u2 outlier trigger; u3 -> Cauchy; u4 dropout trigger


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class Additive(_Strict):
    """``C + m z``, z standard normal."""

    kind: Literal["additive"]
    magnitude: Annotated[float, Field(ge=0.0, le=1e4, allow_inf_nan=False)]


class Multiplicative(_Strict):
    """``C (1 + m z)``, z standard normal."""

    kind: Literal["multiplicative"]
    magnitude: Annotated[float, Field(ge=0.0, le=10.0, allow_inf_nan=False)]


class Outliers(_Strict):
    """With probability ``rate``, ``C + m t``, t standard Cauchy."""

    kind: Literal["outliers"]
    magnitude: Annotated[float, Field(ge=0.0, le=1e4, allow_inf_nan=False)]
    rate: Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False)] = 0.05


class Dropout(_Strict):
    """With probability ``m``, no measurement this step."""

    kind: Literal["dropout"]
    magnitude: Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False)]


class Drift(_Strict):
    """``C + m d``: a bias growing with the distance travelled."""

    kind: Literal["drift"]
    magnitude: Annotated[float, Field(ge=-1e3, le=1e3, allow_inf_nan=False)]


NoiseComponent = Annotated[
    Additive | Multiplicative | Outliers | Dropout | Drift, Field(discriminator="kind")
]


class NoiseLevel(_Strict):
    """A named noise level: the components applied in order (empty: no noise)."""

    name: Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9][\w.+-]*$")]
    components: tuple[NoiseComponent, ...] = Field(default=(), max_length=16, strict=False)

    @property
    def is_noiseless(self) -> bool:
        """Tell whether this level leaves the cost untouched."""
        return all(c.magnitude == 0.0 for c in self.components)


NOISELESS = NoiseLevel(name="none")


def transform_block(u: np.ndarray) -> np.ndarray:
    """Turn uniforms ``(..., 5)`` into ``(z_add, z_mult, u_outlier, cauchy, u_dropout)``."""
    radius = np.sqrt(-2.0 * np.log1p(-u[..., 0]))  # 1 - u0 in (0, 1]: log is finite
    angle = 2.0 * np.pi * u[..., 1]
    out = np.empty_like(u)
    out[..., 0] = radius * np.cos(angle)
    out[..., 1] = radius * np.sin(angle)
    out[..., 2] = u[..., 2]
    out[..., 3] = np.tan(np.pi * (u[..., 3] - 0.5))
    out[..., 4] = u[..., 4]
    return out


def uniform_rows(rng: np.random.Generator, block: int) -> np.ndarray:
    """Return ``block`` transformed noise rows drawn from one generator."""
    return transform_block(rng.random((block, _PER_STEP)))


class NoiseStream:
    """Per-run noise draws, a block at a time; rows of runs that did not step draw none.

    Args:
        rngs: one seeded generator per run, or a shared :class:`BlockDraws` of
            :func:`uniform_rows`.
        block: steps drawn per run at a time (with generators).
    """

    def __init__(self, rngs: Sequence[np.random.Generator] | BlockDraws, block: int = 64) -> None:
        source = (
            rngs
            if isinstance(rngs, BlockDraws)
            else BlockDraws(rngs, _PER_STEP, uniform_rows, block)
        )
        self.n = source.n
        self._cursor = Cursor(source)

    def draw(self, active: np.ndarray) -> np.ndarray:
        """Return the next ``(n, 5)`` transformed draws; inactive rows get stale values."""
        return self._cursor.next(active)


def perturb(
    level: NoiseLevel, cost: np.ndarray, draws: np.ndarray, distance_m: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Apply a noise level to measured costs.

    Args:
        level: the components, applied in order.
        cost: the measured costs ``(n,)`` (J/m); NaN: the plant gave no measurement.
        draws: ``(n, 5)`` rows from :class:`NoiseStream`.
        distance_m: distance travelled so far ``(n,)`` (for drift).

    Returns:
        ``(noisy, valid)``: the costs fed back (>= 0, finite where valid) and the mask of
        steps that have a measurement (False: dropout, or no measurement from the plant).
    """
    c = np.asarray(cost, dtype=np.float64)
    valid = np.isfinite(c)
    for comp in level.components:
        m = comp.magnitude
        if comp.kind == "additive":
            c = c + m * draws[:, 0]
        elif comp.kind == "multiplicative":
            c = c * (1.0 + m * draws[:, 1])
        elif comp.kind == "outliers":
            c = np.where(draws[:, 2] < comp.rate, c + m * draws[:, 3], c)
        elif comp.kind == "dropout":
            valid = valid & (draws[:, 4] >= m)
        else:  # drift
            c = c + m * distance_m
        c = np.maximum(c, 0.0)
    valid = valid & np.isfinite(c)
    return np.where(valid, c, 0.0), valid


class ScalarNoiseStream:
    """The draws of one run as plain floats, the same numbers :class:`NoiseStream` gives."""

    def __init__(self, rng: np.random.Generator, block: int = 64) -> None:
        self._rng = rng
        self._block = block
        self._rows: list[list[float]] = []
        self._next = 0

    def draw(self) -> list[float]:
        """Return the next step's ``[z_add, z_mult, u_outlier, cauchy, u_dropout]``."""
        if self._next == len(self._rows):
            self._rows = transform_block(self._rng.random((self._block, _PER_STEP))).tolist()
            self._next = 0
        row = self._rows[self._next]
        self._next += 1
        return row


def perturb_scalar(
    level: NoiseLevel, cost: float, draws: Sequence[float], distance_m: float
) -> float | None:
    """Apply a noise level to one measured cost, as :func:`perturb` does; None: no measurement."""
    if not math.isfinite(cost):
        return None
    c = cost
    valid = True
    for comp in level.components:
        m = comp.magnitude
        if comp.kind == "additive":
            c = c + m * draws[0]
        elif comp.kind == "multiplicative":
            c = c * (1.0 + m * draws[1])
        elif comp.kind == "outliers":
            if draws[2] < comp.rate:
                c = c + m * draws[3]
        elif comp.kind == "dropout":
            valid = valid and draws[4] >= m
        else:  # drift
            c = c + m * distance_m
        c = c if c > 0.0 else 0.0
    return c if valid and math.isfinite(c) else None
