"""The small interface every policy offers, scalar form."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable


@runtime_checkable
class Policy(Protocol):
    """A mode selector fed with the measured cost of each unit step.

    ``state`` is the hook for later state-based selectors (seeds 000/001 read terrain and
    robot state); the policies of seed 002 ignore it.
    """

    @property
    def action(self) -> str:
        """The action to take for the next unit step."""
        ...

    @property
    def actions(self) -> tuple[str, ...]:
        """The ordered action set A."""
        ...

    def update(self, cost: float, state: Sequence[float] | None = None) -> str:
        """Learn from the cost (J/m) of the step just taken; return the next action."""
        ...

    def snapshot(self) -> dict[str, Any]:
        """Return the full state as plain JSON types (``from_snapshot`` restores it)."""
        ...
