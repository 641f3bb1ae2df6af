"""Seed 001 Fig. 5: precision vs front occlusion, QPDF and LSq with the GP and the PWC Q.

Inputs:

- the labelled test states ``rstar_exec/learn/data/precision-states/*.npz``
  (``benchmarks/precision_ground_truth.py`` writes them on PyBullet);
- the Q-functions, fitted here on the shipped training dataset
  (``rstar_exec/learn/data/dataset-small``, training obstacles only) with the coverage
  features set to 1 (``learn/precision.py``): seed 000's PWC by ``model.fit_model``, seed
  001's GP by ``precision.fit_gp_q`` — each Q twice, as seed 001 does: for LSq on the
  features of the least-squares-filled DEMs (the dataset's own), for QPDF on the features
  of the forests' Gibbs reconstruction of every training DEM
  (``precision.reconstructed_transitions``);
- the forests: ``--forests [FILE]``, the scan corpus's forests of
  ``rstar_exec/learn/occlusion.py`` (``occlusion.load_forests``; without FILE its default
  file, ``occlusion.cache_dir()/forests.npz``), re-pointed at ``precision.FOREST_COLUMNS``
  by ``precision.forests_over_columns``; or, without ``--forests``, a quick stand-in
  trained here on the training dataset's own DEMs with synthetic front occlusions
  (cached in ``--cache``).

Writes ``benchmarks/data/precision_occlusion.json`` and ``docs/img/precision_occlusion.png``,
and seed 001's Fig. 4 with the QPDF (``docs/img/qpdf-fig4-<obstacle>.png``: for the last
labelled state of each test obstacle, the deepest into it, with the front 50 % of the DEM
hidden: the input, the forests' Gibbs mean, the truth, and each mode's QPDF under the
GP trained on the reconstruction, the Q of the QPDF-GP curve)::

    flock /tmp/rstar-numeric.lock python benchmarks/bench_learn_precision.py
    flock /tmp/rstar-numeric.lock python benchmarks/bench_learn_precision.py --forests
"""

from __future__ import annotations

import argparse
import json
import pickle
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
STATES = ROOT / "rstar_exec" / "learn" / "data" / "precision-states"
DATASET = ROOT / "rstar_exec" / "learn" / "data" / "dataset-small"
JSON_OUT = ROOT / "benchmarks" / "data" / "precision_occlusion.json"
PNG_OUT = ROOT / "docs" / "img" / "precision_occlusion.png"
DEFAULT_FORESTS = Path("<occlusion.cache_dir()/forests.npz>")


def load_states(directory: Path) -> dict[str, np.ndarray]:
    """Concatenate every obstacle's labelled states (``precision_ground_truth.py``)."""
    parts = []
    for f in sorted(directory.glob("*.npz")):
        with np.load(f, allow_pickle=False) as z:
            meta = json.loads(bytes(z["meta"]).decode())
            d = {k: z[k] for k in z.files if k != "meta"}
        d["scenario"] = np.array([meta["scenario"]] * len(d["S"]))
        d["horizon"] = np.array([meta["horizon"]] * len(d["S"]))
        parts.append(d)
    if not parts:
        raise SystemExit(f"no labelled states in {directory}")
    keys = (
        "S",
        "dem",
        "dem_truth",
        "position_m",
        "mode_now",
        "permitted",
        "fault",
        "discounted_reward",
        "scenario",
        "horizon",
    )
    return {k: np.concatenate([p[k] for p in parts]) for k in keys}


def _constant_conditional(feature: int, value: float = 0.0):  # noqa: ANN202
    """A one-leaf forest at ``value`` (a cell the training data never saw)."""
    from rstar_exec.learn.forest import FeatureConditional, FlatTree

    edges = np.linspace(value - 0.05, value + 0.05, 33)
    hist = np.zeros((1, 32))
    hist[0, 16] = 1.0
    leaf = FlatTree(np.array([-1]), np.array([0.0]), np.array([-1]), np.array([-1]), hist)
    return FeatureConditional(feature, edges, (leaf,))


