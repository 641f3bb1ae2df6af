"""What of a plant must survive a restart, and its per-command randomness.

A plant may offer ``snapshot() -> dict``, ``restore(dict)`` and ``reseed(rng)``
(:class:`ResumablePlant`; the surrogate does). For a plant that does not, only the
posture is recorded and resume is refused for it: the sol restarts from its first command.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class ResumablePlant(Protocol):
    """A plant that can save and restore its own state and take a fresh generator."""

    def snapshot(self) -> dict[str, Any]:
        """Return the plant's state as JSON values."""
        ...

    def restore(self, snap: dict[str, Any]) -> None:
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


def supports_resume(plant: Any) -> bool:
    """Whether the plant's full state can be saved and restored."""
    return isinstance(plant, ResumablePlant)


def snapshot(plant: Any) -> dict[str, Any]:
    """Return the plant's persistent state as JSON values."""
    if isinstance(plant, ResumablePlant):
        return {"kind": "own", "state": plant.snapshot()}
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
    return False


def reseed(plant: Any, rng: np.random.Generator) -> None:
    """Give the plant a fresh generator (no-op for a plant without randomness hooks)."""
    if isinstance(plant, ResumablePlant):
        plant.reseed(rng)


def position(plant: Any) -> float | None:
    """Return the plant's true position if it reports one."""
    value = getattr(plant, "position_m", None)
    return float(value) if isinstance(value, (int, float)) else None
