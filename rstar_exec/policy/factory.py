"""Name a policy in YAML: a small frozen spec, a closed factory, and snapshot dispatch.

The names are a closed dict literal (never a name looked up with getattr):
``rstar``, ``epsilon-rstar``, ``mab``, ``mab-nonstationary``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from rstar_exec.errors import ConfigError, StateError
from rstar_exec.policy.bandits import EpsilonGreedyBandit, NonStationaryBandit
from rstar_exec.policy.config import RStarConfig, check_lower_bounds
from rstar_exec.policy.protocol import Policy
from rstar_exec.policy.rstar import EpsilonRStar, RStar

PolicyName = Literal["rstar", "epsilon-rstar", "mab", "mab-nonstationary"]

# Which parameters each policy takes (all required once defaults are merged in).
POLICY_PARAMS: dict[str, tuple[str, ...]] = {
    "rstar": ("alpha", "delta", "lam", "rho"),
    "epsilon-rstar": ("alpha", "delta", "lam", "rho", "epsilon"),
    "mab": ("epsilon",),
    "mab-nonstationary": ("epsilon", "alpha"),
}
RANDOMISED = frozenset({"epsilon-rstar", "mab", "mab-nonstationary"})

_Unit = Annotated[float, Field(gt=0.0, le=1.0, allow_inf_nan=False, strict=True)]
_Open = Annotated[float, Field(gt=0.0, lt=1.0, allow_inf_nan=False, strict=True)]
_Pos = Annotated[float, Field(gt=0.0, le=1.0e6, allow_inf_nan=False, strict=True)]
_Prob = Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False, strict=True)]


class PolicySpec(BaseModel):
    """A policy as named in a campaign or sequence: ``{name: rstar, alpha: 0.1, ...}``.

    Parameters left out are taken from the ``defaults`` handed to :func:`make_policy`
    (the dictionary's R* constants); a parameter the policy does not take is refused.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    name: PolicyName
    alpha: _Unit | None = None
    delta: _Pos | None = None
    lam: _Pos | None = None
    rho: _Open | None = None
    epsilon: _Prob | None = None

    def params(self) -> dict[str, float]:
        """Return the parameters that were given, by name."""
        return {k: v for k, v in self.model_dump(exclude={"name"}).items() if v is not None}


def resolve_params(
    name: str, params: Mapping[str, float] | None, defaults: Mapping[str, float] | None
) -> dict[str, float]:
    """Merge ``params`` over ``defaults`` for policy ``name``; refuse unknown and missing.

    Defaults the policy does not take are ignored (a dictionary's R* constants can be
    handed to every policy); an explicit parameter it does not take is an error.
    """
    if name not in POLICY_PARAMS:
        raise ConfigError(f"unknown policy {name!r}; one of {', '.join(POLICY_PARAMS)}")
    wanted = POLICY_PARAMS[name]
    given = dict(params or {})
    extra = sorted(set(given) - set(wanted))
    if extra:
        raise ConfigError(f"policy {name} takes {', '.join(wanted)}; not {', '.join(extra)}")
    merged = {k: v for k, v in (defaults or {}).items() if k in wanted}
    merged.update(given)
    missing = [k for k in wanted if k not in merged]
    if missing:
        raise ConfigError(f"policy {name} needs {', '.join(missing)}")
    return merged


def make_policy(
    spec: PolicySpec | str,
    *,
    lower_bounds: Mapping[str, float] | None = None,
    reference: str | None = None,
    actions: Sequence[str] | None = None,
    params: Mapping[str, float] | None = None,
    defaults: Mapping[str, float] | None = None,
    rng: np.random.Generator | None = None,
) -> Policy:
    """Build a scalar policy by name.

    Args:
        spec: a :class:`PolicySpec` or a policy name.
        lower_bounds: mode -> C̄ (J/m); required by the R* family, and gives the action
            order of the bandits when ``actions`` is not given.
        reference: the commanded mode (R* family only).
        actions: explicit action order.
        params: parameters (with a name ``spec``); merged over those of a spec.
        defaults: fallback parameters, e.g. the dictionary's R* constants.
        rng: seeded generator, required by the randomised policies.

    Raises:
        ConfigError: unknown name, a missing or unknown parameter, a bad value, or a
            missing ``rng`` / ``lower_bounds`` / ``reference``.
    """
    name, merged = _name_and_params(spec, params, defaults)
    if name in RANDOMISED and rng is None:
        raise ConfigError(f"policy {name} needs a seeded numpy.random.Generator (rng)")
    return _BUILDERS[name](merged, lower_bounds, reference, actions, rng)


def _name_and_params(
    spec: PolicySpec | str, params: Mapping[str, float] | None, defaults: Mapping[str, float] | None
) -> tuple[str, dict[str, float]]:
    name: str
    if isinstance(spec, PolicySpec):
        name, given = spec.name, {**spec.params(), **(params or {})}
    elif isinstance(spec, str):
        name, given = spec, dict(params or {})
    else:
        raise ConfigError(f"policy must be a PolicySpec or a name, got {spec!r}")
    return name, resolve_params(name, given, defaults)


def _rstar_inputs(
    name: str, lower_bounds: Mapping[str, float] | None, reference: str | None
) -> tuple[Mapping[str, float], str]:
    if lower_bounds is None or reference is None:
        raise ConfigError(f"policy {name} needs lower_bounds and reference")
    return lower_bounds, reference


def _bandit_actions(
    name: str, lower_bounds: Mapping[str, float] | None, actions: Sequence[str] | None
) -> Sequence[str]:
    if actions is not None:
        return actions
    if lower_bounds is None:
        raise ConfigError(f"policy {name} needs actions (or lower_bounds for their order)")
    return check_lower_bounds(lower_bounds, None)[0]


def _config(p: Mapping[str, float]) -> RStarConfig:
    return RStarConfig(alpha=p["alpha"], delta=p["delta"], lam=p["lam"], rho=p["rho"])


_Builder = Callable[..., Policy]
_BUILDERS: dict[str, _Builder] = {
    "rstar": lambda p, lb, ref, acts, rng: RStar(
        *_rstar_inputs("rstar", lb, ref), _config(p), actions=acts
    ),
    "epsilon-rstar": lambda p, lb, ref, acts, rng: EpsilonRStar(
        *_rstar_inputs("epsilon-rstar", lb, ref), _config(p), p["epsilon"], rng, actions=acts
    ),
    "mab": lambda p, lb, ref, acts, rng: EpsilonGreedyBandit(
        _bandit_actions("mab", lb, acts), p["epsilon"], rng
    ),
    "mab-nonstationary": lambda p, lb, ref, acts, rng: NonStationaryBandit(
        _bandit_actions("mab-nonstationary", lb, acts), p["epsilon"], p["alpha"], rng
    ),
}

_RESTORERS: dict[str, Callable[[Mapping[str, Any]], Policy]] = {
    "rstar": RStar.from_snapshot,
    "epsilon-rstar": EpsilonRStar.from_snapshot,
    "mab": EpsilonGreedyBandit.from_snapshot,
    "mab-nonstationary": NonStationaryBandit.from_snapshot,
}


def policy_from_snapshot(snap: Mapping[str, Any]) -> Policy:
    """Restore any policy from its ``snapshot()`` (dispatch on ``snap["policy"]``).

    Raises:
        StateError: not a snapshot of a known policy, or a malformed one.
    """
    name = snap.get("policy") if isinstance(snap, Mapping) else None
    if not isinstance(name, str) or name not in _RESTORERS:
        raise StateError(f"not a policy snapshot (policy={name!r}); one of {', '.join(_RESTORERS)}")
    return _RESTORERS[name](snap)
