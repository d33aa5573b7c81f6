"""The compiled plant (`ltlcraft.sim.fast.plant`) against the reference `Plant`: the same states,
bit for bit, under random commands that saturate, reverse, rest and turn."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ltlcraft.mission.model import ObjectParams, RobotLimits
from ltlcraft.sim.physics import ContactLost, Plant

numba = pytest.importorskip("numba")

from ltlcraft.sim.fast import plant as fp  # noqa: E402
from ltlcraft.sim.fast.pymath import hypot  # noqa: E402


def _fields(s: np.ndarray) -> tuple[float, ...]:
    """The kernel state as the reference's `State` fields."""
    b0, b1 = fp.body(0), fp.body(1)
    return (s[b0 + fp.X], s[b0 + fp.Y], s[b0 + fp.TH], s[b1 + fp.X], s[b1 + fp.Y], s[b1 + fp.TH],
            s[fp.LENGTH], s[fp.FORCE], s[fp.PSI0], s[fp.PSI1], s[fp.TQ0], s[fp.TQ1], s[fp.LATERAL],
            s[b0 + fp.U], s[b0 + fp.R], s[b1 + fp.U], s[b1 + fp.R])


def _commands(rng: np.random.Generator, n: int) -> np.ndarray:
    """Piecewise-constant commands: random levels (some beyond the limits), zeros (rest) and small
    turn rates (the straight-segment branch)."""
    cmds = np.zeros((n, 4))
    k = 0
    while k < n:
        hold = int(rng.integers(1, 400))
        kind = rng.integers(0, 4)
        level = rng.normal(0.0, [0.3, 1.5, 0.3, 1.5])
        if kind == 0:
            level[:] = 0.0
        elif kind == 1:
            level[1] = level[3] = rng.normal(0.0, 1e-10)
        cmds[k:k + hold] = level
        k += hold
    return cmds


@pytest.mark.parametrize("seed", range(6))
def test_plant_matches_reference(seed: int) -> None:
    rng = np.random.default_rng(seed)
    obj = ObjectParams()
    lim = (RobotLimits(), RobotLimits(lag=0.0) if seed % 2 else RobotLimits(max_speed=0.2, lag=0.08))
    poses = ((0.0, 0.0, float(rng.normal())), (obj.length - 0.05, 0.02, float(rng.uniform(-3, 3))))
    dt = 0.001 if seed < 4 else 0.002
    ref = Plant(obj, poses, dt, lim)
    s = fp.plant_state(obj, poses, dt, lim)
    assert fp.plant_contact(s) == fp.HELD
    assert _fields(s) == tuple(ref.read())
    steps = 0
    for cu0, cr0, cu1, cr1 in _commands(rng, 6000).tolist():
        code = fp.plant_step(s, cu0, cr0, cu1, cr1)
        try:
            state = ref.advance(cu0, cr0, cu1, cr1)
        except ContactLost as err:
            assert code == (fp.LOST if err.reason == "contact_lost" else fp.CRUSHED)
            break
        assert code == fp.HELD
        assert _fields(s) == tuple(state), steps
        steps += 1
    assert steps > 200


def test_hypot_is_cpythons() -> None:
    rng = np.random.default_rng(3)
    for scale in (1e-300, 1e-3, 1.0, 1e3, 1e300):
        a = rng.normal(size=2000) * scale
        b = rng.normal(size=2000) * scale * rng.uniform(0.0, 2.0, size=2000)
        for x, y in zip(a.tolist(), b.tolist(), strict=True):
            assert hypot(x, y) == math.hypot(x, y)
    for x, y in ((0.0, 0.0), (-0.0, 2.0), (5e-324, 5e-324), (math.inf, math.nan), (math.nan, 1.0)):
        h, ref = hypot(x, y), math.hypot(x, y)
        assert h == ref or (h != h and ref != ref)
