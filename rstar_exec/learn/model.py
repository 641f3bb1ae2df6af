"""The fitting pipeline of seed 000 (pure): a :class:`TransitionSet` in, a learned Q out.

1. **Standardise** every feature with the training mean and standard deviation of the
   dataset's rows; a feature whose values are all equal is dropped with a warning.
2. **Perturb**: every row is also added ``copies`` times with Gaussian noise on its
   features, σ = ``perturb_sigma`` of each feature's standard deviation (seed 000 §IV-A,
   "artificially perturbed several times"; 0.05 and 3 copies by default). Both ``s`` and
   ``s'`` are features, so both get noise; the reward, mode and episode are kept.
3. **Select features** by seed 000 Alg. 2 (:func:`select_features`): the residuals start
   at the Monte-Carlo discounted returns of the *expert* episodes (kinds ``expert`` and
   ``perturbed``: the paper's episodes 1-2 both come from the operator, the second with
   its "reasonably negative" deviations), validation on 20 % of those episodes, whole.
   Choice: a model keeps at least the first stage's feature even when it did not lower
   the validation error; a Q blind to everything is R*'s job, not this one's.
4. **Fitted Q-iteration** (seed 000 Alg. 1) on all rows (every kind), the selected
   features only, one :class:`PiecewiseConstantQ` per mode, γ 0.8, at most 30 iterations
   or convergence (the largest change of a training prediction below ``tol`` of the target
   range), and which of the two stopped it is reported. A mode no row took gets no Q
   (−∞, never chosen; warned and listed in the summary): an expert who never needed
   INCHWORM on the training ground gives no evidence about it either way.

What comes out is a :class:`LearnedQ`: a function of the *raw* feature vector (the
dataset's columns, in its order), and a :class:`TrainingSummary` of how it was made.
"""

from __future__ import annotations

import warnings
from collections import Counter
from dataclasses import dataclass

import numpy as np

from rstar_exec.learn.fqi import fitted_q_iteration
from rstar_exec.learn.pwc import PiecewiseConstantQ
from rstar_exec.learn.selection import FeatureSelection, Stage, discounted_returns, select_features
from rstar_exec.learn.transitions import TransitionSet

EXPERT_KINDS = ("expert", "perturbed")
"""The episode kinds whose Monte-Carlo returns seed the feature selection."""


@dataclass(frozen=True, slots=True)
class FitConfig:
    """The tunables of :func:`fit_model` (frozen; defaults are seed 000's or the page's).

    Attributes:
        bins: ``U``, bins per feature of every piecewise-constant function.
        gamma: discount factor γ (seed 000 §IV-A).
        iterations: most FQI iterations (seed 000 §IV-A).
        tol: FQI stops when no training prediction moves by more than ``tol`` × target range.
        perturb_sigma: noise of the perturbed copies, in units of each feature's std.
        perturb_copies: how many perturbed copies of every row.
        max_features: most features the selection may choose.
        validation_fraction: share of the expert episodes held out, whole.
        seed: the random stream of the copies and of the held-out episodes.
    """

    bins: int = 10
    gamma: float = 0.8
    iterations: int = 30
    tol: float = 1e-6
    perturb_sigma: float = 0.05
    perturb_copies: int = 3
    max_features: int = 10
    validation_fraction: float = 0.2
    seed: int = 0

    def check(self) -> None:
        """Refuse values out of their domains.

        Raises:
            ValueError: naming the first bad field.
        """
        if self.bins < 1 or self.iterations < 1 or self.max_features < 1:
            raise ValueError("bins, iterations and max_features must be >= 1")
        if not 0.0 <= self.gamma < 1.0:
            raise ValueError(f"gamma must be in [0, 1), got {self.gamma}")
        if self.perturb_copies < 0 or not self.perturb_sigma >= 0.0 or not self.tol >= 0.0:
            raise ValueError("perturb_copies, perturb_sigma and tol must be >= 0")
        if not 0.0 < self.validation_fraction < 1.0:
            raise ValueError("validation_fraction must be in (0, 1)")


