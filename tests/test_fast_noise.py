"""The compiled noise blocks (`ltlcraft.sim.fast.noise`) against the reference `NoiseSource`: the
same blocks, bit for bit, block after block, for any noise levels (zero ones included: their
values must be +0.0, as the reference's `z * 0 + 0` gives, never -0.0)."""
from __future__ import annotations

import numpy as np
import pytest

from ltlcraft.mission.model import Noise
from ltlcraft.sim.physics import NoiseSource

numba = pytest.importorskip("numba")

from ltlcraft.sim.fast.noise import NoiseBlocks  # noqa: E402


def _rngs(seed: int) -> list[np.random.Generator]:
    return [np.random.Generator(np.random.PCG64(s)) for s in np.random.SeedSequence(seed).spawn(2)]


@pytest.mark.parametrize(("seed", "noise"), [(0, Noise()), (7, Noise(0.3, 0.0, 2.5)), (12345, Noise(0.0, 0.0, 0.0)),
                                             (3, Noise(1e-300, 1e300, 0.01))])
def test_blocks_equal_the_reference_bit_for_bit(seed: int, noise: Noise) -> None:
    ref, fast = NoiseSource(_rngs(seed), noise), NoiseBlocks(_rngs(seed), noise)
    for _ in range(3):
        want, got = ref.block(), fast.next().copy()
        assert want.shape == got.shape
        assert np.array_equal(want.view(np.int64), got.view(np.int64))   # the bits, signs of zero too


def test_a_different_seed_gives_a_different_block() -> None:
    a, b = NoiseBlocks(_rngs(1), Noise()).next().copy(), NoiseBlocks(_rngs(2), Noise()).next().copy()
    assert not np.array_equal(a, b)
