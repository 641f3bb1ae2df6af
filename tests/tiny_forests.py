"""Small occlusion forests for tests: all 360 cells, 2 shallow trees each (about 2 s).

Trained on the shipped dataset's scanned DEMs with synthetic front occlusions, the way
``rstar_exec.learn.occlusion`` trains the real ones (a cell no scan saw takes the ground
truth, as the real forests' roaming corpus covers it); good enough to exercise every path
that needs a forest per cell, not to reconstruct terrain well.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

SHIPPED = Path(__file__).parents[1] / "rstar_exec/learn/data/dataset-small"


def tiny_forests() -> dict[int, object]:
    """Return ``{cell: FeatureConditional}`` over occlusion rows (360 cells, pitch, roll)."""
    from rstar_exec.learn import occlusion
    from rstar_exec.learn.dataset import load_dataset, raw_dems

    ts = load_dataset(SHIPPED)
    dems, truth, _ = raw_dems(SHIPPED)
    dems = dems.astype(float)
    never = np.isnan(dems).all(axis=0)  # cells no scan of the small set saw (a forest needs
    dems[:, never] = truth[:, never]  # some known values): their ground truth stands in
    names = list(ts.feature_names)
    rows = occlusion.state_rows(
        dems,
        ts.S[:, names.index("pitch_mean_deg")],
        ts.S[:, names.index("roll_mean_deg")],
    )
    train = occlusion.training_rows(rows, copies=2, rng=np.random.default_rng(0))
    return dict(
        occlusion.train_forests(
            train, n_trees=2, bins=8, max_depth=3, min_samples_leaf=5, max_samples=None
        )
    )
