"""The two in-memory records the learners exchange with collection and evaluation (pure).

- :class:`TransitionSet`: the samples of fitted Q-iteration (seed 000 Alg. 1), one row per
  unit step: state features ``S``, mode ``C``, reward ``R`` (and its components), next
  state ``S_next``, ``done``; with the episode, scenario and kind of every row so that
  validation can hold out whole episodes (seed 000 Alg. 2).
- :class:`EpisodeSteps`: what one episode did step by step, for the tables of seed 000
  (Tables I-II: |pitch|, |roll|, traversal time, |joint torque|, mode changes, energy)
  and its Fig. 5 (pitch and roll against distance with the modes as colour bars).

The dataset files (collection) load into these; the fitting and the reports read only
these, so the file format can change without touching the learners.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

KINDS = ("expert", "perturbed", "autonomous", "rstar", "roaming")
"""Where an episode's choices came from (seed 000 Alg. 1: episodes 1-2 the expert and its
"reasonably negative" perturbations, episode 3 the current Q; R* and roaming runs for the
evaluation and for seed 001's unannotated set)."""


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a)
    a.flags.writeable = False
    return a


@dataclass(frozen=True, slots=True, eq=False)
class TransitionSet:
    """FQI samples (arrays read-only; N rows, F features, K reward components).

    Attributes:
        feature_names: (F,) the feature vector's names, in column order.
        modes: the mode names, in the dictionary's order: ``C`` indexes this.
        reward_names: (K,) the reward components' names (``reward.COMPONENTS``).
        S, S_next: (N, F) features of the state before and after the step.
        C: (N,) int mode of the step, 0..len(modes)-1.
        R: (N,) the weighted reward of the step.
        reward_components: (N, K) each component before weighting.
        done: (N,) the episode ended with this step (no bootstrap from ``S_next``).
        episode: (N,) int episode id (unique across the set).
        scenario: (N,) str scenario name of the row's episode.
        kind: (N,) str one of ``KINDS``.
        dictionary_sha256, graph_sha256: what the data was collected against.
    """

    feature_names: tuple[str, ...]
    modes: tuple[str, ...]
    reward_names: tuple[str, ...]
    S: np.ndarray
    C: np.ndarray
    R: np.ndarray
    reward_components: np.ndarray
    S_next: np.ndarray
    done: np.ndarray
    episode: np.ndarray
    scenario: np.ndarray
    kind: np.ndarray
    dictionary_sha256: str
    graph_sha256: str

    @classmethod
    def build(cls, **fields: object) -> TransitionSet:
        """Return a validated, frozen set (arrays copied).

        Raises:
            ValueError: shapes that disagree, non-finite features or rewards, a mode
                index out of range, an unknown kind.
        """
        names = tuple(str(n) for n in fields.pop("feature_names"))  # type: ignore[attr-defined]
        modes = tuple(str(m) for m in fields.pop("modes"))  # type: ignore[attr-defined]
        rnames = tuple(str(n) for n in fields.pop("reward_names"))  # type: ignore[attr-defined]
        S = np.asarray(fields.pop("S"), np.float64)
        S_next = np.asarray(fields.pop("S_next"), np.float64)
        C = np.asarray(fields.pop("C"), np.int64)
        R = np.asarray(fields.pop("R"), np.float64)
        comp = np.asarray(fields.pop("reward_components"), np.float64)
        done = np.asarray(fields.pop("done"), bool)
        episode = np.asarray(fields.pop("episode"), np.int64)
        scenario = np.asarray(fields.pop("scenario"), str)
        kind = np.asarray(fields.pop("kind"), str)
        dsha, gsha = str(fields.pop("dictionary_sha256")), str(fields.pop("graph_sha256"))
        if fields:
            raise ValueError(f"unknown fields {sorted(fields)}")
        n, f = S.shape if S.ndim == 2 else (-1, -1)
        if f != len(names) or S_next.shape != S.shape:
            raise ValueError(f"S and S_next must be (N, {len(names)}), one column per feature")
        if comp.shape != (n, len(rnames)):
            raise ValueError(f"reward_components must be (N, {len(rnames)})")
        for name, a in (("C", C), ("R", R), ("done", done), ("episode", episode)):
            if a.shape != (n,):
                raise ValueError(f"{name} must have one value per row ({n})")
        for name, a in (("scenario", scenario), ("kind", kind)):
            if a.shape != (n,):
                raise ValueError(f"{name} must have one value per row ({n})")
        if not (np.isfinite(S).all() and np.isfinite(S_next).all()):
            raise ValueError("features must be finite (a missing DEM cell is not a feature)")
        if not (np.isfinite(R).all() and np.isfinite(comp).all()):
            raise ValueError("rewards must be finite")
        if n and (C.min() < 0 or C.max() >= len(modes)):
            raise ValueError(f"mode index out of 0..{len(modes) - 1}")
        bad = sorted(set(kind.tolist()) - set(KINDS))
        if bad:
            raise ValueError(f"unknown episode kind {bad[0]!r} (one of {', '.join(KINDS)})")
        return cls(
            feature_names=names,
            modes=modes,
            reward_names=rnames,
            S=_frozen(S),
            C=_frozen(C),
            R=_frozen(R),
            reward_components=_frozen(comp),
            S_next=_frozen(S_next),
            done=_frozen(done),
            episode=_frozen(episode),
            scenario=_frozen(scenario),
            kind=_frozen(kind),
            dictionary_sha256=dsha,
            graph_sha256=gsha,
        )

    def __len__(self) -> int:
        """Return the number of rows."""
        return int(self.S.shape[0])