def quick_forests(seed: int = 0, copies: int = 6) -> dict:
    """Train stand-in forests on the training dataset's DEMs (+ synthetic front occlusion)."""
    from rstar_exec.learn import precision as pr
    from rstar_exec.learn.dataset import load_dataset, raw_dems
    from rstar_exec.learn.forest import fit_conditional

    ts = load_dataset(DATASET)
    dems, _, _ = raw_dems(DATASET)  # row i: the DEM behind S_next[i]
    rng = np.random.default_rng(seed)
    rows = []
    for i, dem in enumerate(dems):
        base = pr.forest_vector(ts.S_next[i], dem)
        rows.append(base)
        for _ in range(copies):
            rows.append(pr.forest_vector(ts.S_next[i], pr.occlude(dem, 10 * rng.integers(1, 11))))
    X = np.array(rows)
    models = {}
    for cell in range(pr.N_DEM):
        if not np.isfinite(X[:, cell]).any():
            models[cell] = _constant_conditional(cell)
            continue
        models[cell] = fit_conditional(
            X, cell, n_trees=24, bins=32, max_depth=8, min_samples_leaf=5, seed=seed + cell
        )
    return models


def main(argv: list[str] | None = None) -> int:
    """Fit the Qs, get the forests, compute the four curves, write the JSON and the PNG."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--forests",
        type=Path,
        nargs="?",
        const=DEFAULT_FORESTS,
        help="occlusion.py's forests file (no FILE: occlusion.cache_dir()/forests.npz)",
    )
    ap.add_argument("--cache", type=Path, default=Path("/tmp/rstar-precision-forests.pkl"))
    ap.add_argument("--states", type=Path, default=STATES)
    ap.add_argument("--json", type=Path, default=JSON_OUT)
    ap.add_argument("--png", type=Path, default=PNG_OUT)
    ap.add_argument("--samples", type=int, default=50)
    ap.add_argument("--burn-in", type=int, default=20)
    ap.add_argument("--img", type=Path, default=PNG_OUT.parent, help="folder of the Fig. 4 PNGs")
    ap.add_argument("--fig4-only", action="store_true", help="draw Fig. 4 only (no curves)")
    a = ap.parse_args(argv)

    from rstar_exec.learn import precision as pr
    from rstar_exec.learn.dataset import load_dataset
    from rstar_exec.learn.model import fit_model

    t0 = time.perf_counter()
    st = load_states(a.states)
    ts = pr.neutral_transitions(load_dataset(DATASET))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pwc = pr.PwcQ(fit_model(ts).q)
        gp = pr.fit_gp_q(ts)
    t_fit = time.perf_counter() - t0
    if a.forests is not None:
        from rstar_exec.learn.occlusion import FOREST_FILE, cache_dir, load_forests

        path = cache_dir() / FOREST_FILE if a.forests == DEFAULT_FORESTS else a.forests
        models, meta = load_forests(path)
        forests = pr.forests_over_columns(models)
        tr = meta.get("training", {})
        forest_source = (
            f"occlusion.py's forests ({path.name}: {len(models)} cells, "
            f"{tr.get('states', '?')} corpus states, {tr.get('n_trees', '?')} trees)"
        )
    elif a.cache.exists():
        forests = pickle.loads(a.cache.read_bytes())
        forest_source = f"stand-in (cached {a.cache})"
    else:
        forests = quick_forests()
        a.cache.write_bytes(pickle.dumps(forests))
        forest_source = "stand-in, trained on dataset-small's DEMs"
    t_forest = time.perf_counter() - t0 - t_fit
    from rstar_exec.learn.dataset import raw_dems

    t1 = time.perf_counter()
    ts_own = pr.reconstructed_transitions(
        load_dataset(DATASET), raw_dems(DATASET)[0], forests, burn_in=a.burn_in, samples=a.samples
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        own = {"PWC": pr.PwcQ(fit_model(ts_own).q), "GP": pr.fit_gp_q(ts_own)}
    t_own = time.perf_counter() - t1
    print("Qs on the forests' reconstruction", round(t_own, 1), "s", flush=True)
    if a.fig4_only:
        return draw_fig4(st, own["GP"], forests, a)

    S, dems, P = st["S"], st["dem"].astype(float), st["permitted"]
    curves = {}
    for q in (gp, pwc):
        curves[f"QPDF-{q.name}"] = pr.curve(
            lambda s, d, rng, q=own[q.name]: pr.choose_qpdf(
                q, s, d, forests, rng, burn_in=a.burn_in, samples=a.samples
            ),
            S,
            dems,
            P,
        )
        curves[f"LSq-{q.name}"] = pr.curve(
            lambda s, d, rng, q=q: pr.choose_lsq(q, s, d), S, dems, P
        )
        print(q.name, "done", round(time.perf_counter() - t0, 1), "s", flush=True)
    modes = ["DRIVE", "INCHWORM", "SCULL", "WALK"]
    safe = st["fault"] == ""  # the weaker rule: no fault in the H decisions, any reward
    for c in curves.values():
        c["precision_no_fault"] = [
            pr.precision([None if m < 0 else m for m in ch], safe) for ch in c["choices"]
        ]
    report = {
        "date": time.strftime("%Y-%m-%d"),
        "command": "python benchmarks/bench_learn_precision.py"
        + (
            ""
            if a.forests is None
            else " --forests"
            if a.forests == DEFAULT_FORESTS
            else f" --forests {a.forests}"
        ),
        "forests": forest_source,
        "states": int(len(S)),
        "states_by_scenario": {
            s: int((st["scenario"] == s).sum()) for s in np.unique(st["scenario"])
        },
        "horizon": int(st["horizon"][0]),
        "permitted_by_mode": {m: int(P[:, i].sum()) for i, m in enumerate(modes)},
        "states_with_no_mode_permitted": int((~P.any(axis=1)).sum()),
        "no_fault_by_mode": {m: int(safe[:, i].sum()) for i, m in enumerate(modes)},
        "permitted_table": [
            {
                "scenario": str(st["scenario"][i]),
                "position_m": round(float(st["position_m"][i]), 3),
                "mode_now": str(st["mode_now"][i]),
                "permitted": [m for j, m in enumerate(modes) if P[i, j]],
                "faults": {
                    m: str(st["fault"][i, j]) for j, m in enumerate(modes) if st["fault"][i, j]
                },
                "discounted_reward": [round(float(v), 3) for v in st["discounted_reward"][i]],
            }
            for i in range(len(S))
        ],
        "always_drive_precision": pr.precision([0] * len(S), P),
        "pwc_selected": [ts.feature_names[i] for i in pwc.learned.selected],
        "pwc_selected_own_reconstruction": [
            ts.feature_names[i]
            for i in own["PWC"].learned.selected  # type: ignore[attr-defined]
        ],
        "own_reconstruction_s": round(t_own, 1),
        "gp_features": len(gp.learned.columns),
        "fit_s": round(t_fit, 1),
        "forest_s": round(t_forest, 1),
        "total_s": round(time.perf_counter() - t0, 1),
        "curves": curves,
    }
    a.json.parent.mkdir(parents=True, exist_ok=True)
    a.json.write_text(json.dumps(report, indent=1) + "\n")
    plot(report, a.png)
    draw_fig4(st, own["GP"], forests, a)
    for k, c in curves.items():
        print(
            k,
            [round(v, 2) for v in c["precision"]],
            "stops",
            c["stops"],
            "no-fault rule",
            [round(v, 2) for v in c["precision_no_fault"]],
        )
    return 0


def plot(report: dict, png: Path) -> None:
    """Draw the four curves."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=110)
    style = {
        "QPDF-GP": ("C0", "-", "o"),
        "QPDF-PWC": ("C0", "--", "s"),
        "LSq-GP": ("C3", "-", "o"),
        "LSq-PWC": ("C3", "--", "s"),
    }
    for k, c in report["curves"].items():
        col, ls, mk = style[k]
        ax.plot(c["levels"], c["precision"], color=col, ls=ls, marker=mk, ms=4, label=k)
    ax.axhline(report["always_drive_precision"], color="0.5", lw=0.8, ls=":", label="always DRIVE")
    ax.set_xlabel("DEM occluded from the front (% of rows)")
    ax.set_ylabel("precision (chosen mode permitted)")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlim(-2, 102)
    ax.grid(alpha=0.3)
    ax.set_title(
        f"Seed 001 Fig. 5 on {report['states']} test states "
        f"(H = {report['horizon']}; {report['date']})",
        fontsize=9,
    )
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png)


