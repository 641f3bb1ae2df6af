"""Errors of rstar-exec, under one root.

The CLI is the only place that turns these into messages and exit codes. A domain
error may also subclass the matching built-in so callers can catch either.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from rstar_exec.diagnostics import Diagnostic


class RstarError(Exception):
    """Root of every error rstar-exec raises on purpose."""


class InputError(RstarError, ValueError):
    """An input file was refused; carries every located diagnostic found."""

    def __init__(self, diagnostics: Sequence[Diagnostic]) -> None:
        self.diagnostics = tuple(diagnostics)
        first = self.diagnostics[0].format() if self.diagnostics else "invalid input"
        more = f" (+{len(self.diagnostics) - 1} more)" if len(self.diagnostics) > 1 else ""
        super().__init__(first + more)


class ConfigError(RstarError, ValueError):
    """A configuration value (policy parameter, bound, option) is out of its domain."""


class CostError(RstarError, ValueError):
    """A measured cost handed to a policy is NaN, infinite or negative."""


class GraphError(RstarError, ValueError):
    """A feasibility-graph query cannot be answered (unknown posture, no path)."""


class StateError(RstarError, ValueError):
    """An on-board state file is corrupt, foreign or of another dictionary."""


class PlantError(RstarError, RuntimeError):
    """A plant could not be created or driven (not a fault of the robot: of the set-up)."""


class RunRefused(RstarError):
    """A run cannot start (state or output folder in use, unusable or foreign); nothing moved."""


class OutputError(RstarError):
    """An output (event log, telemetry, checkpoint, summary) could not be written.

    Raised by a writer the first time it fails; after motion began the executive answers
    it with an ``io-failure`` fault and a safe stop, like any other fault.
    """
