"""rstar-exec: a flight-software-style sequence executive with the R* mode selector."""

__version__ = "0.1.0"
