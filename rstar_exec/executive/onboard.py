"""The executive's working memory during a sol (the shell's mutable state) and its persistence.

:class:`Onboard` holds what the executive changes as it runs: learned lower bounds,
R* parameters, counters, totals, manual settings, the current mode. It converts to and
from the frozen models of :mod:`rstar_exec.executive.state`, which are what is written.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from rstar_exec.executive import state as st


@dataclass
class ModeAccount:
    """Running distance / energy / steps of one mode."""

    distance_m: float = 0.0
    energy_j: float = 0.0
    steps: int = 0


@dataclass
class Onboard:
    """Mutable on-board memory of one sol."""

    lower_bounds: dict[str, float]
    params: dict[str, float]
    executed: int = 0
    failed: int = 0
    distance_m: float = 0.0
    energy_j: float = 0.0
    time_s: float = 0.0
    steps: int = 0
    by_mode: dict[str, ModeAccount] = field(default_factory=dict)
    switches: list[dict[str, Any]] = field(default_factory=list)
    settings: dict[str, bool | float | str] = field(default_factory=dict)
    mode: str | None = None
    # the SELECTOR_SET in force (selector, product, sha256); None: R*, the default
    selector: dict[str, str] | None = None

    @property
    def mode_switches(self) -> int:
        """Number of R* mode switches so far."""
        return len(self.switches)

    def account(
        self,
        mode: str | None,
        distance_m: float,
        energy_j: float,
        duration_s: float,
        *,
        unit_step: bool,
    ) -> None:
        """Add one primitive's measured figures to the totals (and to its mode's)."""
        self.distance_m += distance_m
        self.energy_j += energy_j
        self.time_s += duration_s
        if unit_step and mode is not None:
            acc = self.by_mode.setdefault(mode, ModeAccount())
            acc.distance_m += distance_m
            acc.energy_j += energy_j
            acc.steps += 1
            self.steps += 1

    def totals_model(self) -> st.Totals:
        """Return the totals as the persisted model."""
        return st.Totals(
            distance_m=self.distance_m,
            energy_j=self.energy_j,
            time_s=self.time_s,
            mode_switches=self.mode_switches,
            steps=self.steps,
            by_mode={
                m: st.ModeTotals(distance_m=a.distance_m, energy_j=a.energy_j, steps=a.steps)
                for m, a in self.by_mode.items()
            },
            switches=tuple(st.SwitchRecord(**s) for s in self.switches),
        )

    def params_model(self) -> st.Params:
        """Return the R* parameters as the persisted model."""
        return st.Params(**self.params)

    @classmethod
    def from_checkpoint(cls, ck: st.Checkpoint, lower_bounds: Mapping[str, float]) -> Onboard:
        """Rebuild the memory a checkpoint recorded."""
        t = ck.totals
        return cls(
            lower_bounds=dict(lower_bounds),
            params=ck.params.model_dump(),
            executed=ck.counters.executed,
            failed=ck.counters.failed,
            distance_m=t.distance_m,
            energy_j=t.energy_j,
            time_s=t.time_s,
            steps=t.steps,
            by_mode={
                m: ModeAccount(a.distance_m, a.energy_j, a.steps) for m, a in t.by_mode.items()
            },
            switches=[s.model_dump() for s in t.switches],
            settings=dict(ck.settings),
            mode=ck.mode,
            selector=None if ck.selector is None else ck.selector.model_dump(),
        )

    def final_state(self, posture: str, position_m: float | None) -> dict[str, Any]:
        """Return the end-of-sol state as plain JSON values (for the summary)."""
        return {
            "posture": posture,
            "position_m": position_m,
            "mode": self.mode,
            "lower_bounds": dict(self.lower_bounds),
            "params": dict(self.params),
            "settings": dict(sorted(self.settings.items())),
            "selector": None if self.selector is None else dict(self.selector),
            "commands_executed": self.executed,
            "commands_failed": self.failed,
        }
