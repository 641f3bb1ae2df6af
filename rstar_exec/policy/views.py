"""Read-only, live mapping views over a policy's per-action lists."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import TypeVar

V = TypeVar("V", int, float)


class ActionView(Mapping[str, V]):
    """A read-only mapping action -> value over a list the policy keeps updating.

    Cheap to create and never copied: reading it after an update shows the new values.
    """

    __slots__ = ("_index", "_values")
    _values: list[V]

    def __init__(self, index: Mapping[str, int], values: list[V]) -> None:
        self._index = index
        self._values = values

    def __getitem__(self, key: str) -> V:
        return self._values[self._index[key]]

    def __iter__(self) -> Iterator[str]:
        return iter(self._index)

    def __len__(self) -> int:
        return len(self._index)

    def __repr__(self) -> str:
        return f"ActionView({dict(self)!r})"
