"""rstar-exec: a flight-software-style sequence executive with the R* mode selector."""

from importlib.metadata import PackageNotFoundError, version

try:
    # One version number: pyproject.toml's, as the installed distribution records it.
    __version__ = version("rstar-exec")
except PackageNotFoundError:  # a source tree on sys.path that was never pip-installed
    __version__ = "0+unknown"
