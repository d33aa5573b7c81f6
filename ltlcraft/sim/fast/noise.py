"""The sensors' noise blocks (`ltlcraft.sim.physics.NoiseSource.block`) drawn in compiled code, into
one array the loop reuses: the same generators, the same draws in the same order (each robot's
generator fills its (tick, channel) rows), the same `z * sigma + bias` per value, so the same bits.

numba's `np.random.Generator.standard_normal` is NumPy's algorithm on the same bit generator (its
stream equals NumPy's, checked by the tests); drawing here saves the block's temporary arrays
(two draws, their concatenation, transpose, product and sum: a tenth of a compiled run's CPU).
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ltlcraft.mission.model import Noise
from ltlcraft.sim.fast.jit import njit
from ltlcraft.sim.physics import NOISE_BLOCK


@njit
def _fill(rng: np.random.Generator, out: np.ndarray, row: int, sigma: np.ndarray, bias: np.ndarray) -> None:
    """Rows row..row+2 of `out` from one robot's generator, tick by tick (NumPy's row-major draw
    of a (ticks, 3) block), each value z * sigma + bias as the reference's broadcast computes it."""
    for j in range(out.shape[1]):
        for c in range(3):
            out[row + c, j] = rng.standard_normal() * sigma[row + c] + bias[row + c]


class NoiseBlocks:
    """`NoiseSource(rngs, noise)` (no biases) as blocks drawn into one reused array: `next()` gives
    what the source's next `block()` would, in place."""

    __slots__ = ("_bias", "_rngs", "_sigma", "block")

    def __init__(self, rngs: Sequence[np.random.Generator], noise: Noise) -> None:
        self._rngs = tuple(rngs)
        k = len(self._rngs)
        self._sigma = np.tile([noise.force, noise.torque, noise.lateral], k).astype(np.float64)
        self._bias = np.zeros(3 * k)
        self.block = np.empty((3 * k, NOISE_BLOCK))

    def next(self) -> np.ndarray:
        """The next NOISE_BLOCK ticks (one row per channel, one column per tick), into `block`."""
        for i, rng in enumerate(self._rngs):
            _fill(rng, self.block, 3 * i, self._sigma, self._bias)
        return self.block