@dataclass(frozen=True, slots=True, eq=False)
class EpisodeSteps:
    """One episode, step by step (T unit steps; arrays read-only).

    Each step is one executed primitive (a mobility step, or a transition of a mode
    change); its figures are over that primitive's proprioceptive trace (10 Hz).

    Attributes:
        scenario, seed, kind, selector: what ran (``selector``: e.g. ``AC``, ``MC``, ``RSTAR``).
        x_m: (T,) true body position along the course at the end of the step, m.
        time_s: (T,) plant clock at the end of the step, s.
        duration_s: (T,) the step's duration, s.
        energy_j: (T,) the step's charged energy, J.
        mode: (T,) str mode after the step ('' for none).
        abs_pitch_deg, abs_roll_deg: (T,) mean |pitch|, |roll| over the step's trace, deg.
        abs_torque_nm: (T,) mean over the trace of the mean |limb joint torque|, N m.
        fault: (T,) str fault of the step ('' none).
        completed: the episode reached its goal without a fault.
    """

    scenario: str
    seed: int
    kind: str
    selector: str
    x_m: np.ndarray
    time_s: np.ndarray
    duration_s: np.ndarray
    energy_j: np.ndarray
    mode: np.ndarray
    abs_pitch_deg: np.ndarray
    abs_roll_deg: np.ndarray
    abs_torque_nm: np.ndarray
    fault: np.ndarray
    completed: bool

    @classmethod
    def build(
        cls, scenario: str, seed: int, kind: str, selector: str, completed: bool, **arrays: object
    ) -> EpisodeSteps:
        """Return a validated, frozen record.

        Raises:
            ValueError: arrays of different lengths, a missing or unknown array.
        """
        floats = (
            "x_m",
            "time_s",
            "duration_s",
            "energy_j",
            "abs_pitch_deg",
            "abs_roll_deg",
            "abs_torque_nm",
        )
        want = set(floats) | {"mode", "fault"}
        if set(arrays) != want:
            raise ValueError(f"arrays must be exactly {sorted(want)}")
        out = {k: np.asarray(arrays[k], np.float64) for k in floats}
        out["mode"] = np.asarray(arrays["mode"], str)
        out["fault"] = np.asarray(arrays["fault"], str)
        lengths = {a.shape for a in out.values()}
        if len(lengths) != 1 or len(next(iter(lengths))) != 1:
            raise ValueError("every per-step array must be one-dimensional, of the same length")
        if kind not in KINDS:
            raise ValueError(f"unknown episode kind {kind!r}")
        frozen = {k: _frozen(v) for k, v in out.items()}
        return cls(scenario, int(seed), kind, selector, completed=bool(completed), **frozen)
