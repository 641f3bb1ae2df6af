"""Seed 001 Fig. 5: precision of the mode choice against front occlusion of the DEM (pure).

A test state carries the feature vector ``S`` the robot computed (``features.py``), the
scanned DEM (NaN where no ray hit it) and the ground truth ``permitted`` (one flag per
mode, by counterfactual rollouts: ``counterfactual.py``). At occlusion ``p`` the front
``p`` % of the DEM's rows (farthest ahead first, ``dem.occlusion_mask("far", ...)``) are
hidden on top of what was already missing, and each method chooses a mode:

- **QPDF** (seed 001 §III-C): the missing cells are drawn by Gibbs sampling from the
  forests (``reconstruct.gibbs_reconstruct``); the state's terrain features are
  recomputed from every sample's DEM; the Q-function's ``(μ, σ²)`` on every sample make
  the QPDF and the gate (``gate.gate``: ``P(Q > 0) > 0.8``) chooses, or stops.
- **LSq** (the seed's baseline): the missing cells are filled by the least-squares plane
  through the visible ones (what ``features.py`` does), and the mode is ``argmax_c μ_c``.

**Precision** is the fraction of states where the method's choice is right: the chosen
mode is permitted there — or the method stopped (the gate's operator call) where no mode
is permitted. A stop where some mode was permitted is a miss, so stopping everywhere does
not score (the stops are counted apart).

**Forest input.** The forests model ``p(x_i | x_J)`` over the vector :data:`FOREST_COLUMNS`:
the 360 DEM cells (row-major, the columns of ``features.FEATURE_NAMES``' first 360) then
the proprioceptive features; the key of cell ``i``'s forest is ``i``. A forest trained on
the DEM cells alone (360 columns) reads the same vector, never looking past column 359.
The forests of :mod:`rstar_exec.learn.occlusion` (trained on the scan corpus) read another
row — the 360 cells, then the body's pitch and roll in degrees — and
:func:`forests_over_columns` re-points their splits on those two columns at
``pitch_mean_deg`` and ``roll_mean_deg`` (the decision's mean attitude: the nearest the
state vector has to the scan's instantaneous attitude the corpus recorded).

**Coverage.** The ``cov_*`` features say how much of the DEM was seen; a reconstruction
claims a whole DEM, so they carry no terrain. Here they are set to 1 in every vector the
Q-functions see, training and test (so ``fit_model`` drops them as constant).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from rstar_exec.learn import gp_model
from rstar_exec.learn.features import DEM_SLICE, FEATURE_NAMES, features, terrain_stack
from rstar_exec.learn.forest import FeatureConditional
from rstar_exec.learn.gate import QPDF, gate
from rstar_exec.learn.reconstruct import gibbs_reconstruct
from rstar_exec.sim.dem import GRID, occlusion_mask

N_DEM = DEM_SLICE.stop
N_TERRAIN = FEATURE_NAMES.index("pitch_mean_deg")
"""Features before this index are computed from the DEM; the rest from the trace."""
COVERAGE = tuple(i for i, n in enumerate(FEATURE_NAMES) if n.startswith("cov_"))
FOREST_COLUMNS: tuple[str, ...] = (*FEATURE_NAMES[:N_DEM], *FEATURE_NAMES[N_TERRAIN:])
"""The vector the forests read (module docstring)."""

LEVELS = tuple(range(0, 101, 10))
"""The occlusion levels of the figure, % of the DEM's rows hidden from the front."""


def occlude(dem: np.ndarray, percent: float) -> np.ndarray:
    """Return ``dem`` with the front ``percent`` % of its rows also hidden (NaN)."""
    out = np.array(dem, dtype=float, copy=True)
    out[occlusion_mask("far", percent / 100.0, np.random.default_rng(0))] = np.nan
    return out


def terrain_features(dem: np.ndarray) -> np.ndarray:
    """Return the terrain part of the state vector (``features.py``) for a DEM (NaN missing)."""
    from rstar_exec.sim.observation import CHANNELS, Observation

    obs = Observation.build(
        np.zeros(0),
        np.zeros((0, len(CHANNELS))),
        mode=None,
        posture="",
        time_in_mode_s=0.0,
        dem=np.asarray(dem, float).reshape(GRID.shape),
    )
    return features(obs)[:N_TERRAIN]