@dataclass(frozen=True, slots=True, eq=False)
class LearnedQ:
    """``Q(c, s)`` of the raw feature vector: standardise, take the selected columns, sum bins.

    Attributes:
        feature_names: the input vector's columns, in order (the dataset's).
        selected: the columns used, in the order feature selection chose them.
        mean, std: the training standardisation of the selected columns.
        regressors: one fitted :class:`PiecewiseConstantQ` per mode, on the standardised
            selected columns, in mode order; None for a mode the data never took (its Q
            is −∞: it is never chosen).
    """

    feature_names: tuple[str, ...]
    selected: tuple[int, ...]
    mean: np.ndarray
    std: np.ndarray
    regressors: tuple[PiecewiseConstantQ | None, ...]

    @property
    def n_modes(self) -> int:
        """The number of modes."""
        return len(self.regressors)

    def standardise(self, X: np.ndarray) -> np.ndarray:
        """Return the standardised selected columns of raw rows ``X`` (N × F)."""
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != len(self.feature_names):
            raise ValueError(
                f"expected rows of {len(self.feature_names)} features, got shape {X.shape}"
            )
        return np.asarray((X[:, list(self.selected)] - self.mean) / self.std)

    def q(self, X: np.ndarray) -> np.ndarray:
        """Return ``Q(c, s)`` for every raw row and every mode, ``(N, n_modes)``."""
        Z = self.standardise(X)
        return np.column_stack(
            [np.full(Z.shape[0], -np.inf) if r is None else r.predict(Z) for r in self.regressors]
        )


@dataclass(frozen=True, slots=True)
class TrainingSummary:
    """How a model was fitted (goes into the product as is).

    Attributes:
        rows: dataset rows; rows_trained: with the perturbed copies.
        episodes_by_kind: number of episodes of each kind.
        dropped_features: names of the zero-variance features dropped.
        unseen_modes: modes no row took: no Q is learned for them, they are never chosen.
        iterations_run, converged, max_change: the FQI run (``converged`` False: it stopped
            on the iteration count).
        selection_rows: rows (with copies) the selection used.
        stages: every selection stage (feature, name, training and validation MSE).
        baseline_validation_mse: the validation error of the empty model.
        selection_stopped: ``validation``, ``max_features`` or ``pool``.
        validation_episodes: the held-out expert episode ids.
    """

    rows: int
    rows_trained: int
    episodes_by_kind: dict[str, int]
    dropped_features: tuple[str, ...]
    unseen_modes: tuple[str, ...]
    iterations_run: int
    converged: bool
    max_change: tuple[float, ...]
    selection_rows: int
    stages: tuple[Stage, ...]
    baseline_validation_mse: float
    selection_stopped: str
    validation_episodes: tuple[int, ...]


@dataclass(frozen=True, slots=True, eq=False)
class FittedModel:
    """A learned Q with what it was learned from and against."""

    q: LearnedQ
    modes: tuple[str, ...]
    config: FitConfig
    summary: TrainingSummary
    dictionary_sha256: str
    graph_sha256: str


def _episodes_by_kind(ts: TransitionSet) -> dict[str, int]:
    pairs = set(zip(ts.episode.tolist(), ts.kind.tolist(), strict=True))
    return dict(sorted(Counter(kind for _, kind in pairs).items()))


def _with_copies(Z: np.ndarray, cfg: FitConfig, rng: np.random.Generator) -> np.ndarray:
    """Return ``Z`` followed by its perturbed copies (standardised units: σ is the share)."""
    copies = [Z + rng.normal(0.0, cfg.perturb_sigma, Z.shape) for _ in range(cfg.perturb_copies)]
    return np.concatenate([Z, *copies])


def _select(
    ts: TransitionSet, Z: np.ndarray, keep: np.ndarray, cfg: FitConfig, rng: np.random.Generator
) -> tuple[FeatureSelection, int]:
    rows = np.flatnonzero(np.isin(ts.kind, EXPERT_KINDS))
    if np.unique(ts.episode[rows]).size < 2:
        raise ValueError(
            "feature selection needs at least 2 expert episodes (kinds expert/perturbed); "
            f"the dataset has {np.unique(ts.episode[rows]).size}"
        )
    # Returns need each episode's rows together and in time order: a stable sort keeps it.
    rows = rows[np.argsort(ts.episode[rows], kind="stable")]
    y = discounted_returns(ts.R[rows], ts.episode[rows], cfg.gamma, ts.done[rows])
    reps = cfg.perturb_copies + 1
    S = _with_copies(Z[rows], cfg, rng)
    sel = select_features(
        S,
        np.tile(ts.C[rows], reps),
        np.tile(y, reps),
        np.tile(ts.episode[rows], reps),
        len(ts.modes),
        bins=cfg.bins,
        max_features=cfg.max_features,
        validation_fraction=cfg.validation_fraction,
        seed=cfg.seed,
        names=[ts.feature_names[k] for k in keep],
    )
    return sel, int(S.shape[0])


