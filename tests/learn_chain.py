"""A synthetic dataset with a known best policy, for the model, product and selector tests.

Two modes (DRIVE, WALK) over a terrain feature ``t`` drawn afresh every step: on rough
ground (``t > 0``) WALK earns +1 and DRIVE −1, on smooth ground (``t < 0``) DRIVE +1 and
WALK 0. The next state does not depend on the mode, so the best policy is greedy on the
immediate reward: DRIVE where ``t < 0``, WALK where ``t > 0``. Two more features: ``noise``
(independent of everything) and ``flat`` (constant, dropped with a warning). The expert
takes the best mode but deviates with probability 0.3 (the "perturbed" episodes) or 0.0.
"""

from __future__ import annotations

import numpy as np

from rstar_exec.learn.transitions import TransitionSet

MODES = ("DRIVE", "WALK")
FEATURES = ("noise", "t", "flat")
DSHA = "d" * 64
GSHA = "g" * 64


def reward(t: float, c: int) -> float:
    """The step's reward for terrain ``t`` in mode ``c`` (see the module docstring)."""
    if c >= 2:  # the extra modes of a wider mode set are always poor
        return -0.5
    if t > 0:
        return 1.0 if c == 1 else -1.0
    return 1.0 if c == 0 else 0.0


def chain_set(
    episodes: int = 10,
    steps: int = 30,
    seed: int = 1,
    *,
    modes: tuple[str, ...] = MODES,
    pins: tuple[str, str] = (DSHA, GSHA),
    try_others: bool = True,
) -> TransitionSet:
    """Return ``episodes`` expert/perturbed episodes of ``steps`` rows each.

    With more than two ``modes`` the others are tried now and then (unless not
    ``try_others``: then no row takes them) and always earn −0.5.
    """
    rng = np.random.default_rng(seed)
    S, S2, C, R, done, ep, kind = [], [], [], [], [], [], []
    for e in range(episodes):
        slip = 0.3 if e % 2 else 0.1
        t = rng.uniform(-1, 1, steps + 1)
        noise = rng.normal(0, 1, steps + 1)
        for i in range(steps):
            best = int(t[i] > 0)
            c = 1 - best if rng.random() < slip else best
            if try_others and len(modes) > 2 and rng.random() < 0.2:
                c = int(rng.integers(2, len(modes)))
            S.append([noise[i], t[i], 2.0])
            S2.append([noise[i + 1], t[i + 1], 2.0])
            C.append(c)
            R.append(reward(t[i], c))
            done.append(i == steps - 1)
            ep.append(e)
            kind.append("perturbed" if e % 2 else "expert")
    n = len(R)
    return TransitionSet.build(
        feature_names=FEATURES,
        modes=modes,
        reward_names=("label",),
        S=np.array(S),
        S_next=np.array(S2),
        C=C,
        R=R,
        reward_components=np.array(R).reshape(n, 1),
        done=done,
        episode=ep,
        scenario=["chain"] * n,
        kind=kind,
        dictionary_sha256=pins[0],
        graph_sha256=pins[1],
    )