def neutral_coverage(X: np.ndarray) -> np.ndarray:
    """Return a copy of state vectors ``X`` (rows) with every coverage feature set to 1."""
    out = np.array(X, dtype=float, copy=True)
    out[..., list(COVERAGE)] = 1.0
    return out


def state_with_dem(S: np.ndarray, dem: np.ndarray) -> np.ndarray:
    """Return the state vector ``S`` with its terrain features recomputed from ``dem``."""
    x = np.array(S, dtype=float, copy=True)
    x[:N_TERRAIN] = terrain_features(dem)
    return neutral_coverage(x)


def states_with_dems(S: np.ndarray, dems: np.ndarray) -> np.ndarray:
    """Return one state vector per DEM of ``dems``: ``S`` with the terrain of that DEM.

    :func:`state_with_dem` for each, but a stack of complete DEMs (Gibbs samples) in one
    vectorised pass (``features.terrain_stack``); a stack with a missing cell goes DEM by DEM.
    """
    d = np.asarray(dems, float).reshape(-1, *GRID.shape)
    if not np.isfinite(d).all():
        return np.array([state_with_dem(S, one) for one in d])
    X = np.repeat(np.asarray(S, dtype=float).reshape(1, -1), len(d), axis=0)
    X[:, :N_TERRAIN] = terrain_stack(d)
    return neutral_coverage(X)


def forest_vector(S: np.ndarray, dem: np.ndarray) -> np.ndarray:
    """Return the forests' input vector (:data:`FOREST_COLUMNS`) for a state and a DEM."""
    return np.concatenate([np.asarray(dem, float).ravel(), np.asarray(S, float)[N_TERRAIN:]])


OCCLUSION_BODY_COLUMNS: tuple[str, ...] = ("pitch_mean_deg", "roll_mean_deg")
"""What :mod:`rstar_exec.learn.occlusion`'s columns 360 and 361 (pitch, roll, °) read here."""


def forests_over_columns(
    models: Mapping[int, FeatureConditional],
) -> dict[int, FeatureConditional]:
    """Return :mod:`rstar_exec.learn.occlusion`'s forests reading :data:`FOREST_COLUMNS`.

    Those forests split on a row of the 360 DEM cells (the same order as here) then pitch
    and roll in degrees (``occlusion.state_rows``). The trees are kept; only their split
    columns are renumbered: a cell stays where it is, column 360 becomes
    ``pitch_mean_deg`` and 361 ``roll_mean_deg`` in :data:`FOREST_COLUMNS`. The result is
    the ``{cell: FeatureConditional}`` that :func:`choose_qpdf` takes.

    Raises:
        ValueError: a forest for a column that is not a DEM cell, or a split on a column
            past the occlusion row's 362.
    """
    new_index = np.array(
        [*range(N_DEM), *(FOREST_COLUMNS.index(n) for n in OCCLUSION_BODY_COLUMNS)], np.intp
    )
    out: dict[int, FeatureConditional] = {}
    for cell, m in models.items():
        if not 0 <= m.feature < N_DEM or m.feature != cell:
            raise ValueError(f"forest {cell} models column {m.feature}, not a DEM cell")
        trees = []
        for t in m.trees:
            f = np.asarray(t.feature)
            if f.max(initial=-1) >= new_index.size:
                raise ValueError(f"forest {cell} splits on column {int(f.max())} (> 361)")
            mapped = np.where(f < 0, f, new_index[np.maximum(f, 0)]).astype(f.dtype)
            trees.append(replace(t, feature=mapped))
        out[int(cell)] = FeatureConditional(m.feature, m.edges, tuple(trees))
    return out


