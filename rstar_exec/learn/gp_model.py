"""Seed 001's GP Q-function as a fitted model and a product (pure): fit, predict, rebuild.

The fit (seed 001 §III-B): fitted Q-iteration (seed 000 Alg. 1, γ 0.8, at most 30
iterations) with one :class:`~rstar_exec.learn.gp.GaussianProcessQ` per mode on
:data:`GP_FEATURES`, standardised with the dataset's mean and standard deviation (a column
constant in the data is dropped). The hyperparameters are fitted by maximum likelihood on
the first iteration's targets (the rewards), σ_n floored at ``sigma_n_floor`` (on a small
set the likelihood drives σ_n to 1e-4 for some modes and FQI through such an
interpolating GP diverged, Q ~ 10⁴, measured), then held: later iterations only refit
the targets on the same factorisation (``GaussianProcessQ.refit``). Each lengthscale is
kept ≥ ``min_lengthscale`` (0.1 standard deviations) in that search: with the search's
generic bound 1e-4 the small set's INCHWORM GP put one ℓ at the bound — white noise in
that feature, P(Q > 0) ≈ 0.5 wherever it was asked (measured 2026-12-22). A mode no row took
gets no Q (−∞, never chosen), as in :mod:`rstar_exec.learn.model`.

What the product keeps of each mode is what a prediction needs and nothing it can
recompute: σ_f, α, ℓ, σ_n, the training inputs (standardised columns) and the last
iteration's targets; :func:`rebuild_gp_q` factors the kernel matrix again (the same
operations in the same order, so the rebuilt Q predicts what the fitted one did).

On board the GP's variance makes the QPDF gate graded: for one feature vector the QPDF of
mode c is the single Gaussian ``N(μ_c, σ_c²)`` and ``P(Q_c > 0) = Φ(μ_c/σ_c)``.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from rstar_exec.learn.features import FEATURE_NAMES
from rstar_exec.learn.gp import GaussianProcessQ
from rstar_exec.learn.product_schema import GP_LEARNER, GpPayload

GP_FEATURES: tuple[str, ...] = tuple(
    n
    for n in FEATURE_NAMES
    if n.startswith(("haar_", "plane_"))
    or (n.startswith("box_") and not n.endswith("_cov"))
    or n in ("pitch_mean_deg", "roll_mean_deg")
    or n.startswith("mode_")
)
"""The GP's inputs: seed 000's terrain summaries (Haar differences, the plane, Azayev's
boxes) and the body's tilt and mode — a fixed choice (a GP on all 480 features is too slow
to fit here, and the selection of seed 000 keeps one feature on the small dataset)."""


@dataclass(frozen=True, slots=True)
class GpFitConfig:
    """The tunables of :func:`fit_gp_model`.

    Attributes:
        gamma: discount factor γ (seed 000 §IV-A).
        iterations: most FQI iterations.
        sigma_n_floor: the smallest σ_n kept after the likelihood fit (module docstring).
        min_lengthscale: the likelihood search's lower bound on each ℓ (module docstring).
        seed: the random stream of the likelihood's restarts.
    """

    gamma: float = 0.8
    iterations: int = 30
    sigma_n_floor: float = 0.1
    min_lengthscale: float = 0.1
    seed: int = 0


class FlooredGP:
    """A GP whose hyperparameters are fitted by maximum likelihood, then σ_n floored.

    The FQI regressor of :func:`fit_gp_model`: ``fit`` on the first iteration's targets
    (the likelihood fit, one restart), ``refit`` on the later ones (hyperparameters and
    factorisation held).
    """

    def __init__(self, seed: int, sigma_n_floor: float, min_lengthscale: float) -> None:
        self.seed, self.floor, self.min_ell = seed, sigma_n_floor, min_lengthscale

    def fit(self, X: np.ndarray, y: np.ndarray) -> FlooredGP:
        """Fit the hyperparameters on ``(X, y)``, floor σ_n and factor the kernel."""
        d = X.shape[1]
        ml = GaussianProcessQ(
            lengthscales=np.sqrt(d),
            sigma_n=0.3,
            optimize=True,
            restarts=1,
            seed=self.seed,
            min_lengthscale=self.min_ell,
        ).fit(X, y)
        self.gp = GaussianProcessQ(
            sigma_f=ml.sigma_f_,
            alpha=ml.alpha_,
            lengthscales=ml.lengthscales_,
            sigma_n=max(ml.sigma_n_, self.floor),
            optimize=False,
            max_points=ml.max_points,
            seed=self.seed,
        ).fit(X, y)
        return self

    def refit(self, y: np.ndarray) -> FlooredGP:
        """New targets on the same samples (``GaussianProcessQ.refit``)."""
        self.gp.refit(y)
        return self

    def predict(self, X: np.ndarray, return_var: bool = False) -> Any:
        """The latent mean, or ``(mean, var)``."""
        return self.gp.predict(X, return_var=return_var)


@dataclass(frozen=True, slots=True, eq=False)
class GpLearnedQ:
    """``Q(c, s)`` and its variance from the raw feature vector: standardise, one GP a mode.

    Attributes:
        feature_names: the input vector's columns, in order (the dataset's).
        columns: the columns the GPs read, in order.
        mean, std: their training standardisation.
        gps: one fitted :class:`GaussianProcessQ` per mode, None where no row took the
            mode (its Q is −∞ with variance 0: never permitted, never chosen).
    """

    feature_names: tuple[str, ...]
    columns: tuple[int, ...]
    mean: np.ndarray
    std: np.ndarray
    gps: tuple[GaussianProcessQ | None, ...]

    @property
    def n_modes(self) -> int:
        """The number of modes."""
        return len(self.gps)

    def standardise(self, X: np.ndarray) -> np.ndarray:
        """Return the standardised GP columns of raw rows ``X`` (N × F)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if X.ndim != 2 or X.shape[1] != len(self.feature_names):
            raise ValueError(
                f"expected rows of {len(self.feature_names)} features, got shape {X.shape}"
            )
        return np.asarray((X[:, list(self.columns)] - self.mean) / self.std)

    def q_mean_var(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Every mode's latent mean and variance for every raw row, both ``(N, n_modes)``."""
        Z = self.standardise(X)
        mus, vs = [], []
        for gp in self.gps:
            if gp is None:
                mus.append(np.full(Z.shape[0], -np.inf))
                vs.append(np.zeros(Z.shape[0]))
            else:
                m, v = gp.predict(Z, return_var=True)
                mus.append(m)
                vs.append(v)
        return np.column_stack(mus), np.column_stack(vs)

    def q(self, X: np.ndarray) -> np.ndarray:
        """Return the mean ``Q(c, s)`` for every raw row and every mode, ``(N, n_modes)``."""
        return self.q_mean_var(X)[0]


@dataclass(frozen=True, slots=True)
class GpSummary:
    """How a GP model was fitted."""

    rows: int
    episodes_by_kind: dict[str, int]
    unseen_modes: tuple[str, ...]
    dropped_columns: tuple[str, ...]
    iterations_run: int
    converged: bool


@dataclass(frozen=True, slots=True, eq=False)
class GpFittedModel:
    """What :func:`fit_gp_model` returns: the Q, the pins, the tunables and the summary."""

    q: GpLearnedQ
    modes: tuple[str, ...]
    dictionary_sha256: str
    graph_sha256: str
    config: GpFitConfig
    summary: GpSummary
    forests: dict[str, Any] | None = None  # ``product_schema.ForestRef`` as plain data


def with_forests(fitted: GpFittedModel, path: Any) -> GpFittedModel:
    """Return ``fitted`` pinned to the forests file at ``path`` (its name, sha256, cells).

    The file must be a complete ``occlusion.save_forests`` file: a forest for every DEM
    cell, readable as the board will read it.

    Raises:
        ValueError: unreadable, not a forests file, or not every cell covered.
    """
    import hashlib
    from dataclasses import replace
    from pathlib import Path

    from rstar_exec.learn.occlusion import forests_from_bytes
    from rstar_exec.learn.precision import N_DEM, forests_over_columns

    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise ValueError(f"{p}: cannot read the forests file: {exc.strerror or exc}") from None
    models, _ = forests_from_bytes(raw, str(p))
    if sorted(models) != list(range(N_DEM)):
        raise ValueError(f"{p}: forests for {len(models)} cells, the DEM has {N_DEM}")
    forests_over_columns(models)  # raises on a split the board could not map
    ref = {"file": p.name, "sha256": hashlib.sha256(raw).hexdigest(), "cells": len(models)}
    return replace(fitted, forests=ref)


def fit_gp_model(ts: Any, config: GpFitConfig | None = None) -> GpFittedModel:
    """Fit the GP Q of seed 001 §III-B on a :class:`TransitionSet` (module docstring).

    Raises:
        ValueError: no GP column varies in the data, or bad tunables.
    """
    from rstar_exec.learn.fqi import fitted_q_iteration

    cfg = config or GpFitConfig()
    if not (0.0 <= cfg.gamma < 1.0 and cfg.iterations >= 1 and cfg.sigma_n_floor >= 0.0):
        raise ValueError("gamma must be in [0, 1), iterations >= 1, sigma_n_floor >= 0")
    if not 1e-4 <= cfg.min_lengthscale < 1e4:  # (NaN fails it too)
        raise ValueError(f"min_lengthscale must be in [1e-4, 1e4), got {cfg.min_lengthscale}")
    names = list(ts.feature_names)
    missing = [n for n in GP_FEATURES if n not in names]
    if missing:
        raise ValueError(f"the dataset lacks the GP's input features {missing[:3]}")
    wanted = [names.index(n) for n in GP_FEATURES]
    cols = [c for c in wanted if np.ptp(ts.S[:, c]) > 0]
    if not cols:
        raise ValueError("no GP input feature varies in the data")
    mean, std = ts.S[:, cols].mean(axis=0), ts.S[:, cols].std(axis=0)
    Z, Zn = (ts.S[:, cols] - mean) / std, (ts.S_next[:, cols] - mean) / std
    seen = np.unique(ts.C)
    fq = fitted_q_iteration(
        Z,
        np.searchsorted(seen, ts.C),
        ts.R,
        Zn,
        ts.done,
        int(seen.size),
        regressor=lambda: FlooredGP(cfg.seed, cfg.sigma_n_floor, cfg.min_lengthscale),
        gamma=cfg.gamma,
        iterations=cfg.iterations,
        tol=1e-6,
    )
    gps: list[GaussianProcessQ | None] = [None] * len(ts.modes)
    for j, c in enumerate(seen.tolist()):
        gps[c] = fq.regressors[j].gp
    by_kind = Counter(
        k for _, k in {(int(e), str(k)) for e, k in zip(ts.episode, ts.kind, strict=True)}
    )
    q = GpLearnedQ(tuple(names), tuple(cols), mean, std, tuple(gps))
    summary = GpSummary(
        rows=len(ts),
        episodes_by_kind=dict(sorted(by_kind.items())),
        unseen_modes=tuple(m for k, m in enumerate(ts.modes) if gps[k] is None),
        dropped_columns=tuple(names[c] for c in wanted if c not in cols),
        iterations_run=fq.iterations_run,
        converged=fq.converged,
    )
    return GpFittedModel(q, tuple(ts.modes), ts.dictionary_sha256, ts.graph_sha256, cfg, summary)


def _floats(a: Any) -> list[float]:
    return [float(v) for v in np.asarray(a, dtype=float).reshape(-1)]


def gp_payload(fitted: GpFittedModel, reward: Any) -> dict[str, Any]:
    """Return the payload of a GP model as plain JSON data (``product_schema.GpPayload``)."""
    q = fitted.q
    gps = []
    for mode, gp in zip(fitted.modes, q.gps, strict=True):
        if gp is None:
            gps.append(
                {
                    "mode": mode,
                    "fitted": False,
                    "sigma_f": None,
                    "alpha": None,
                    "sigma_n": None,
                    "lengthscales": [],
                    "inputs": [],
                    "targets": [],
                }
            )
            continue
        gps.append(
            {
                "mode": mode,
                "fitted": True,
                "sigma_f": float(gp.sigma_f_),
                "alpha": float(gp.alpha_),
                "sigma_n": float(gp.sigma_n_),
                "lengthscales": _floats(gp.lengthscales_),
                "inputs": [_floats(row) for row in gp.X_train_],
                "targets": _floats(gp.y_train_),
            }
        )
    s = fitted.summary
    return {
        "learner": GP_LEARNER,
        "dictionary_sha256": fitted.dictionary_sha256,
        "graph_sha256": fitted.graph_sha256,
        "modes": list(fitted.modes),
        "features": list(q.feature_names),
        "columns": [q.feature_names[c] for c in q.columns],
        "normalisation": {"mean": _floats(q.mean), "std": _floats(q.std)},
        "gps": gps,
        "forests": fitted.forests,
        "reward": reward.model_dump(mode="json"),
        "fit": asdict(fitted.config),
        "training": {
            "rows": s.rows,
            "episodes_by_kind": dict(s.episodes_by_kind),
            "unseen_modes": list(s.unseen_modes),
            "dropped_columns": list(s.dropped_columns),
            "iterations_run": s.iterations_run,
            "converged": s.converged,
        },
    }


def gp_consistency(p: GpPayload) -> list[tuple[tuple[Any, ...], str]]:
    """Return ``(location in the payload, message)`` for every part that disagrees."""
    out: list[tuple[tuple[Any, ...], str]] = []
    for name, items in (("features", p.features), ("columns", p.columns), ("modes", p.modes)):
        seen: set[str] = set()
        for i, v in enumerate(items):
            if v in seen:
                out.append(((name, i), f"{name} lists {v!r} twice"))
            seen.add(v)
    for i, v in enumerate(p.columns):
        if v not in p.features:
            out.append((("columns", i), f"column {v!r} is not one of the input features"))
    d = len(p.columns)
    if len(p.normalisation.mean) != d or len(p.normalisation.std) != d:
        out.append(
            (("normalisation",), f"normalisation needs one mean and one std per column ({d})")
        )
    if [g.mode for g in p.gps] != p.modes:
        out.append((("gps",), "gps must hold one entry per mode, in the order of 'modes'"))
    for i, g in enumerate(p.gps):
        hyper = (g.sigma_f, g.alpha, g.sigma_n)
        if not g.fitted:
            if any(h is not None for h in hyper) or g.lengthscales or g.inputs or g.targets:
                out.append((("gps", i, "fitted"), f"mode {g.mode} is not fitted but has a GP"))
            continue
        if any(h is None for h in hyper):
            out.append((("gps", i), f"mode {g.mode}: sigma_f, alpha and sigma_n are needed"))
        if len(g.lengthscales) != d:
            out.append(
                (("gps", i, "lengthscales"), f"{len(g.lengthscales)} length scales for {d} columns")
            )
        if not g.inputs or len(g.targets) != len(g.inputs):
            out.append(
                (
                    ("gps", i, "targets"),
                    f"{len(g.targets)} targets for {len(g.inputs)} input rows (>= 1)",
                )
            )
        for j, row in enumerate(g.inputs):
            if len(row) != d:
                out.append(
                    (("gps", i, "inputs", j), f"an input row of {len(row)} values for {d} columns")
                )
                break
    return out


def rebuild_gp_q(p: GpPayload) -> GpLearnedQ:
    """Return the Q of a checked GP payload (the kernel matrices factored again)."""
    gps: list[GaussianProcessQ | None] = []
    for g in p.gps:
        if not g.fitted:
            gps.append(None)
            continue
        X = np.array(g.inputs, dtype=float).reshape(len(g.inputs), len(p.columns))
        gps.append(
            GaussianProcessQ(
                sigma_f=g.sigma_f,  # type: ignore[arg-type]
                alpha=g.alpha,  # type: ignore[arg-type]
                lengthscales=np.array(g.lengthscales, dtype=float),
                sigma_n=g.sigma_n,  # type: ignore[arg-type]
                optimize=False,
                max_points=max(len(g.inputs), 1),
            ).fit(X, np.array(g.targets, dtype=float))
        )
    return GpLearnedQ(
        feature_names=tuple(p.features),
        columns=tuple(p.features.index(v) for v in p.columns),
        mean=np.array(p.normalisation.mean, dtype=float),
        std=np.array(p.normalisation.std, dtype=float),
        gps=tuple(gps),
    )


__all__ = [
    "GP_FEATURES",
    "FlooredGP",
    "GpFitConfig",
    "GpFittedModel",
    "GpLearnedQ",
    "GpSummary",
    "fit_gp_model",
    "gp_consistency",
    "gp_payload",
    "rebuild_gp_q",
    "with_forests",
]
