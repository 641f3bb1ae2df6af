"""Who chooses the mode of a TRAVERSE unit step: R* (the default) or a learned model product.

``SELECTOR_SET(selector, product, sha256)`` makes the choice for the rest of the sol. The
product is loaded again on board with the very checks ``rstar validate`` ran
(:func:`rstar_exec.learn.product_check.check_selector_product`); a product that fails them
now (changed, removed, another dictionary) is a ``selector-product`` fault and a safe stop.
The on-board state records the active selector by file name and sha256 (the checkpoint's
``selector``), so a resumed sol loads and checks the same product before its first step.

A ``LEARNED`` step chooses from :func:`rstar_exec.learn.features.features` of the last
observation with a DEM (:attr:`Executive.last_observation`). Posture transitions bring no
DEM, so with nothing sensed yet the first step of a TRAVERSE runs in its reference mode;
from then on a decision with no observation (the surrogate plant never sees) is a
``selector-no-senses`` fault and a safe stop: the executive never guesses blind.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rstar_exec.executive.faults import Fault


@dataclass(frozen=True, slots=True)
class ActiveSelector:
    """The selector in force: its name, its product (file name, sha256) and the loaded model."""

    selector: str
    product: str = ""
    sha256: str = ""
    learned: Any = None  # a LearnedSelector for LEARNED

    def record(self) -> dict[str, str]:
        """Return what the on-board state keeps of it (the model is loaded again)."""
        return {"selector": self.selector, "product": self.product, "sha256": self.sha256}


RSTAR_DEFAULT = ActiveSelector("RSTAR")


def activate(
    folder: Path | None, record: dict[str, str], dictionary: Any, graph: Any
) -> tuple[ActiveSelector, Fault | None]:
    """Load and check the product ``record`` names; the selector, or a fault.

    Args:
        folder: the products folder (None: no folder was given, LEARNED is refused).
        record: ``selector``, ``product``, ``sha256`` (a command's args or the state's).
        dictionary: the dictionary in use.
        graph: the feasibility graph in use.

    Returns:
        ``(selector, None)`` or ``(RSTAR_DEFAULT, fault)``: a refusal changes nothing.
    """
    from rstar_exec.learn.product_check import check_selector_product
    from rstar_exec.learn.selector import LearnedSelector

    name = record["selector"]
    product, sha = record.get("product") or "", record.get("sha256") or ""
    if name != "RSTAR" and folder is None:
        return RSTAR_DEFAULT, Fault(
            "selector-product", f"{name} needs a products folder; none was given", dict(record)
        )
    model, problems = check_selector_product(
        folder or Path("."), name, product, sha, dictionary, graph
    )
    if problems:
        p = problems[0]
        return RSTAR_DEFAULT, Fault(
            "selector-product", f"{name} product refused [{p.rule}]: {p.message}", dict(record)
        )
    learned = LearnedSelector.from_product(model) if model is not None else None
    return ActiveSelector(name, product, sha, learned), None


def learned_mode(
    active: ActiveSelector, observation: Any, mode_now: str | None, modes: tuple[str, ...]
) -> tuple[str | None, Fault | None]:
    """Return the mode the learned selector picks from the last observation, or a fault.

    Seed 000 eq. 2 with the selector's hysteresis (``LearnedSelector.choose``).
    """
    if observation is None:
        return None, Fault(
            "selector-no-senses",
            f"{active.selector} selector has no observation with a DEM to choose from "
            "(a plant that cannot see, or nothing sensed yet)",
            {"product": active.product},
        )
    from rstar_exec.learn.features import features

    now = modes.index(mode_now) if mode_now in modes else None
    try:
        index = active.learned.choose(features(observation), now)
    except ValueError as exc:  # a DEM of another shape, no allowed mode with a learned Q
        return None, Fault(
            "selector-product",
            f"learned selector cannot choose: {exc}",
            {"product": active.product},
        )
    return modes[index], None


def current(ex: Any) -> tuple[ActiveSelector, Fault | None]:
    """Return the executive's selector in force, loading the state's product on a resume.

    The on-board record (``ex.onboard.selector``) is the truth; the loaded model is a cache
    of it. After a resume the record names a product no model of this process has loaded:
    it is loaded and checked now, before the step it would choose.
    """
    record = ex.onboard.selector
    if record is None:
        return RSTAR_DEFAULT, None
    if ex.selector.record() != record:
        ex.selector, fault = activate(ex.products_dir, record, ex.dictionary, ex.graph)
        if fault is not None:
            ex.onboard.selector = None
            return ex.selector, fault
    return ex.selector, None