def fit_model(ts: TransitionSet, config: FitConfig | None = None) -> FittedModel:
    """Fit seed 000's learned Q on a dataset (see the module docstring for the steps).

    Args:
        ts: the FQI rows (every kind; each episode's rows in time order).
        config: the tunables (default :class:`FitConfig`).

    Returns:
        The model, its modes, config and training summary, and the hashes of the
        dictionary and graph the data was collected against.

    Raises:
        ValueError: an empty dataset, no non-constant feature, fewer than 2 expert
            episodes, a config value out of its domain.
    """
    cfg = config or FitConfig()
    cfg.check()
    if len(ts) == 0:
        raise ValueError("the dataset has no rows")
    spread = np.ptp(ts.S, axis=0)
    keep = np.flatnonzero(spread > 0.0)
    dropped = tuple(ts.feature_names[k] for k in np.flatnonzero(spread <= 0.0))
    if dropped:
        warnings.warn(
            f"{len(dropped)} zero-variance feature(s) dropped: {', '.join(dropped)}", stacklevel=2
        )
    if keep.size == 0:
        raise ValueError("every feature is constant over the dataset: nothing to learn from")
    mean, std = ts.S[:, keep].mean(axis=0), ts.S[:, keep].std(axis=0)
    Z = (ts.S[:, keep] - mean) / std
    Zn = (ts.S_next[:, keep] - mean) / std
    rng = np.random.default_rng(cfg.seed)
    sel, selection_rows = _select(ts, Z, keep, cfg, rng)
    chosen = list(sel.selected) or [sel.stages[0].feature]  # at least one (module docstring)
    reps = cfg.perturb_copies + 1
    # Copies of the chosen columns only: the noise of the others would never be read.
    S = _with_copies(Z[:, chosen], cfg, rng)
    S2 = _with_copies(Zn[:, chosen], cfg, rng)
    # FQI over the modes the data took (a mode never taken has no Q to put in the max).
    seen = np.unique(ts.C)
    unseen = tuple(m for i, m in enumerate(ts.modes) if i not in set(seen.tolist()))
    if unseen:
        warnings.warn(
            f"no rows in mode(s) {', '.join(unseen)}: no Q is learned for them and the "
            "selector never chooses them",
            stacklevel=2,
        )
    compact = np.searchsorted(seen, ts.C)
    with warnings.catch_warnings():
        # A selected feature can be constant within one mode's rows; that mode's regressor
        # then ignores it, which is right, and the dataset-level drop was already reported.
        warnings.simplefilter("ignore", UserWarning)
        fq = fitted_q_iteration(
            S,
            np.tile(compact, reps),
            np.tile(ts.R, reps),
            S2,
            np.tile(ts.done, reps),
            int(seen.size),
            regressor=lambda: PiecewiseConstantQ(bins=cfg.bins),
            gamma=cfg.gamma,
            iterations=cfg.iterations,
            tol=cfg.tol,
        )
    # Standardised column j of Z is input column keep[j]: map the selection back.
    selected = tuple(int(keep[j]) for j in chosen)
    regs: list[PiecewiseConstantQ | None] = [None] * len(ts.modes)
    for j, c in enumerate(seen.tolist()):
        regs[c] = fq.regressors[j]
    q = LearnedQ(ts.feature_names, selected, mean[chosen], std[chosen], tuple(regs))
    summary = TrainingSummary(
        rows=len(ts),
        rows_trained=int(S.shape[0]),
        episodes_by_kind=_episodes_by_kind(ts),
        dropped_features=dropped,
        unseen_modes=unseen,
        iterations_run=fq.iterations_run,
        converged=fq.converged,
        max_change=fq.max_change,
        selection_rows=selection_rows,
        stages=tuple(
            Stage(int(keep[s.feature]), s.name, s.train_mse, s.validation_mse) for s in sel.stages
        ),
        baseline_validation_mse=sel.baseline_validation_mse,
        selection_stopped=sel.stopped,
        validation_episodes=sel.validation_episodes,
    )
    return FittedModel(q, ts.modes, cfg, summary, ts.dictionary_sha256, ts.graph_sha256)
