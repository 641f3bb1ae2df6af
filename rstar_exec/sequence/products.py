"""``rstar validate``'s check of the model products a sequence's ``SELECTOR_SET`` names.

Each ``SELECTOR_SET`` is checked by :func:`rstar_exec.learn.product_check.
check_selector_product` against the products folder (``--products``, default the
sequence's own folder); every problem is located on the command's argument it is about.
"""

from __future__ import annotations

from pathlib import Path

from rstar_exec.diagnostics import Diagnostic
from rstar_exec.dictionary.model import Dictionary
from rstar_exec.feasibility_graph import FeasibilityGraph
from rstar_exec.sequence.model import Sequence

COMMAND = "SELECTOR_SET"


def products_folder(sequence_path: str | Path, products: str | Path | None) -> Path:
    """Return the products folder: the one given, else the sequence file's folder."""
    return Path(products) if products is not None else Path(sequence_path).parent


def check_products(
    sequence: Sequence, dictionary: Dictionary, graph: FeasibilityGraph, folder: Path
) -> list[Diagnostic]:
    """Return a located diagnostic per problem of each ``SELECTOR_SET``'s product."""
    from rstar_exec.learn.product_check import check_selector_product

    out: list[Diagnostic] = []
    for cmd in sequence.commands:
        if cmd.name != COMMAND:
            continue
        _, problems = check_selector_product(
            folder,
            str(cmd.args["selector"]),
            str(cmd.args.get("product") or ""),
            str(cmd.args.get("model_sha256") or ""),
            dictionary,
            graph,
        )
        out.extend(
            sequence.document.diagnostic(("commands", cmd.index, "args", p.arg), p.rule, p.message)
            for p in problems
        )
    return out