class QModel:
    """A Q-function as the methods need it: ``predict(X) -> (μ (N, M), σ² (N, M))``."""

    name: str

    def predict(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover
        """Return the mean and latent variance of every mode's Q on raw state rows."""
        raise NotImplementedError


@dataclass(frozen=True)
class Choice:
    """What one method chose at one state and occlusion (None: stopped, operator call)."""

    mode: int | None
    p_positive: tuple[float, ...] = ()


def choose_lsq(q: QModel, S: np.ndarray, dem: np.ndarray) -> Choice:
    """LSq: the plane-filled DEM's features, then ``argmax_c μ_c`` (ties: lowest index)."""
    mu, _ = q.predict(state_with_dem(S, dem)[None, :])
    return Choice(int(np.argmax(mu[0])))


def qpdf_gibbs(
    predict: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    S: np.ndarray,
    dem: np.ndarray,
    forests: Mapping[int, FeatureConditional],
    rng: np.random.Generator,
    *,
    burn_in: int = 20,
    samples: int = 50,
) -> QPDF:
    """The QPDF of seed 001 §III-C: Gibbs samples of the missing cells, a Gaussian each.

    ``predict(X) -> (μ (N, M), σ² (N, M))`` on raw state rows; every sample's DEM gives its
    terrain features again (:func:`states_with_dems`: the samples in one vectorised pass).
    A DEM with nothing missing is one sample, the state itself.
    """
    X = states_with_dems(S, gibbs_dems(S, dem, forests, rng, burn_in, samples))
    mu, var = predict(X)
    return QPDF(np.asarray(mu, float), np.asarray(var, float))


def gibbs_dems(
    S: np.ndarray,
    dem: np.ndarray,
    forests: Mapping[int, FeatureConditional],
    rng: np.random.Generator,
    burn_in: int = 20,
    samples: int = 50,
) -> np.ndarray:
    """Return the Gibbs samples of ``dem``'s missing cells as DEMs ``(samples, *GRID.shape)``.

    The sampler of :func:`qpdf_gibbs` (its conditional-argmax start, burn-in, samples); a
    DEM with nothing missing is one sample, itself. The reconstruction is their mean.
    """
    v = forest_vector(S, dem)
    if np.isnan(v[:N_DEM]).any():
        draws = gibbs_reconstruct(v, forests, burn_in=burn_in, samples=samples, rng=rng).samples
    else:
        draws = v[None, :]
    return np.asarray(draws[:, :N_DEM], float).reshape(-1, *GRID.shape)


def choose_qpdf(
    q: QModel,
    S: np.ndarray,
    dem: np.ndarray,
    forests: Mapping[int, FeatureConditional],
    rng: np.random.Generator,
    *,
    burn_in: int = 20,
    samples: int = 50,
) -> Choice:
    """QPDF: Gibbs samples of the missing cells, the QPDF over them, then the gate."""
    g = gate(qpdf_gibbs(q.predict, S, dem, forests, rng, burn_in=burn_in, samples=samples))
    return Choice(g.mode, g.p_positive)


def correct(choice: int | None, permitted: Sequence[bool]) -> bool:
    """A choice is right when its mode is permitted, or it stopped where none is."""
    allowed = np.asarray(permitted, bool)
    if choice is None:
        return not bool(allowed.any())
    return bool(allowed[choice])


def precision(choices: Sequence[int | None], permitted: np.ndarray) -> float:
    """The fraction of states whose choice is right (:func:`correct`)."""
    P = np.asarray(permitted, bool)
    if len(choices) != P.shape[0] or P.shape[0] == 0:
        raise ValueError(f"{len(choices)} choices for {P.shape[0]} states")
    return float(np.mean([correct(c, P[i]) for i, c in enumerate(choices)]))


Method = Callable[[np.ndarray, np.ndarray, np.random.Generator], Choice]


def curve(
    method: Method,
    S: np.ndarray,
    dems: np.ndarray,
    permitted: np.ndarray,
    *,
    levels: Sequence[int] = LEVELS,
    seed: int = 0,
) -> dict[str, Any]:
    """Return one method's precision at every occlusion level, with its choices and stops."""
    out: dict[str, Any] = {"levels": list(levels), "precision": [], "stops": [], "choices": []}
    for p in levels:
        rng = np.random.default_rng([seed, int(p)])
        ch = [method(S[i], occlude(dems[i], p), rng).mode for i in range(S.shape[0])]
        out["precision"].append(precision(ch, permitted))
        out["stops"].append(sum(c is None for c in ch))
        out["choices"].append([-1 if c is None else int(c) for c in ch])
    return out


# -- the Q-functions of the figure ----------------------------------------------------------

GP_FEATURES = gp_model.GP_FEATURES
"""The GP's inputs (:data:`rstar_exec.learn.gp_model.GP_FEATURES`)."""


class PwcQ(QModel):
    """Seed 000's piecewise-constant Q (``model.LearnedQ``): zero variance."""

    name = "PWC"

    def __init__(self, learned: Any) -> None:
        self.learned = learned

    def predict(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """μ = the model's Q (−∞ for a mode it never saw), σ² = 0."""
        mu = np.asarray(self.learned.q(np.atleast_2d(X)), float)
        return mu, np.zeros_like(mu)


class GpQ(QModel):
    """Seed 001's GP Q (``gp_model.GpLearnedQ``): one ``GaussianProcessQ`` per mode."""

    name = "GP"

    def __init__(self, learned: gp_model.GpLearnedQ) -> None:
        self.learned = learned

    def predict(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Every mode's latent mean and variance (a mode the data never took: −∞, 0)."""
        return self.learned.q_mean_var(np.atleast_2d(X))


def neutral_transitions(ts: Any) -> Any:
    """Return a ``TransitionSet`` with the coverage features of ``S`` and ``S_next`` set to 1."""
    from dataclasses import replace

    return replace(ts, S=neutral_coverage(ts.S), S_next=neutral_coverage(ts.S_next))


def reconstructed_transitions(
    ts: Any,
    dems_next: np.ndarray,
    forests: Mapping[int, FeatureConditional],
    *,
    burn_in: int = 20,
    samples: int = 50,
    seed: int = 0,
) -> Any:
    """Return ``ts`` with every state's terrain features from the forests' reconstruction.

    Seed 001 trains each Q on data reconstructed by its own method: for QPDF, the missing
    cells of every scanned DEM are the mean of their Gibbs samples (001: "mean of
    generated samples"), and the terrain features are computed from that DEM instead of
    the least-squares fill. ``dems_next[i]`` is the DEM scanned after row ``i``'s step
    (``dataset.raw_dems``), which is ``S_next``'s; row ``i``'s ``S`` is the previous row's
    ``S_next`` in its episode (the collection carries it over), and an episode's first
    state, sensed before any scan, is reconstructed from a DEM with every cell missing.
    Coverage features are set to 1 as everywhere in the figure.
    """
    from dataclasses import replace

    S_next = np.array(ts.S_next, dtype=float, copy=True)
    S = np.array(ts.S, dtype=float, copy=True)
    blank = np.full(GRID.shape, np.nan)

    def rebuilt(x: np.ndarray, dem: np.ndarray, k: int) -> np.ndarray:
        rng = np.random.default_rng([seed, k])
        v = forest_vector(x, dem)
        if np.isnan(v[:N_DEM]).any():
            v = gibbs_reconstruct(
                v, forests, burn_in=burn_in, samples=samples, rng=rng
            ).reconstruction
        return state_with_dem(x, v[:N_DEM].reshape(GRID.shape))

    for i in range(len(S_next)):
        S_next[i] = rebuilt(S_next[i], np.asarray(dems_next[i], float), 2 * i)
    for i in range(len(S)):
        if i > 0 and ts.episode[i] == ts.episode[i - 1]:
            S[i] = S_next[i - 1]
        else:
            S[i] = rebuilt(S[i], blank, 2 * i + 1)
    return replace(ts, S=neutral_coverage(S), S_next=neutral_coverage(S_next))


def fit_gp_q(
    ts: Any,
    *,
    gamma: float = 0.8,
    iterations: int = 30,
    seed: int = 0,
    sigma_n_floor: float = 0.1,
) -> GpQ:
    """Fit the GP Q of seed 001 §III-B (``gp_model.fit_gp_model``: the product's fit)."""
    cfg = gp_model.GpFitConfig(
        gamma=gamma, iterations=iterations, sigma_n_floor=sigma_n_floor, seed=seed
    )
    return GpQ(gp_model.fit_gp_model(ts, cfg).q)