FIG4_LEVEL = 50


def draw_fig4(st: dict, gp, forests, a: argparse.Namespace) -> int:  # noqa: ANN001
    """Draw Fig. 4 for each obstacle's last state (:func:`fig4_states`); return 0."""
    for i in fig4_states(st["scenario"]):
        drawn = plot_fig4(st, i, gp, forests, a.img, burn_in=a.burn_in, samples=a.samples)
        print("Fig. 4:", drawn, flush=True)
    return 0


def fig4_states(scenario: np.ndarray) -> list[int]:
    """Return the index of each obstacle's last labelled state (a fixed rule, not a pick)."""
    return [int(np.flatnonzero(scenario == name)[-1]) for name in np.unique(scenario)]


def plot_fig4(  # noqa: PLR0913 - the state, the Q, the sampler's settings
    st: dict, i: int, gp, forests, img: Path, *, burn_in: int, samples: int
) -> Path:
    """Draw seed 001's Fig. 4 for state ``i``: input, reconstruction, truth and the QPDF."""
    import math

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rstar_exec.executive.energyplot import MODE_COLOURS
    from rstar_exec.learn import precision as pr
    from rstar_exec.learn.occlusion import cell_centres

    modes = ["DRIVE", "INCHWORM", "SCULL", "WALK"]
    name, S = str(st["scenario"][i]), st["S"][i]
    dem_in = pr.occlude(st["dem"][i].astype(float), FIG4_LEVEL)
    truth = st["dem_truth"][i].astype(float)
    rng = np.random.default_rng([0, FIG4_LEVEL, i])
    draws = pr.gibbs_dems(S, dem_in, forests, rng, burn_in, samples)
    mu, var = gp.predict(pr.states_with_dems(S, draws))
    mu, sd = np.asarray(mu, float), np.sqrt(np.maximum(np.asarray(var, float), 1e-12))
    g = pr.gate(pr.QPDF(mu, np.asarray(var, float)))
    xs, ys = cell_centres()
    ext = (ys[-1] + 0.05, ys[0] - 0.05, xs[0] - 0.05, xs[-1] + 0.05)  # left on the left
    vals = np.concatenate([truth.ravel(), draws.mean(axis=0).ravel()])
    lo, hi = 100 * float(np.nanmin(vals)), 100 * float(np.nanmax(vals))
    fig = plt.figure(figsize=(13, 3.7), constrained_layout=True)
    gs = fig.add_gridspec(1, 6, width_ratios=[1, 1, 1, 0.07, 0.12, 1.9])  # [4]: a gap
    panels = [
        ("input (white: missing)", dem_in),
        (f"Gibbs mean ({len(draws)} samples)", draws.mean(axis=0)),
        ("truth (height map)", truth),
    ]
    im = None
    for k, (label, v) in enumerate(panels):
        ax = fig.add_subplot(gs[0, k])
        im = ax.imshow(
            100 * v[:, ::-1], origin="lower", extent=ext, vmin=lo, vmax=hi, cmap="viridis"
        )
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("y (m, left)")
        if k == 0:
            ax.set_ylabel("x ahead of the body (m)")
    fig.colorbar(im, cax=fig.add_subplot(gs[0, 3]), label="height (cm)")
    ax = fig.add_subplot(gs[0, 5])
    finite = np.isfinite(mu)
    q_lo = float((mu - 4 * sd)[finite].min())
    q_hi = float((mu + 4 * sd)[finite].max())
    x = np.linspace(min(q_lo, -1.0), max(q_hi, 1.0), 600)
    permitted = [m for j, m in enumerate(modes) if st["permitted"][i, j]]
    for c, m in enumerate(modes):
        if not finite[:, c].all():
            ax.plot([], [], color=MODE_COLOURS.get(m, "k"), label=f"{m}: never in the data")
            continue
        z = (x[None, :] - mu[:, c, None]) / sd[:, c, None]
        dens = (np.exp(-0.5 * z**2) / (sd[:, c, None] * math.sqrt(2 * math.pi))).mean(axis=0)
        tag = "permitted" if c in g.permitted else "forbidden"
        ax.plot(
            x,
            dens,
            color=MODE_COLOURS.get(m, "k"),
            label=f"{m}: P(Q > 0) = {g.p_positive[c]:.2f}, {tag}",
        )
    ax.axvline(0.0, color="0.3", lw=0.8, ls=":")
    ax.set_xlabel("Q (the GP's Gaussians mixed over the samples)")
    ax.set_ylabel("density")
    chosen = "stop, call the operator" if g.mode is None else modes[g.mode]
    ax.set_title(
        f"QPDF per mode; gate: {chosen}; truth permits {', '.join(permitted) or 'nothing'}",
        fontsize=9,
    )
    ax.legend(fontsize=7, loc="upper right")
    fig.suptitle(
        f"{name}, body at x = {float(st['position_m'][i]):.2f} m, "
        f"in {st['mode_now'][i]}: front {FIG4_LEVEL} % of the DEM hidden",
        fontsize=10,
    )
    out = img / f"qpdf-fig4-{name}.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=80)
    plt.close(fig)
    return out


if __name__ == "__main__":
    sys.exit(main())
