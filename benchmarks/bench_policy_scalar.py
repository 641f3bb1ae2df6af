"""µs per scalar ``RStar.update`` (4 and 100 modes) against a plain-dict implementation.

The baseline is the same equations (docs/algorithms.md steps 1-5) written the obvious way with
dicts and ``min(key=...)``, run in the same process on the same cost stream; the ratio
``RStar / plain`` is the figure (aim <= 1). Run: ``python benchmarks/bench_policy_scalar.py``.
"""

from __future__ import annotations

import random
import time

from rstar_exec.policy import RStar, RStarConfig

CFG = RStarConfig(alpha=0.1, delta=3.0, lam=5.0, rho=0.05)


def plain_agent(bounds: dict[str, float], reference: str) -> dict:
    """The state of a plain-dict R*: eq. 15 initialisation."""
    q = {m: (-CFG.lam if m == reference else 0.0) for m in bounds}
    return {
        "q": q,
        "lb": dict(bounds),
        "a": reference,
        "ref": reference,
        "order": {m: k for k, m in enumerate(bounds)},
    }


def plain_update(st: dict, cost: float) -> str:
    """docs/algorithms.md steps 1-5 with dicts (eq. 17, 19, 11, 18, 16 and the tie-breaks)."""
    q, lb, a, ref = st["q"], st["lb"], st["a"], st["ref"]
    alpha, delta, lam, rho = CFG.alpha, CFG.delta, CFG.lam, CFG.rho
    dev = cost - lb[a]
    c = {m: (-lam if m == ref else 0.0) for m in q}
    c[a] = dev if abs(dev) > delta else 0.0
    lb[a] = lb[a] - rho * max(lb[a] - cost, 0.0)
    for m in q:
        q[m] = q[m] + alpha * (c[m] - q[m])
    active = [m for m in q if lb[m] <= cost or m == ref]
    order = st["order"]
    st["a"] = min(active, key=lambda m: (q[m], lb[m], m != a, order[m]))
    return st["a"]


def bounds_for(n_modes: int) -> dict[str, float]:
    base = {"DRIVE": 12.0, "INCHWORM": 45.0, "SCULL": 70.0, "WALK": 140.0}
    if n_modes == 4:
        return base
    return {f"M{k:03d}": 10.0 + 2.0 * k for k in range(n_modes)}


def costs_for(bounds: dict[str, float], steps: int, seed: int) -> list[float]:
    """Mostly near-nominal costs with slips: exercises latching, release and return."""
    rnd = random.Random(seed)
    lbs = list(bounds.values())
    out = []
    for _ in range(steps):
        base = lbs[0] if rnd.random() < 0.7 else rnd.choice(lbs)
        slip = rnd.random() < 0.1
        out.append(max(0.0, base * (3.0 if slip else 1.0) + rnd.gauss(0.0, 2.0)))
    return out


def per_call_us(fn, costs: list[float], repeats: int = 5) -> float:  # noqa: ANN001
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        for c in costs:
            fn(c)
        best = min(best, time.perf_counter() - t0)
    return best / len(costs) * 1e6


def main() -> None:
    print(
        f"{'modes':>5} {'RStar.update µs':>16} {'RStar.step µs':>14} {'plain-dict µs':>14} "
        f"{'ratio':>6}"
    )
    for n_modes, steps in ((4, 100_000), (100, 10_000)):
        bounds = bounds_for(n_modes)
        ref = next(iter(bounds))
        costs = costs_for(bounds, steps, seed=n_modes)
        agent = RStar(bounds, ref, CFG)
        ours = per_call_us(agent.update, costs)
        stepper = RStar(bounds, ref, CFG)
        with_info = per_call_us(stepper.step, costs)
        plain = plain_agent(bounds, ref)
        base = per_call_us(lambda c, st=plain: plain_update(st, c), costs)
        # Same equations, same stream: the two must have chosen the same actions.
        a, p = RStar(bounds, ref, CFG), plain_agent(bounds, ref)
        assert all(a.update(c) == plain_update(p, c) for c in costs[:2000])
        print(f"{n_modes:>5} {ours:>16.2f} {with_info:>14.2f} {base:>14.2f} {ours / base:>6.2f}")


if __name__ == "__main__":
    main()
