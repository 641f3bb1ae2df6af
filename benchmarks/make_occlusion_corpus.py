"""Seed 001 Table I's DEM corpus: scans from placed poses along training, roaming and test courses.

The robot is placed (not driven) every 0.1 m (a DRIVE unit step) along each course, in
the DRIVE stance, and scans with its real torso scanner on PyBullet; each pose's DEM bins
the last four scans, as after a unit step (``rstar_exec/sim/pybullet/pose_scan.py``).
Each pose also gets the height map's truth in the same grid.

- **train** (written to the cache, not committed): the three training obstacles
  (train-pallet, train-pallet-stairs, train-shoal), ``--train-passes`` passes each, plus
  ``--roam`` generated terrains (``rstar_exec/sim/roam.py``), ``--roam-passes`` passes
  each. A pass starts at a random lateral offset (±0.4 m) and heading (±5°) and wanders
  (heading random walk, 1° a step, within ±8°).
- **test** (small, shipped: ``benchmarks/data/occlusion/test-dems.npz``): the five
  ``test-*`` obstacles, one straight pass on the centre line and one wandering pass each
  (seeded apart from training), keeping the poses whose DEM sees the obstacle (a true
  cell more than 2 cm off the wheel-contact plane).

Arrays are float16 (heights in metres; 0.1 mm steps at 0.2 m), NaN where no ray hit.

    flock /tmp/rstar-physics.lock python benchmarks/make_occlusion_corpus.py [--roam N]
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from rstar_exec.sim.scenario import TEST_OBSTACLES
from rstar_exec.sim.scenario import TRAINING_OBSTACLES as TRAIN_OBSTACLES

TEST_FILE = Path(__file__).with_name("data") / "occlusion" / "test-dems.npz"
STEP_M = 0.1
X_RANGE = (0.0, 5.6)


def course(rng: np.random.Generator | None) -> list[tuple[float, float, float]]:
    """Return the poses of one pass: straight on the centre line, or wandering (``rng``)."""
    xs = np.arange(X_RANGE[0], X_RANGE[1] + 1e-9, STEP_M)
    if rng is None:
        return [(float(x), 0.0, 0.0) for x in xs]
    y, yaw = rng.uniform(-0.4, 0.4), math.radians(rng.uniform(-5, 5))
    out = []
    for x in xs:
        out.append((float(x), float(y), float(yaw)))
        yaw = float(
            np.clip(yaw + math.radians(rng.normal(0, 1.0)), -math.radians(8), math.radians(8))
        )
        y = float(np.clip(y + STEP_M * math.sin(yaw), -0.6, 0.6))
    return out


def _scan(sc, graph, passes, tag, source, acc, rng_of):  # noqa: ANN001 - a script's helper
    from rstar_exec.sim.pybullet.plant import PybulletPlant
    from rstar_exec.sim.pybullet.pose_scan import scan_course

    prim = graph.mobility_primitive("DRIVE")
    q0 = np.array(graph.postures[prim.from_posture].joints)
    plant = PybulletPlant(sc, graph, 0, posture=prim.from_posture)
    for k in range(passes):
        poses = course(rng_of(k))
        for (x, y, yaw), s in zip(poses, scan_course(plant, q0, poses), strict=True):
            acc["dem"].append(s.dem)
            acc["truth_max"].append(s.truth_max)
            acc["truth_centre"].append(s.truth_centre)
            acc["pitch_deg"].append(s.pitch_deg)
            acc["roll_deg"].append(s.roll_deg)
            acc["pose"].append((x, y, yaw))
            acc["source"].append(source)
            acc["pass"].append(k)
    acc["sources"].append(tag)


def _empty() -> dict[str, list]:
    keys = ("dem", "truth_max", "truth_centre", "pitch_deg", "roll_deg", "pose", "source", "pass")
    return {**{k: [] for k in keys}, "sources": []}


def _write(path: Path, acc: dict[str, list], meta: dict, keep: np.ndarray | None = None) -> int:
    n = len(acc["dem"])
    sel = np.arange(n) if keep is None else np.flatnonzero(keep)
    arrays = {
        "dem": np.asarray(acc["dem"], np.float16)[sel],
        "truth_max": np.asarray(acc["truth_max"], np.float16)[sel],
        "truth_centre": np.asarray(acc["truth_centre"], np.float16)[sel],
        "pitch_deg": np.asarray(acc["pitch_deg"], np.float32)[sel],
        "roll_deg": np.asarray(acc["roll_deg"], np.float32)[sel],
        "pose": np.asarray(acc["pose"], np.float32)[sel],
        "source": np.asarray(acc["source"], np.int16)[sel],
        "pass": np.asarray(acc["pass"], np.int16)[sel],
        "meta": np.array(json.dumps({**meta, "sources": acc["sources"]})),
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as fh:
        np.savez_compressed(fh, **arrays)
    return int(sel.size)


def main() -> None:
    """Scan the courses and write the two corpora."""
    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.learn.occlusion import cache_dir
    from rstar_exec.sim.roam import random_terrain
    from rstar_exec.sim.scenario import load_scenario

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--roam", type=int, default=100, help="generated terrains")
    ap.add_argument("--roam-passes", type=int, default=2)
    ap.add_argument("--train-passes", type=int, default=8)
    ap.add_argument("--train-out", type=Path, default=None, help="default: the cache")
    ap.add_argument("--test-out", type=Path, default=TEST_FILE)
    ap.add_argument("--skip-train", action="store_true")
    args = ap.parse_args()
    graph = load_graph()
    t0 = time.perf_counter()
    test = _empty()
    for j, name in enumerate(TEST_OBSTACLES):
        sc = load_scenario(name)
        _scan(
            sc,
            graph,
            2,
            name,
            j,
            test,
            lambda k, j=j: None if k == 0 else np.random.default_rng([7001, j]),
        )
    truth = np.asarray(test["truth_max"])
    keep = np.abs(truth).reshape(truth.shape[0], -1).max(axis=1) > 0.02
    meta = {
        "kind": "test",
        "date": time.strftime("%Y-%m-%d"),
        "step_m": STEP_M,
        "keep": "obstacle in view",
    }
    n = _write(args.test_out, test, meta, keep)
    print(
        f"test: {n} of {len(test['dem'])} poses kept -> {args.test_out} "
        f"({args.test_out.stat().st_size / 1e6:.2f} MB)"
    )
    if args.skip_train:
        return
    train = _empty()
    rng = np.random.default_rng(1001)
    for j, name in enumerate(TRAIN_OBSTACLES):
        sc = load_scenario(name)
        seeds = rng.integers(0, 2**31, args.train_passes)
        _scan(
            sc,
            graph,
            args.train_passes,
            name,
            j,
            train,
            lambda k, s=seeds: np.random.default_rng(int(s[k])),
        )
        print(f"  {name}: {len(train['dem'])} poses, {time.perf_counter() - t0:.0f} s", flush=True)
    base = load_scenario(TRAIN_OBSTACLES[0])
    for r in range(args.roam):
        spec = random_terrain(np.random.default_rng([2002, r]))
        sc = base.model_copy(update={"scenario": f"roam-{r:04d}", "terrain": spec})
        seeds = rng.integers(0, 2**31, args.roam_passes)
        src = len(TRAIN_OBSTACLES) + r
        _scan(
            sc,
            graph,
            args.roam_passes,
            f"roam-{r:04d}",
            src,
            train,
            lambda k, s=seeds: np.random.default_rng(int(s[k])),
        )
        if (r + 1) % 25 == 0:
            print(
                f"  roam {r + 1}/{args.roam}: {len(train['dem'])} poses, "
                f"{time.perf_counter() - t0:.0f} s",
                flush=True,
            )
    out = args.train_out or (cache_dir() / "train-dems.npz")
    meta = {"kind": "train", "date": time.strftime("%Y-%m-%d"), "step_m": STEP_M, "roam": args.roam}
    n = _write(out, train, meta)
    print(
        f"train: {n} poses -> {out} ({out.stat().st_size / 1e6:.1f} MB), "
        f"{time.perf_counter() - t0:.0f} s"
    )


if __name__ == "__main__":
    main()
