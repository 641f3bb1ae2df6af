"""Seeds of the Monte-Carlo worlds, and the tables every traverse loop shares.

Run ``i`` of a campaign draws from generators seeded by
``SeedSequence(master_seed, spawn_key=(i, stream, ...))``, independent of chunking, worker
count and the policy or noise level being run: every policy sees the same worlds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from rstar_exec.feasibility_graph import FeasibilityGraph, load_graph
from rstar_exec.sim.draws import BlockDraws, normal_pairs
from rstar_exec.sim.noise import uniform_rows
from rstar_exec.sim.scenario import MODES

PLANT_STREAM, NOISE_STREAM, POLICY_STREAM = 0, 1, 2


def stream_rng(master_seed: int, run: int, stream: int, *more: int) -> np.random.Generator:
    """Return the generator of one stream of run ``run`` (``more``: e.g. the leg)."""
    return np.random.default_rng(
        np.random.SeedSequence(master_seed, spawn_key=(run, stream, *more))
    )


@dataclass(frozen=True, slots=True)
class ChunkWorlds:
    """The world streams of a chunk of runs (plant noise, cost noise), drawn once.

    Every (policy, noise level) cell reads them: each cell sees the same worlds.
    """

    runs: tuple[int, ...]
    plant: BlockDraws
    noise: BlockDraws


def chunk_worlds(master_seed: int, runs: Sequence[int]) -> ChunkWorlds:
    """Build the shared world streams of runs ``runs``."""
    runs = tuple(int(i) for i in runs)
    return ChunkWorlds(
        runs,
        BlockDraws([stream_rng(master_seed, i, PLANT_STREAM) for i in runs], 2, normal_pairs),
        BlockDraws([stream_rng(master_seed, i, NOISE_STREAM) for i in runs], 5, uniform_rows),
    )


@lru_cache(maxsize=1)
def shipped_graph() -> FeasibilityGraph:
    """Return the shipped feasibility graph, loaded once per process."""
    return load_graph()


@dataclass(frozen=True, slots=True)
class TransitionTables:
    """Per (from mode, to mode), the energies and durations of the path's primitives in order.

    Shapes ``(M, M, L)``, L the longest path, padded with zeros; adding the primitives one
    by one keeps the same float sums as a plant executing them one by one.
    """

    energy_j: np.ndarray
    duration_s: np.ndarray
    count: np.ndarray  # (M, M) primitives per path

    @property
    def depth(self) -> int:
        """The longest path, in primitives."""
        return int(self.energy_j.shape[2])


def transition_tables(graph: FeasibilityGraph) -> TransitionTables:
    """Build the tables from the graph's cheapest transition paths between mode postures."""
    matrix = graph.transition_matrix(MODES)
    depth = max((len(p.primitives) for p in matrix.values()), default=0)
    m = len(MODES)
    energy = np.zeros((m, m, max(depth, 1)))
    duration = np.zeros((m, m, max(depth, 1)))
    count = np.zeros((m, m), dtype=np.int64)
    for a, ma in enumerate(MODES):
        for b, mb in enumerate(MODES):
            path = matrix[(ma, mb)]
            count[a, b] = len(path.primitives)
            for k, prim in enumerate(path.primitives):
                energy[a, b, k] = prim.energy_j
                duration[a, b, k] = prim.duration_s
    return TransitionTables(energy, duration, count)
