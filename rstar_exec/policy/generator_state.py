"""Random generators as JSON: snapshot and restore a ``numpy.random.Generator`` exactly.

The randomised policies (ε-R*, the bandits) take a seeded generator and consume exactly
two uniforms from it per step; persisting the bit generator's state with the policy makes
a restored policy continue the very same stream.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rstar_exec.errors import ConfigError, StateError

# Closed set of bit generators a snapshot may name (never a name looked up at run time).
_BIT_GENERATORS = {
    "PCG64": np.random.PCG64,
    "PCG64DXSM": np.random.PCG64DXSM,
    "Philox": np.random.Philox,
    "SFC64": np.random.SFC64,
    "MT19937": np.random.MT19937,
}


def check_generator(rng: object) -> np.random.Generator:
    """Return ``rng`` if it is a ``numpy.random.Generator`` of a supported bit generator."""
    if not isinstance(rng, np.random.Generator):
        raise ConfigError(f"rng must be a seeded numpy.random.Generator, got {rng!r}")
    name = type(rng.bit_generator).__name__
    if name not in _BIT_GENERATORS:
        raise ConfigError(f"rng bit generator {name} is not one of {', '.join(_BIT_GENERATORS)}")
    return rng


def generator_snapshot(rng: np.random.Generator) -> dict[str, Any]:
    """Return the generator's state as plain JSON types (ints may exceed 64 bits)."""
    plain = _plain(rng.bit_generator.state)
    assert isinstance(plain, dict)  # a bit generator's state is always a dict
    return plain


def generator_from_snapshot(state: object) -> np.random.Generator:
    """Rebuild a generator from :func:`generator_snapshot` output.

    Raises:
        StateError: the state is not a mapping naming a supported bit generator, or the
            bit generator refuses it.
    """
    if not isinstance(state, dict) or state.get("bit_generator") not in _BIT_GENERATORS:
        raise StateError(
            f"random generator state is not a supported bit generator state: {str(state)[:80]}"
        )
    bit_gen = _BIT_GENERATORS[state["bit_generator"]]()
    try:
        bit_gen.state = state
    except (TypeError, ValueError, KeyError) as exc:
        raise StateError(f"random generator state refused: {exc}") from None
    return np.random.Generator(bit_gen)


def _plain(value: object) -> object:
    """Convert numpy scalars/arrays inside a bit-generator state to plain JSON types."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return [_plain(v) for v in value.tolist()]
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value
