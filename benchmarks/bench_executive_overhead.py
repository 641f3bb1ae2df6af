"""The executive's own overhead per unit step on the surrogate, next to the bare R* update.

Three loops over the same long TRAVERSE in DRIVE on the shipped ``flat`` scenario, all
in this process:

1. ``policy``: ``RStar.update(cost)`` alone (the baseline: the on-board learning).
2. ``bare loop``: Algorithm 1 by hand: surrogate ``execute`` + cost + ``update``.
3. ``executive``: the real :class:`Executive` (fault rules, events, telemetry rows,
   progress check), in memory (``EventLog(None)``) and with real files (flushed rows).

Printed: microseconds per unit step and the ratios; the executive's own overhead is
``(executive - bare loop) / policy``.

4. ``LEARNED decision``: what a ``SELECTOR_SET(LEARNED)`` unit step adds in the executive
   instead of the R* update: ``selection.assess`` (the feature vector of one PyBullet
   observation over ``train-pallet``, the model's Q̄, the QPDF gate) then
   ``selection.learned_mode`` (eq. 2 among the permitted modes), with a model fitted in
   this process on the shipped small dataset; as a ratio to (1).
   The same with seed 001's GP product (graded gate ``Φ(μ/σ)``).
5. ``GUARDED``: the pure GUARDED step alone (``GuardedRStar.update``: R*'s update with
   ``I_t ∩ P``), and the whole GUARDED decision (``assess`` + that step); ratios to (1).
6. With ``--forests F``: the GP product pinning the forests file ``F``, its activation and
   its decisions on the observation as scanned and with the front half of its DEM hidden
   (each a Gibbs reconstruction of the missing cells), first and median of 5, in ms.

When the shipped dataset was collected against an older dictionary (its hash pin), the
model is fitted on it re-stamped with this dictionary's hash, and the script says so: the
timing does not depend on the pin, only the flight check does.

Run: ``python benchmarks/bench_executive_overhead.py [--forests F]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from rstar_exec.dictionary import load_dictionary
from rstar_exec.executive.eventlog import EventLog
from rstar_exec.executive.onboard import Onboard
from rstar_exec.executive.runner import Budgets, Executive, Step
from rstar_exec.executive.telemetry import TelemetryWriter, columns
from rstar_exec.feasibility_graph import load_graph
from rstar_exec.policy import RStar, RStarConfig
from rstar_exec.sim.observation import Observation
from rstar_exec.sim.scenario import load_scenario
from rstar_exec.sim.surrogate import SurrogatePlant

DICT = load_dictionary()
GRAPH = load_graph()
SCENARIO = load_scenario("flat")
CFG = RStarConfig(alpha=0.1, delta=3.0, lam=5.0, rho=0.05)
DISTANCE_M = 90.0  # 900 unit steps of DRIVE (flat scenario is 100 m long)
REPEATS = 5


def _best(fn) -> float:  # noqa: ANN001
    times = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        n = fn()
        times.append((time.perf_counter() - t0) / n)
    return min(times)


def policy_only() -> int:
    agent = RStar(GRAPH.lower_bounds(), "DRIVE", CFG, actions=GRAPH.modes)
    costs = np.random.default_rng(0).normal(12.0, 0.5, 900).tolist()
    for c in costs:
        agent.update(c)
    return len(costs)


def bare_loop() -> int:
    plant = SurrogatePlant(SCENARIO, GRAPH, np.random.default_rng(0), posture="DRIVE_STANCE")
    agent = RStar(GRAPH.lower_bounds(), "DRIVE", CFG, actions=GRAPH.modes)
    d, n = 0.0, 0
    while d < DISTANCE_M:
        out = plant.execute(GRAPH.mobility_primitive(agent.action))
        d += out.distance_m
        agent.update(out.energy_j / max(out.distance_m, 0.005))
        n += 1
    return n


def executive(out_dir: Path | None) -> int:
    plant = SurrogatePlant(SCENARIO, GRAPH, np.random.default_rng(0), posture="DRIVE_STANCE")
    ob = Onboard(
        lower_bounds=dict(GRAPH.lower_bounds()),
        params={"alpha": 0.1, "delta": 3.0, "lam": 5.0, "rho": 0.05},
        mode="DRIVE",
    )
    if out_dir is not None:
        for f in out_dir.iterdir():
            f.unlink()
    events = EventLog(None if out_dir is None else out_dir / "events.jsonl", DICT.events)
    tele = TelemetryWriter(
        None if out_dir is None else out_dir / "telemetry.csv", columns(GRAPH.modes, DICT.telemetry)
    )
    c = DICT.constants
    ex = Executive(
        steps=[Step(0, "TRAVERSE", {"distance_m": DISTANCE_M, "mode": "DRIVE"})],
        dictionary=DICT,
        graph=GRAPH,
        plant=plant,
        onboard=ob,
        events=events,
        telemetry=tele,
        budgets=Budgets(1e9, 1e9, c.no_progress_distance_m, c.no_progress_time_s, c.xi_min_m),
    )
    result = ex.run()
    events.close()
    tele.close()
    assert result.status == "completed"
    return ob.steps


def learned_decisions(learner: str = "pwc", forests: Path | None = None) -> tuple[object, object]:
    """Return (active LEARNED selector, one real PyBullet observation with a DEM).

    ``learner`` "gp": seed 001's GP Q on the same data (a graded gate) instead of seed 000's
    piecewise-constant tables; ``forests``: that GP model pinned to this forests file
    (copied beside the model, as uplinked), so a DEM with missing cells is reconstructed by
    Gibbs sampling at each decision. The activation (load, checks, the forests packed) is
    timed and printed.
    """
    import warnings

    from rstar_exec.executive.selection import activate
    from rstar_exec.learn.dataset import load_dataset
    from rstar_exec.learn.model import fit_model
    from rstar_exec.learn.product import encode_model
    from rstar_exec.learn.reward import load_reward_config
    from rstar_exec.sim.plants import make_plant

    root = Path(__file__).resolve().parents[1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        ts = load_dataset(root / "rstar_exec/learn/data/dataset-small")
        if ts.dictionary_sha256 != DICT.sha256:
            print("note: dataset-small pins another dictionary hash; re-stamped for timing")
            ts = dataclasses.replace(ts, dictionary_sha256=DICT.sha256)
    with tempfile.TemporaryDirectory() as tmp:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            if learner == "gp":
                from rstar_exec.learn.gp_model import fit_gp_model, with_forests

                fitted = fit_gp_model(ts)
                if forests is not None:
                    shutil.copyfile(forests, Path(tmp) / forests.name)
                    fitted = with_forests(fitted, Path(tmp) / forests.name)
                data = encode_model(fitted, load_reward_config())
            else:
                data = encode_model(fit_model(ts), load_reward_config())
        (Path(tmp) / "m.json").write_bytes(data)
        import json

        pin = json.loads(data)["sha256"]
        record = {"selector": "LEARNED", "product": "m.json", "sha256": pin}
        t0 = time.perf_counter()
        active, fault = activate(Path(tmp), record, DICT, GRAPH)
        if forests is not None:
            print(f"activation of the GP product with forests: {time.perf_counter() - t0:.2f} s")
    assert fault is None, fault
    plant = make_plant(
        "pybullet", load_scenario("train-pallet", "pybullet"), GRAPH, 0, posture="DRIVE_STANCE"
    )
    obs = plant.execute(GRAPH.mobility_primitive("DRIVE")).observation
    assert obs is not None and obs.dem is not None
    return active, obs


def gibbs_decisions(forests: Path, obs: Observation) -> None:
    """Time LEARNED decisions of a GP product with forests on ``obs``, its front half hidden.

    Each decision reconstructs the hidden cells (Gibbs, burn-in 20, 50 samples) and gates
    the mixture over the samples; printed against the same product's decision on the DEM
    as scanned (fewer missing cells), in the same run.
    """
    from rstar_exec.executive.selection import assess, learned_mode
    from rstar_exec.sim.dem import occlusion_mask

    active, _ = learned_decisions("gp", forests)
    assert obs.dem is not None
    hidden = occlusion_mask("far", 0.5, np.random.default_rng(0))
    half = dataclasses.replace(obs, dem=np.where(hidden, np.nan, obs.dem))
    for name, o in (("as scanned", obs), ("front 50 % hidden", half)):
        assert o.dem is not None
        times = []
        for _ in range(5):
            t0 = time.perf_counter()
            seen, _ = assess(active, o)
            learned_mode(active, seen, "DRIVE", GRAPH.modes)  # type: ignore[arg-type]
            times.append(time.perf_counter() - t0)
        print(
            f"LEARNED decision, GP product with forests, {name} "
            f"({int(np.isnan(o.dem).sum())} cells missing): first {times[0] * 1e3:.0f} ms, "
            f"median of 5 {sorted(times)[2] * 1e3:.0f} ms"
        )


def main() -> None:
    """Time the loops and print the ratios."""
    from rstar_exec.executive.selection import assess, learned_mode
    from rstar_exec.policy.guarded import GuardedRStar

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--forests",
        type=Path,
        default=None,
        help="also time a GP product pinning this forests file (e.g. the scan corpus's "
        "occlusion.cache_dir()/forests.npz) on the observation with its front half hidden",
    )
    args = ap.parse_args()
    active, obs = learned_decisions()
    active_gp, _ = learned_decisions("gp")
    if args.forests is not None:
        gibbs_decisions(args.forests, obs)
    costs = np.random.default_rng(0).normal(12.0, 0.5, 900).tolist()

    def learned() -> int:
        for _ in range(900):
            seen, _ = assess(active, obs)
            learned_mode(active, seen, "DRIVE", GRAPH.modes)  # type: ignore[arg-type]
        return 900

    def learned_gp() -> int:
        for _ in range(900):
            seen, _ = assess(active_gp, obs)
            learned_mode(active_gp, seen, "DRIVE", GRAPH.modes)  # type: ignore[arg-type]
        return 900

    n = len(GRAPH.modes)
    everything, order = (True,) * n, tuple(range(n))

    def guarded_step() -> int:
        agent = GuardedRStar(RStar(GRAPH.lower_bounds(), "DRIVE", CFG, actions=GRAPH.modes))
        for c in costs:
            agent.update(c, everything, order)
        return len(costs)

    def guarded_decision() -> int:
        agent = GuardedRStar(RStar(GRAPH.lower_bounds(), "DRIVE", CFG, actions=GRAPH.modes))
        for c in costs:
            seen, _ = assess(active, obs)
            if seen is not None and not seen.gate.operator_call:
                agent.update(c, seen.permitted, seen.rank)
        return len(costs)

    p = _best(policy_only)
    ld = _best(learned)
    lg = _best(learned_gp)
    gs = _best(guarded_step)
    gd = _best(guarded_decision)
    b = _best(bare_loop)
    mem = _best(lambda: executive(None))
    with tempfile.TemporaryDirectory() as tmp:
        files = _best(lambda: executive(Path(tmp)))
    print(f"per unit step (best of {REPEATS}, 900 steps):")
    print(f"  R* update alone          {p * 1e6:8.2f} us   1.0x")
    print(f"  bare loop (plant + R*)   {b * 1e6:8.2f} us  {b / p:5.1f}x")
    print(f"  executive, in memory     {mem * 1e6:8.2f} us  {mem / p:5.1f}x")
    print(f"  executive, with files    {files * 1e6:8.2f} us  {files / p:5.1f}x")
    print(
        f"executive's own overhead: {(mem - b) / p:.1f}x the R* update in memory, "
        f"{(files - b) / p:.1f}x with the files written"
    )
    print(f"LEARNED decision (features + gate + choose) {ld * 1e6:8.2f} us  {ld / p:5.1f}x R*")
    print(f"LEARNED decision, GP product (graded gate)  {lg * 1e6:8.2f} us  {lg / p:5.1f}x R*")
    print(f"GUARDED step alone (R* with I ∩ P)         {gs * 1e6:8.2f} us  {gs / p:5.1f}x R*")
    print(f"GUARDED decision (features + gate + step)  {gd * 1e6:8.2f} us  {gd / p:5.1f}x R*")


if __name__ == "__main__":
    main()
