"""Small occlusion forests for tests: all 360 cells, 2 shallow trees each (about 2 s).

Trained on the shipped dataset's scanned DEMs with synthetic front occlusions, the way
``rstar_exec.learn.occlusion`` trains the real ones; good enough to exercise every path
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
    dems, _, _ = raw_dems(SHIPPED)
    names = list(ts.feature_names)
    rows = occlusion.state_rows(
        dems.astype(float),
        ts.S[:, names.index("pitch_mean_deg")],
        ts.S[:, names.index("roll_mean_deg")],
    )
    train = occlusion.training_rows(rows, copies=2, rng=np.random.default_rng(0))
    return dict(
        occlusion.train_forests(
            train, n_trees=2, bins=8, max_depth=3, min_samples_leaf=5, max_samples=None
        )
    )
