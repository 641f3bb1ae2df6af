"""A real Dask cluster on loopback for the tests that run work on one (no dashboard)."""

from __future__ import annotations

from typing import Any


def loopback_cluster(n_workers: int) -> Any:  # noqa: ANN401 - distributed.LocalCluster
    """Return a ``LocalCluster`` of ``n_workers`` one-thread processes on 127.0.0.1 (tcp)."""
    from distributed import LocalCluster  # the [dask] extra; imported only where used

    return LocalCluster(
        n_workers=n_workers,
        threads_per_worker=1,
        processes=True,
        protocol="tcp",
        host="127.0.0.1",
        dashboard_address=None,
    )
