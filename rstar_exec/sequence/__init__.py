"""Per-sol sequences: the format, the static checks, and the :class:`Plan` the executive runs.

Typical use::

    from rstar_exec.dictionary import load_dictionary
    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.sequence import check_file
    result = check_file("sequences/sol-0001-drive.yaml", load_dictionary(), load_graph())
    result.diagnostics, result.plan      # plan is None unless every check passed
"""

from rstar_exec.sequence.check import (
    CheckResult,
    budgets_of,
    check_document,
    check_file,
    load_sequence,
    make_plan,
    validate,
)
from rstar_exec.sequence.flight import EFFECTS, Estimate
from rstar_exec.sequence.model import (
    Budgets,
    DictionaryPin,
    Plan,
    PlanCommand,
    Sequence,
    SequenceCommand,
    SequenceHeader,
)
from rstar_exec.sequence.parse import parse_sequence
from rstar_exec.sequence.rules import RULES

__all__ = [
    "EFFECTS",
    "RULES",
    "Budgets",
    "CheckResult",
    "DictionaryPin",
    "Estimate",
    "Plan",
    "PlanCommand",
    "Sequence",
    "SequenceCommand",
    "SequenceHeader",
    "budgets_of",
    "check_document",
    "check_file",
    "load_sequence",
    "make_plan",
    "parse_sequence",
    "validate",
]
