"""The selectors an episode can fly (``episode.Selector``).

- :class:`ExpertSelector` (``MC``): the expert's plan at the body's position.
- :class:`PerturbedExpert`: seed 000 Alg. 1's "reasonably negative" samples: with a small
  probability the expert's choice is replaced by another mode the plan permits there
  (permitted but worse: the plan takes the cheapest permitted one), never by one it marks
  dangerous; where only the expert's mode is permitted it stays.
- :class:`GreedyQ` (``AC``): ``argmax_c Q(c, s)`` (eq. 2) of any fitted Q with
  ``.q(S) -> (N, n_modes)`` (``FittedQ``, a loaded model): the autonomous episodes.
- :class:`RStarSelector` (``RSTAR``): seed 002's R*, blind to terrain, fed with the J/m of
  each mobility step (``rstar_exec/policy``), with the dictionary's constants.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from rstar_exec.policy.factory import make_policy

if TYPE_CHECKING:
    from rstar_exec.dictionary.model import Dictionary
    from rstar_exec.feasibility_graph import FeasibilityGraph
    from rstar_exec.learn.episode import Decision
    from rstar_exec.learn.expert import ExpertPlan


class ExpertSelector:
    """The expert's manual control: the plan's mode where the body is."""

    name = "MC"

    def __init__(self, plan: ExpertPlan) -> None:
        self.plan = plan

    def choose(self, decision: Decision) -> int:
        """Return the plan's mode at the body's position."""
        return self.plan.modes.index(self.plan.mode_at(decision.position_m))


class PerturbedExpert:
    """The expert, perturbed toward permitted-but-worse modes with probability ``p``.

    The perturbation holds for ``hold`` decisions once drawn, so that the worse mode is
    flown long enough to show its cost (one step in a mode is mostly transition). Which
    other mode: the seed does not say; here they take turns (the ``k``-th perturbation
    takes ``others[(offset + k) % len(others)]``), so a few episodes with different
    ``offset`` cover every permitted mode; when is random (probability ``p``).
    """

    name = "MC-perturbed"

    def __init__(
        self, plan: ExpertPlan, p: float, rng: np.random.Generator, hold: int = 3, offset: int = 0
    ) -> None:
        if not 0.0 <= p <= 1.0:
            raise ValueError(f"p must be in [0, 1], got {p!r}")
        self.plan, self.p, self.rng, self.hold = plan, float(p), rng, int(hold)
        self._left, self._mode, self._turn = 0, "", int(offset)

    def choose(self, decision: Decision) -> int:
        """Return the expert's mode, or with probability ``p`` a permitted other one."""
        piece = self.plan.piece_at(decision.position_m)
        mode = piece.mode
        if self._left > 0 and self._mode in piece.permitted:
            self._left -= 1
            mode = self._mode
        elif self.rng.random() < self.p:
            others = [m for m in piece.permitted if m != piece.mode]
            if others:
                mode = others[self._turn % len(others)]
                self._turn += 1
                self._mode, self._left = mode, self.hold - 1
        return self.plan.modes.index(mode)


class GreedyQ:
    """``argmax_c Q(c, s)`` of a fitted Q (seed 000 eq. 2; ties to the lowest index)."""

    name = "AC"

    def __init__(self, q: Any) -> None:
        self.q = q

    def choose(self, decision: Decision) -> int:
        """Return the mode of highest Q at the decision's state."""
        values = np.asarray(self.q.q(np.asarray(decision.features, float)[None, :]))[0]
        return int(np.argmax(values))


class RStarSelector:
    """Seed 002's R* (energy feedback only), started in ``reference``."""

    name = "RSTAR"

    def __init__(
        self, graph: FeasibilityGraph, dictionary: Dictionary, reference: str = "DRIVE"
    ) -> None:
        k = dictionary.constants
        self.modes = tuple(graph.modes)
        self.policy = make_policy(
            "rstar",
            lower_bounds=graph.lower_bounds(),
            reference=reference,
            actions=self.modes,
            params={"alpha": k.alpha, "delta": k.delta, "lam": k.lam, "rho": k.rho},
        )

    def choose(self, decision: Decision) -> int:
        """Feed the last step's J/m (none before the first step) and return R*'s mode."""
        if decision.last_cost_j_per_m is None:
            return self.modes.index(self.policy.action)
        return self.modes.index(self.policy.update(decision.last_cost_j_per_m))


class LearnedAdapter:
    """A model product's ``LearnedSelector`` (eq. 2 with its hysteresis) as ``AC``."""

    name = "AC"

    def __init__(self, learned: Any) -> None:
        self.learned = learned

    def choose(self, decision: Decision) -> int:
        """Return the learned selector's mode for the decision's state."""
        return int(self.learned.choose(decision.features, decision.mode))
