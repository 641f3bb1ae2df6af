"""What of a plant must survive a restart, and its per-command randomness.

A plant may offer ``snapshot() -> dict``, ``restore(dict)`` and ``reseed(rng)`` itself
(:class:`ResumablePlant`). The surrogate does not (yet), so :func:`snapshot`,
:func:`restore` and :func:`reseed` carry an adapter for it: its posture, true position,
clock, the times its rope pulls were armed and the fault counts left. For a plant that
offers neither, only the posture is recorded and resume is refused for it.
"""

from __future__ import annotations

import math
from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class ResumablePlant(Protocol):
    """A plant that can save and restore its own state and take a fresh generator."""

    def snapshot(self) -> dict:
        """Return the plant's state as JSON values."""
        ...

    def restore(self, snap: dict) -> None:
        """Return to a state from :meth:`snapshot`."""
        ...

    def reseed(self, rng: np.random.Generator) -> None:
        """Use ``rng`` for the plant's randomness from now on."""
        ...


def command_rng(seed: int, index: int) -> np.random.Generator:
    """Return the generator for command ``index`` of a sol run with ``seed``.

    Derived from (seed, index) only, so a run resumed at command k draws what an
    uninterrupted run drew there.
    """
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(index)]))


def _is_surrogate(plant: Any) -> bool:
    from rstar_exec.sim.surrogate import SurrogatePlant

    return isinstance(plant, SurrogatePlant)


def _nan_to_none(values: list[float]) -> list[float | None]:
    return [None if math.isnan(v) else float(v) for v in values]


def supports_resume(plant: Any) -> bool:
    """Whether the plant's full state can be saved and restored."""
    return isinstance(plant, ResumablePlant) or _is_surrogate(plant)


def snapshot(plant: Any) -> dict[str, Any]:
    """Return the plant's persistent state as JSON values."""
    if isinstance(plant, ResumablePlant):
        return {"kind": "own", "state": plant.snapshot()}
    if _is_surrogate(plant):
        # Adapter over the surrogate's fields (its own snapshot/restore would be better);
        # should those fields change, resume degrades to a restart, never to a crash.
        try:
            return {"kind": "surrogate", "posture": plant.posture,
                    "position_m": float(plant.position_m), "time_s": float(plant.time_s),
                    "armed": _nan_to_none(list(plant._armed)),
                    "fault_left": [int(c) for c in plant._fault_left]}
        except (AttributeError, TypeError, ValueError):
            pass
    return {"kind": "posture", "posture": plant.posture}


def restore(plant: Any, snap: dict[str, Any]) -> bool:
    """Put the plant back in a snapshot's state; False when it cannot be done.

    A snapshot of the wrong shape (a hand-edited state file) is a False, not an error:
    the sol then restarts from its first command.
    """
    try:
        return _restore(plant, snap)
    except (KeyError, TypeError, ValueError, AttributeError):
        return False


def _restore(plant: Any, snap: dict[str, Any]) -> bool:
    kind = snap.get("kind")
    if kind == "own" and isinstance(plant, ResumablePlant):
        plant.restore(snap["state"])
        return True
    if kind == "surrogate" and _is_surrogate(plant):
        if (len(snap["armed"]) != len(plant._armed)
                or len(snap["fault_left"]) != len(plant._fault_left)):
            return False
        plant.posture = str(snap["posture"])
        plant.position_m = float(snap["position_m"])
        plant.time_s = float(snap["time_s"])
        plant._armed = [math.nan if v is None else float(v) for v in snap["armed"]]
        plant._fault_left = [int(c) for c in snap["fault_left"]]
        return True
    return False


def reseed(plant: Any, rng: np.random.Generator) -> None:
    """Give the plant a fresh generator (no-op for a plant without randomness hooks)."""
    if isinstance(plant, ResumablePlant):
        plant.reseed(rng)
    elif _is_surrogate(plant):
        plant._rng = rng


def position(plant: Any) -> float | None:
    """Return the plant's true position if it reports one."""
    value = getattr(plant, "position_m", None)
    return float(value) if isinstance(value, (int, float)) else None
