"""The versions that produce a result: recorded in report.json, compared across Dask workers.

A campaign's figures depend on the project's code, numpy's arithmetic and random
generators, and PyBullet's physics, so a report names them (with Python and the platform),
and a Dask run refuses workers whose versions differ from the client's: their chunks would
not be the chunks this machine computes.
"""

from __future__ import annotations

import platform
from collections.abc import Mapping
from importlib import metadata

# Packages whose version changes a campaign's figures, by distribution name.
CHECKED_PACKAGES = ("rstar-exec", "numpy", "pybullet")


def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def package_versions() -> dict[str, str | None]:
    """Return Python's and each checked package's version (``None``: not installed).

    Reads package metadata only: nothing is imported (PyBullet prints at import).
    """
    out: dict[str, str | None] = {"python": platform.python_version()}
    out.update({name: _version(name) for name in CHECKED_PACKAGES})
    return out


def report_versions(dask_used: bool) -> dict[str, str | None]:
    """Return the versions report.json records: Python, packages, platform, dask if used."""
    out = package_versions()
    out["platform"] = platform.platform()
    if dask_used:
        out["dask"] = _version("dask")
        out["distributed"] = _version("distributed")
    return out


def mismatches(
    client: Mapping[str, str | None], workers: Mapping[str, Mapping[str, str | None]]
) -> list[str]:
    """Return one line per (worker, package) whose version differs from the client's.

    Python is compared on major.minor (what pickled tasks and numpy wheels depend on).
    """

    def key(name: str, v: str | None) -> str | None:
        return ".".join(v.split(".")[:2]) if name == "python" and v else v

    lines = []
    for worker in sorted(workers):
        theirs = workers[worker]
        for name, mine in client.items():
            other = theirs.get(name)
            if key(name, other) != key(name, mine):
                lines.append(f"{worker}: {name} {other or 'missing'} (client: {mine or 'missing'})")
    return lines
