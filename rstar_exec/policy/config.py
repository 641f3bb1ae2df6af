"""Frozen, validated parameters of the policies and the checks they share.

Everything here runs once, when a policy is built (or restored), never per step: the
on-board ``update`` trusts the values validated here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from rstar_exec.errors import ConfigError


def _number(name: str, value: object) -> float:
    """Return ``value`` as a float, refusing bools, non-numbers and non-finite values."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{name} must be a number, got {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise ConfigError(f"{name} must be finite, got {value!r}")
    return out


def check_unit_interval(name: str, value: object, *, closed_high: bool) -> float:
    """Validate ``value`` in ``(0, 1]`` (``closed_high``) or ``(0, 1)`` and return it."""
    v = _number(name, value)
    ok = 0.0 < v <= 1.0 if closed_high else 0.0 < v < 1.0
    if not ok:
        domain = "(0, 1]" if closed_high else "(0, 1)"
        raise ConfigError(f"{name} must be in {domain}, got {value!r}")
    return v


def check_positive(name: str, value: object) -> float:
    """Validate ``value`` as a finite number > 0 and return it."""
    v = _number(name, value)
    if not v > 0.0:
        raise ConfigError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def check_epsilon(value: object) -> float:
    """Validate an exploration probability ``epsilon`` in ``[0, 1]`` (eq. 5)."""
    v = _number("epsilon", value)
    if not 0.0 <= v <= 1.0:
        raise ConfigError(f"epsilon must be in [0, 1], got {value!r}")
    return v


@dataclass(frozen=True, slots=True)
class RStarConfig:
    """Parameters of R* (seed 002), validated at construction.

    Attributes:
        alpha: step size of the action values (eq. 11), ``0 < alpha <= 1``.
        delta: dead-band of the delta-tolerance function (eq. 10), J/m, ``> 0``.
        lam: latching strength lambda (eq. 15, 17), ``> 0``.
        rho: lower-bound learning rate (eq. 19), ``0 < rho < 1``.
    """

    alpha: float
    delta: float
    lam: float
    rho: float

    def __post_init__(self) -> None:
        # object.__setattr__: the dataclass is frozen; store the checked float values.
        object.__setattr__(
            self, "alpha", check_unit_interval("alpha", self.alpha, closed_high=True)
        )
        object.__setattr__(self, "delta", check_positive("delta", self.delta))
        object.__setattr__(self, "lam", check_positive("lam (lambda)", self.lam))
        object.__setattr__(self, "rho", check_unit_interval("rho", self.rho, closed_high=False))

    def to_dict(self) -> dict[str, float]:
        """Return the parameters as a plain JSON-able dict."""
        return {"alpha": self.alpha, "delta": self.delta, "lam": self.lam, "rho": self.rho}


def check_actions(actions: Sequence[str]) -> tuple[str, ...]:
    """Validate an action list: non-empty, strings, no duplicates."""
    if isinstance(actions, str):
        raise ConfigError(f"actions must be a sequence of mode names, not the string {actions!r}")
    out = tuple(actions)
    if not out:
        raise ConfigError("actions must not be empty")
    for a in out:
        if not isinstance(a, str) or not a:
            raise ConfigError(f"each action must be a non-empty string, got {a!r}")
    dup = sorted({a for a in out if out.count(a) > 1})
    if dup:
        raise ConfigError(f"duplicate actions: {', '.join(dup)}")
    return out


def check_lower_bounds(
    lower_bounds: Mapping[str, object], actions: Sequence[str] | None
) -> tuple[tuple[str, ...], list[float]]:
    """Validate lower bounds (finite, > 0) and return (actions, bounds in action order).

    Args:
        lower_bounds: mode -> best-case cost C̄(a) in J/m.
        actions: the action order; ``None`` takes the mapping's order.

    Raises:
        ConfigError: an empty mapping, a missing or extra mode, or a bad value.
    """
    if not isinstance(lower_bounds, Mapping):
        raise ConfigError(f"lower_bounds must be a mapping mode -> J/m, got {lower_bounds!r}")
    acts = check_actions(tuple(lower_bounds) if actions is None else actions)
    missing = [a for a in acts if a not in lower_bounds]
    extra = [a for a in lower_bounds if a not in acts]
    if missing:
        raise ConfigError(f"lower_bounds has no value for: {', '.join(missing)}")
    if extra:
        raise ConfigError(f"lower_bounds names modes not in actions: {', '.join(map(str, extra))}")
    return acts, [check_positive(f"lower bound of {a}", lower_bounds[a]) for a in acts]


def check_reference(reference: object, actions: Sequence[str]) -> int:
    """Return the index of ``reference`` in ``actions`` or raise ConfigError."""
    if not isinstance(reference, str) or reference not in actions:
        raise ConfigError(f"reference must be one of {', '.join(actions)}; got {reference!r}")
    return list(actions).index(reference)
