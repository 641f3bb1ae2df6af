"""Who chooses the mode of a TRAVERSE unit step: R* (the default) or a terrain model product.

``SELECTOR_SET(selector, product, sha256)`` makes the choice for the rest of the sol. The
product is loaded again on board with the very checks ``rstar validate`` ran
(:func:`rstar_exec.learn.product_check.check_selector_product`); a product that fails them
now (changed, removed, another dictionary) is a ``selector-product`` fault and a safe stop.
The on-board state records the active selector by file name and sha256 (the checkpoint's
``selector``), so a resumed sol loads and checks the same product before its first step.

``LEARNED`` and ``GUARDED`` read the model on :func:`rstar_exec.learn.features.features` of
the last observation with a DEM (:attr:`Executive.last_observation`) and pass its ``Q̄``
through the QPDF gate (:func:`assess`, seed 001 §III-C). ``LEARNED`` flies the permitted
mode of highest ``Q̄``; ``GUARDED`` is R* inside the permitted set
(:mod:`rstar_exec.policy.guarded`). No permitted mode: an ``operator-call`` halt
(:func:`operator_call`), answered by ``Executive.halt``, not by a safe stop. Posture
transitions bring no DEM, so with nothing sensed yet the first step of a TRAVERSE runs in
its reference mode; from then on a decision with no observation (the surrogate plant never
sees) is a ``selector-no-senses`` fault and a safe stop: the executive never guesses blind.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rstar_exec.executive.faults import Fault

if TYPE_CHECKING:  # the gate imports scipy: only when a learned selector is set
    from rstar_exec.learn.gate import GateDecision


@dataclass(frozen=True, slots=True)
class ActiveSelector:
    """The selector in force: its name, its product (file name, sha256) and the loaded model."""

    selector: str
    product: str = ""
    sha256: str = ""
    learned: Any = None  # a LearnedSelector for LEARNED and GUARDED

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


@dataclass(frozen=True, slots=True)
class Assessment:
    """What the terrain model says of the next step: ``Q̄`` per mode and the gate's verdict.

    The PWC model of seed 000 gives a point value per mode, no variance: its QPDF is one
    zero-variance component, so ``P(Q > 0)`` is 1 where ``Q̄ > 0`` and 0 elsewhere (a
    deterministic gate; a mode the data never took has ``Q̄ = −∞``, P = 0). The GP model
    of seed 001 gives a mean and a variance per mode: its QPDF is the Gaussian
    ``N(μ_c, σ_c²)`` and the gate is graded, ``P(Q_c > 0) = Φ(μ_c/σ_c)``; a GP model that
    pins forests makes it the mixture over Gibbs samples of the DEM's missing cells.
    """

    q: tuple[float, ...]
    gate: GateDecision

    @property
    def permitted(self) -> tuple[bool, ...]:
        """Per mode, whether the gate permits it (``P(Q > 0) > 0.8``)."""
        return tuple(k in self.gate.permitted for k in range(len(self.q)))

    @property
    def rank(self) -> tuple[int, ...]:
        """Mode indices by the model's mean Q, best first (ties: the dictionary's order)."""
        mean = self.gate.mean
        return tuple(sorted(range(len(mean)), key=lambda k: (-mean[k], k)))

    def by_mode(self, modes: tuple[str, ...]) -> dict[str, dict[str, float | None]]:
        """``{"p_positive": {mode: P}, "mean": {mode: Q̄}}`` (−∞ as None), for the records."""
        return {
            "p_positive": dict(zip(modes, self.gate.p_positive, strict=True)),
            "mean": {
                m: (v if math.isfinite(v) else None)
                for m, v in zip(modes, self.gate.mean, strict=True)
            },
        }


def assess(active: ActiveSelector, observation: Any) -> tuple[Assessment | None, Fault | None]:
    """Evaluate the model and its gate on the last observation (seed 001 §III-C), or a fault.

    Args:
        active: a LEARNED or GUARDED selector.
        observation: the last observation with a DEM, or None (nothing sensed).
    """
    if observation is None:
        return None, Fault(
            "selector-no-senses",
            f"{active.selector} selector has no observation with a DEM to choose from "
            "(a plant that cannot see, or nothing sensed yet)",
            {"product": active.product},
        )
    from rstar_exec.learn.features import features
    from rstar_exec.learn.gate import gate

    try:
        qpdf = active.learned.qpdf(features(observation), observation.dem)
    except ValueError as exc:  # a DEM of another shape
        return None, Fault(
            "selector-product",
            f"learned selector cannot evaluate: {exc}",
            {"product": active.product},
        )
    return Assessment(tuple(map(float, qpdf.mean)), gate(qpdf)), None


def learned_mode(
    active: ActiveSelector, seen: Assessment, mode_now: str | None, modes: tuple[str, ...]
) -> tuple[str | None, Fault | None]:
    """Return the mode LEARNED picks among the gate's permitted modes, or a fault.

    Seed 000 eq. 2 with the selector's hysteresis (``LearnedSelector.pick``), restricted to
    the permitted modes (seed 001: the permitted mode of highest mean). None and no fault:
    nothing is permitted, the operator must be called.
    """
    if seen.gate.operator_call:
        return None, None
    now = modes.index(mode_now) if mode_now in modes else None
    try:
        index = active.learned.pick(np.asarray(seen.q), now, seen.permitted)
    except ValueError as exc:  # no allowed mode with a learned Q
        return None, Fault(
            "selector-product",
            f"learned selector cannot choose: {exc}",
            {"product": active.product},
        )
    return modes[index], None


def operator_call(seen: Assessment, modes: tuple[str, ...], selector: str) -> Fault:
    """The halt the executive answers with the operator call (not a safe stop)."""
    return Fault(
        "operator-call",
        f"{selector}: the terrain model permits no mode (every P(Q > 0) <= 0.8)",
        {"selector": selector, **seen.by_mode(modes)},
    )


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
