"""One on-board decision of the learned selector (features → mode) against a unit step.

Fits a seed 000 model on a synthetic dataset of the issue's size class (50 features,
4 modes, up to 10 selected), writes and reloads it as a product, then times
``LearnedSelector.choose`` on the samples of one primitive (the 10 Hz trace of a DRIVE
unit step, as many samples as that step lasts). In the same run it executes DRIVE unit
steps on the PyBullet plant over flat ground and measures their wall time and the time
spent inside ``stepSimulation``. Prints ratios only (absolute times depend on the
machine); the goal (issue 13) is a decision under 1 ms and under 1 % of a unit step.

    python benchmarks/bench_learn_decision.py [--quick]
"""

from __future__ import annotations

import argparse
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np


def _dataset(n: int, f: int, seed: int = 0):
    from rstar_exec.dictionary import load_dictionary
    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.learn.transitions import TransitionSet

    d, g = load_dictionary(), load_graph()
    rng = np.random.default_rng(seed)
    S = rng.normal(size=(n + 1, f))
    C = rng.integers(0, len(d.modes), n)
    # Twelve features matter, each differently in each mode: selection finds ~10.
    W = rng.normal(size=(len(d.modes), 12))
    R = np.einsum("nk,nk->n", np.tanh(S[:-1, :12]), W[C]) - 0.1 * C
    ep = np.arange(n) // 50
    return (
        TransitionSet.build(
            feature_names=[f"f{k}" for k in range(f)],
            modes=d.modes,
            reward_names=["label"],
            S=S[:-1],
            S_next=S[1:],
            C=C,
            R=R,
            reward_components=R.reshape(-1, 1),
            done=(np.arange(n) % 50) == 49,
            episode=ep,
            scenario=["synthetic"] * n,
            kind=np.where(ep % 3 == 2, "autonomous", "expert"),
            dictionary_sha256=d.sha256,
            graph_sha256=g.sha256,
        ),
        d,
        g,
    )


def _unit_steps(k: int) -> tuple[float, float, float]:
    """Return (wall s, physics s, duration s) per DRIVE unit step over flat ground."""
    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.sim.pybullet.plant import PybulletPlant
    from rstar_exec.sim.scenario import load_scenario

    graph = load_graph()
    prim = graph.mobility_primitive("DRIVE")
    plant = PybulletPlant(load_scenario("flat"), graph, 0, posture=prim.from_posture)
    plant.execute(prim)  # warm-up step, not timed
    plant.world.physics_wall_s = 0.0
    t_sim = plant.time_s
    t0 = time.perf_counter()
    for _ in range(k):
        plant.execute(prim)
    wall = time.perf_counter() - t0
    return wall / k, plant.world.physics_wall_s / k, (plant.time_s - t_sim) / k


def main() -> None:
    """Fit, reload, time the decision and the unit step, print the ratios."""
    from rstar_exec.learn.model import FitConfig, fit_model
    from rstar_exec.learn.product import encode_model, load_model
    from rstar_exec.learn.reward import load_reward_config
    from rstar_exec.learn.selector import LearnedSelector

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer rows, decisions and steps")
    quick = ap.parse_args().quick
    ts, d, g = _dataset(2_000 if quick else 10_000, 50)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        fitted = fit_model(ts, FitConfig(max_features=10))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "model.json"
        path.write_bytes(encode_model(fitted, load_reward_config()))
        product = load_model(path, d, g)
    selector = LearnedSelector.from_product(product, switch_margin=0.05)
    step_wall, step_physics, step_s = _unit_steps(2 if quick else 5)
    samples = max(1, round(step_s * 10.0))  # the step's 10 Hz proprioceptive trace
    X = np.random.default_rng(1).normal(size=(samples, len(selector.feature_names)))
    n = 300 if quick else 3_000
    selector.choose(X, 0)
    t0 = time.perf_counter()
    for i in range(n):
        selector.choose(X, i % 4)
    decision = (time.perf_counter() - t0) / n
    print(
        f"model: {len(selector.feature_names)} features, {len(product.payload.selected)} "
        f"selected, {len(selector.modes)} modes; a DRIVE unit step lasts {step_s:.2f} s "
        f"simulated ({samples} samples averaged per decision)"
    )
    print(f"one decision = {decision * 1e3:.3f} ms")
    print(
        f"decision / unit step physics (stepSimulation) = {decision / step_physics:.5f} "
        f"({100 * decision / step_physics:.3f} %); decision / unit step wall = "
        f"{decision / step_wall:.5f} ({100 * decision / step_wall:.3f} %)"
    )


if __name__ == "__main__":
    main()
