"""Seed 001 Table I and Fig. 4: reconstruction of occluded terrain on the test obstacles.

1. **Forests.** The training corpus (``benchmarks/make_occlusion_corpus.py``: placed-pose
   scans of the three training obstacles and of generated roaming terrain, in the cache),
   plus every DEM of the shipped dataset (``rstar_exec/learn/data/dataset-small``, real
   drives over the training obstacles), each state twice with its own synthetic front
   occlusion (0–100 % by 10 %). One forest of 24 trees per DEM cell
   (``rstar_exec.learn.occlusion.train_forests``), timed, written to the cache
   (``load_forests()`` reads it back). ``--reuse`` loads them instead of training.
2. **Table I.** On the test corpus (``benchmarks/data/occlusion/test-dems.npz``: the five
   ``test-*`` obstacles only, never used for training or tuning), per front occlusion
   ``p``: the cells that were visible and that the occlusion hides are scored; the mean
   absolute error (cm) against the height map's truth (per-cell maximum, as the scanner's
   cells; and at the cell centre) of ours (Gibbs mean, burn-in 20, 50 samples), LSq (the
   plane through the visible cells) and scikit-learn's ``IterativeImputer`` with an
   ``ExtraTreesRegressor`` fitted on a subsample of the same training rows.
3. **Fig. 4.** For one state of each test obstacle at 50 %: the input DEM, ours, LSq and the
   truth, one PNG each (``docs/img/occlusion-fig4-<obstacle>.png``).

Writes ``benchmarks/data/occlusion/table1.json``.

    flock /tmp/rstar-numeric.lock python benchmarks/bench_occlusion_reconstruction.py [--reuse]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
DATA = Path(__file__).with_name("data") / "occlusion"
IMG = ROOT / "docs" / "img"
TABLE_P = (0.25, 0.5, 0.75, 0.9, 1.0)
CURVE_P = tuple(k / 10 for k in range(11))
SEED_TABLE = {"ours": (2.8, 5.5, 6.7, 7.8, 8.7), "lsq": (2.8, 9.2, 24.7, 94.7, None)}


def _load_corpus(path: Path) -> tuple[dict[str, np.ndarray], dict]:
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k].astype(float) for k in z.files if k != "meta"}
        meta = json.loads(str(z["meta"]))
    return arrays, meta


def _training_states(train: dict[str, np.ndarray]) -> np.ndarray:
    from rstar_exec.learn.dataset import load_dataset, raw_dems
    from rstar_exec.learn.occlusion import state_rows

    X = state_rows(train["dem"], train["pitch_deg"], train["roll_deg"])
    ds_dir = ROOT / "rstar_exec" / "learn" / "data" / "dataset-small"
    ts = load_dataset(ds_dir)
    dem, _, _ = raw_dems(ds_dir)
    names = list(ts.feature_names)
    pitch = ts.S_next[:, names.index("pitch_mean_deg")]
    roll = ts.S_next[:, names.index("roll_mean_deg")]
    return np.concatenate([X, state_rows(dem, pitch, roll)])


def _imputer(train_rows: np.ndarray, n: int, seed: int):  # noqa: ANN202 - sklearn object
    from sklearn.ensemble import ExtraTreesRegressor
    from sklearn.experimental import enable_iterative_imputer  # noqa: F401
    from sklearn.impute import IterativeImputer

    rng = np.random.default_rng(seed)
    sub = train_rows[
        rng.choice(train_rows.shape[0], size=min(n, train_rows.shape[0]), replace=False)
    ]
    imp = IterativeImputer(
        estimator=ExtraTreesRegressor(
            n_estimators=10, min_samples_leaf=5, max_features="sqrt", random_state=seed
        ),
        max_iter=5,
        n_nearest_features=60,
        initial_strategy="mean",
        random_state=seed,
        skip_complete=True,
    )
    return imp.fit(sub)


def _figure(
    name: str,
    x_in: np.ndarray,
    ours: np.ndarray,
    lsq: np.ndarray,
    truth: np.ndarray,
    hidden: np.ndarray,
    title: str,
) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rstar_exec.learn.occlusion import COLS, N_CELLS, ROWS, cell_centres

    xs, ys = cell_centres()
    ext = (ys[-1] + 0.05, ys[0] - 0.05, xs[0] - 0.05, xs[-1] + 0.05)  # left on the left
    panels = [
        ("input (white: missing)", x_in[:N_CELLS]),
        ("ours (Gibbs mean)", ours),
        ("LSq plane", lsq),
        ("truth (height map)", truth),
    ]
    vals = np.concatenate([truth, ours, x_in[:N_CELLS][~np.isnan(x_in[:N_CELLS])]])
    lo, hi = float(np.nanmin(vals)), float(np.nanmax(vals))
    fig, axes = plt.subplots(1, 4, figsize=(11, 3.6), constrained_layout=True)
    im = None
    for ax, (label, v) in zip(axes, panels, strict=True):
        g = np.asarray(v, float).reshape(ROWS, COLS)[:, ::-1]  # columns: left on the left
        im = ax.imshow(
            g * 100,
            origin="lower",
            extent=ext,
            vmin=lo * 100,
            vmax=hi * 100,
            cmap="viridis",
            aspect="equal",
        )
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("y (m, left)")
        if label.startswith("ours") or label.startswith("LSq"):
            h = hidden.reshape(ROWS, COLS)[:, ::-1]
            err = np.abs(
                np.asarray(v).reshape(ROWS, COLS)[:, ::-1] - truth.reshape(ROWS, COLS)[:, ::-1]
            )
            ax.text(
                0.02,
                0.02,
                f"MAE hidden {100 * err[h].mean():.1f} cm",
                transform=ax.transAxes,
                fontsize=8,
                color="w",
            )
    axes[0].set_ylabel("x ahead of the body (m)")
    assert im is not None
    fig.colorbar(im, ax=axes, shrink=0.8, label="height above wheel-contact plane (cm)")
    fig.suptitle(title, fontsize=10)
    out = IMG / f"occlusion-fig4-{name}.png"
    fig.savefig(out, dpi=80)
    plt.close(fig)
    return out


def main() -> None:
    """Train (or load) the forests, run Table I and draw Fig. 4."""
    from rstar_exec.learn.occlusion import (
        N_CELLS,
        Stopwatch,
        cache_dir,
        hidden_mae,
        hide_front,
        load_forests,
        lsq_rows,
        save_forests,
        state_rows,
        train_forests,
        training_rows,
    )
    from rstar_exec.learn.reconstruct import gibbs_reconstruct

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--train", type=Path, default=None, help="default: the cache's train-dems.npz")
    ap.add_argument("--test", type=Path, default=DATA / "test-dems.npz")
    ap.add_argument("--forests", type=Path, default=None, help="default: the cache's forests.npz")
    ap.add_argument("--reuse", action="store_true", help="load the forests instead of training")
    ap.add_argument("--train-only", action="store_true", help="train, save the forests, stop")
    ap.add_argument("--imputer-rows", type=int, default=4000)
    ap.add_argument("--curve", action="store_true", help="also 0..100 %% by 10 %%")
    ap.add_argument("--limit", type=int, default=0, help="test states (0: all)")
    ap.add_argument("--out", type=Path, default=DATA / "table1.json")
    args = ap.parse_args()
    report: dict = {
        "date": time.strftime("%Y-%m-%d"),
        "command": "python benchmarks/bench_occlusion_reconstruction.py",
    }
    forests_path = args.forests or (cache_dir() / "forests.npz")
    train, train_meta = _load_corpus(args.train or (cache_dir() / "train-dems.npz"))
    X = _training_states(train)
    rows = training_rows(X, copies=2, rng=np.random.default_rng(5))
    report["training"] = {
        "states": int(X.shape[0]),
        "rows_with_synthetic_occlusion": int(rows.shape[0]),
        "corpus_sources": len(train_meta["sources"]),
    }
    settings = {
        "n_trees": 24,
        "bins": 32,
        "max_depth": 10,
        "min_samples_leaf": 30,
        "max_samples": 6000,
    }
    if args.reuse:
        models, fmeta = load_forests(forests_path)
        report["training"].update(fmeta.get("training", {}))
    else:
        with Stopwatch() as sw:
            models = train_forests(
                rows,
                progress=lambda k, n: (
                    print(f"  forests {k}/{n}", flush=True) if k % 40 == 0 else None
                ),
                **settings,
            )
        report["training"].update(settings, train_s=round(sw.s, 1), cores=1)
        save_forests(forests_path, models, {"training": report["training"]})
        print(f"forests: {sw.s:.0f} s for 360 cells -> {forests_path}", flush=True)
        if args.train_only:
            return
    for m in models.values():
        _ = m.packed
    test, test_meta = _load_corpus(args.test)
    T = state_rows(test["dem"], test["pitch_deg"], test["roll_deg"])
    idx = (
        np.arange(T.shape[0])
        if not args.limit
        else np.linspace(0, T.shape[0] - 1, args.limit).astype(int)
    )
    T = T[idx]
    truth = {k: test[k].reshape(test[k].shape[0], -1)[idx] for k in ("truth_max", "truth_centre")}
    source = test["source"].astype(int)[idx]
    report["test"] = {"states": int(T.shape[0]), "obstacles": test_meta["sources"]}
    with Stopwatch() as sw:
        imputer = _imputer(rows, args.imputer_rows, 0)
    report["imputer"] = {
        "fit_s": round(sw.s, 1),
        "rows": args.imputer_rows,
        "estimator": "ExtraTreesRegressor(n_estimators=10, min_samples_leaf=5, "
        "max_features='sqrt')",
        "max_iter": 5,
        "n_nearest_features": 60,
    }
    print(f"imputer fitted in {sw.s:.0f} s", flush=True)
    levels = sorted(set(TABLE_P) | (set(CURVE_P) if args.curve else set()))
    results = []
    keep_for_fig: dict[int, tuple] = {}
    for p in levels:
        Xo, hidden = hide_front(T, p)
        t_g = time.perf_counter()
        ours = np.empty((T.shape[0], N_CELLS))
        for k in range(T.shape[0]):
            r = gibbs_reconstruct(Xo[k], models, rng=np.random.default_rng([31, k, int(p * 100)]))
            ours[k] = r.reconstruction[:N_CELLS]
        t_g = time.perf_counter() - t_g
        lsq = lsq_rows(Xo)
        imp = imputer.transform(Xo)[:, :N_CELLS]
        row = {
            "p": p,
            "hidden_cells": int(hidden.sum()),
            "gibbs_s_per_state": round(t_g / T.shape[0], 3),
        }
        for tname, tv in truth.items():
            for mname, mv in (("ours", ours), ("lsq", lsq), ("iterative_imputer", imp)):
                row[f"{mname}_cm_vs_{tname}"] = round(100 * hidden_mae(mv, tv, hidden), 2)
        per = {}
        for j, name in enumerate(test_meta["sources"]):
            sel = source == j
            per[name] = {
                m: round(100 * hidden_mae(v[sel], truth["truth_max"][sel], hidden[sel]), 2)
                for m, v in (("ours", ours), ("lsq", lsq), ("iterative_imputer", imp))
            }
        row["per_obstacle_vs_truth_max"] = per
        results.append(row)
        report["results"] = results
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(report, indent=1) + "\n")  # kept level by level
        print(
            json.dumps({k: v for k, v in row.items() if k != "per_obstacle_vs_truth_max"}),
            flush=True,
        )
        if p == 0.5 and not args.limit:  # the figures come from the full run only
            for j, name in enumerate(test_meta["sources"]):
                ks = np.flatnonzero(source == j)
                if ks.size:
                    k = int(ks[ks.size // 2])
                    keep_for_fig[j] = (
                        name,
                        Xo[k],
                        ours[k],
                        lsq[k],
                        truth["truth_max"][k],
                        hidden[k],
                        idx[k],
                    )
    report["results"] = results
    report["seed_table"] = SEED_TABLE
    figs = []
    for _, (name, xin, o, lq, tr, hd, k) in sorted(keep_for_fig.items()):
        pose = test["pose"][k]
        figs.append(
            str(
                _figure(
                    name,
                    xin,
                    o,
                    lq,
                    tr,
                    hd,
                    f"{name}, body at x = {pose[0]:.1f} m, y = {pose[1]:+.2f} m: front 50 % hidden",
                ).relative_to(ROOT)
            )
        )
    report["figures"] = figs
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
