"""The compiled fault injection (`ltlcraft.sim.fast.faults`) against the reference `Injector`: the
same readings, stamps and wheel commands, bit for bit, for every fault kind and combinations, with
spins on and off, dropout windows, burst noise blocks refilled and quantisation ties."""
from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest

from ltlcraft.mission.product import synthesize
from ltlcraft.mission.spec import load_mission
from ltlcraft.sim import world
from ltlcraft.sim.backend import RunOptions, run
from ltlcraft.sim.faults import (
    Bias,
    Burst,
    Delay,
    Dropout,
    Fault,
    Injector,
    Lag,
    Quantise,
    Saturation,
    _round,
    parse_fault,
    resolve,
)

numba = pytest.importorskip("numba")

from ltlcraft.sim.fast import faults as ff  # noqa: E402

AGENTS = ("A", "B")
NOISE = (0.1, 0.01, 0.1)
DT = 0.001


def _bits(*xs: float) -> bytes:
    """The values' IEEE bits (so -0.0 differs from 0.0 and NaN equals itself)."""
    return struct.pack(f"<{len(xs)}d", *xs)


def _reading(rng: np.random.Generator, last: tuple[float, float, float]) -> tuple[float, float, float]:
    """A random walk of readings, now and then a quantisation tie, a signed zero or a value that
    rounds to zero from below."""
    e = rng.random()
    if e < 0.02:
        n = int(rng.integers(-40, 40))
        return (n + 0.5) * 0.25, (n + 0.5) * 0.5, (n + 0.5) * 0.1      # exact ties for steps 0.25 and 0.5
    if e < 0.03:
        return -0.0, -0.0, -0.0
    if e < 0.04:
        return -0.004, -0.001, -0.04
    f, tq, lat = last
    return (f + float(rng.normal(0.0, 0.05)) + 0.01 * (10.0 - f), 0.99 * tq + float(rng.normal(0.0, 0.01)),
            0.99 * lat + float(rng.normal(0.0, 0.05)))


def _command(rng: np.random.Generator) -> tuple[float, float]:
    e = rng.random()
    if e < 0.02:
        return -0.0, 0.0
    if e < 0.04:
        return 0.3, -0.75                   # exactly scale 0.5 times the nominal limits
    return float(rng.uniform(-1.0, 1.0)), float(rng.uniform(-3.0, 3.0))


def _same_state(inj: Injector, s: np.ndarray) -> None:
    assert _bits(*inj._held, inj._stamp) == _bits(s[ff.HELD_F], s[ff.HELD_TQ], s[ff.HELD_LAT], s[ff.STAMP])
    assert (inj._first, inj._used, len(inj._block)) == (bool(s[ff.FIRST]), s[ff.USED], s[ff.BLOCK_LEN])
    if len(inj._block):
        assert np.array_equal(inj._block, ff.part(s, "block"))
    clocks, onsets = ff.part(s, "clocks"), ff.part(s, "onsets")
    assert len(clocks) == len(inj._clocks)
    for c, clock in enumerate(inj._clocks):
        row = clocks[c]
        assert _bits(clock._until, clock._next) == _bits(row[ff.C_UNTIL], onsets[c, int(row[ff.C_AT])])
    ring = np.roll(ff.part(s, "fifo"), -int(s[ff.FIFO_HEAD]), axis=0)
    assert _bits(*np.ravel(list(inj._fifo))) == _bits(*ring.ravel())


def _drive(faults: Sequence[Fault], seed: int, steps: int = 8000, start: int = 0) -> list[dict[str, int]]:
    """Drive both robots' reference injectors and kernels with one random run (the kernels take
    over at tick `start`); every output equal in bits. Spins start and stop at random, and one
    lasts from tick 2000 to 6500 (more than a burst noise block). Per robot: how many ticks sensed a held
    reading, how many burst blocks the fast path drew, how many commands changed."""
    concrete = resolve(faults, AGENTS, seed)
    rng = np.random.default_rng(seed)
    refs = [Injector(concrete, a, dt=DT, noise=NOISE, seed=seed, index=i) for i, a in enumerate(AGENTS)]
    horizon = (steps - 1) * DT
    fast: list[np.ndarray] = []
    rngs: list[np.random.Generator] = []
    counts = [{"held": 0, "blocks": 0, "changed": 0} for _ in AGENTS]
    readings = [(10.0, 0.0, 0.0)] * 2
    toggled = False
    for k in range(steps):
        t = k * DT
        if k == start:
            fast = [ff.injector_state(inj, horizon) for inj in refs]
            rngs = [ff.noise_rng(inj) for inj in refs]
            for inj, state in zip(refs, fast, strict=True):
                _same_state(inj, state)
        if rng.random() < 1.0 / 700.0:
            toggled = not toggled
        spinning = toggled or 2000 <= k < 6500
        for i, inj in enumerate(refs):
            readings[i] = _reading(rng, readings[i])
            want, stamp = inj.sense(t, readings[i], spinning)
            u, r = _command(rng)
            act = inj.act((u, r))
            if k < start:
                continue
            state = fast[i]
            if ff.needs_block(state, spinning):
                assert ff.refill(state, rngs[i])
                counts[i]["blocks"] += 1
            got = ff.inject_sense(state, t, *readings[i], spinning)
            assert _bits(*got) == _bits(*want, stamp), (k, i)
            assert _bits(*ff.inject_act(state, u, r)) == _bits(*act), (k, i)
            counts[i]["held"] += stamp < t
            counts[i]["changed"] += act != (u, r)
    for inj, state in zip(refs, fast, strict=True):
        _same_state(inj, state)
    return counts


CASES: dict[str, list[Fault]] = {
    "bias_drawn_agent": [Bias()],
    "bias_B": [Bias(agent="B", force=0.3, torque=-0.02, lateral=0.1)],
    "dropout": [Dropout(rate=5.0, length=0.05)],
    "dropout_overlapping": [Dropout(rate=30.0, length=0.1)],
    "dropout_never": [Dropout(rate=0.0, length=0.1)],
    "two_dropouts_A": [Dropout(agent="A", rate=4.0, length=0.03), Dropout(rate=2.0, length=0.2)],
    "burst": [Burst(factor=3.0)],
    "quantise": [Quantise()],
    "quantise_ties": [Quantise(force=0.25, torque=0.5, lateral=0.0)],
    "saturation": [Saturation(scale=0.5)],
    "delay": [Delay(delay=0.01)],
    "delay_below_a_tick": [Delay(delay=0.0004)],
    "lag_only": [Lag(lag=0.2)],
    "dropout_burst_lag": [Dropout(rate=5.0, length=0.05), Burst(factor=2.5), Lag(lag=0.2)],
    "delay_saturation": [Saturation(agent="A", scale=0.5), Delay(agent="A", delay=0.02)],
    "bias_quantise": [Quantise(force=0.1, torque=0.01, lateral=0.1), Bias(force=0.3, torque=0.005)],
    "one_robot_each": [Saturation(agent="A", scale=0.7), Bias(agent="B"), Burst(agent="B")],
    "all": [Dropout(rate=5.0, length=0.05), Quantise(), Bias(agent="A"), Burst(factor=3.0), Bias(),
            Saturation(scale=0.6), Delay(delay=0.05), Delay(delay=0.02), Lag(lag=0.1)],
}


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("seed", [0, 1])
def test_injector_matches_reference(name: str, seed: int) -> None:
    faults = CASES[name]
    counts = _drive(faults, seed)
    kinds = {f.kind for f in faults}
    held = [c["held"] for c in counts]
    if kinds & {"dropout"} and name != "dropout_never":
        assert max(held) > 0                          # windows opened and readings were held
    else:
        assert held == [0, 0]
    if "burst" in kinds:
        assert max(c["blocks"] for c in counts) >= 2  # a block used up and refilled mid-run
    if kinds & {"saturation", "delay"} and name != "delay_below_a_tick":
        assert max(c["changed"] for c in counts) > 0


@pytest.mark.parametrize("start", [1, 3001, 7777])
def test_kernel_takes_over_mid_run(start: int) -> None:
    _drive(CASES["all"], 3, start=start)
    _drive(CASES["two_dropouts_A"], 4, start=start)


def test_round_step_is_pythons_round() -> None:
    rng = np.random.default_rng(7)
    steps = [0.1, 0.01, 0.25, 0.5, 1.0, 3.0, 1e-300, 0.0]
    ties = [(n + 0.5) * s for n in range(-50, 50) for s in (0.25, 0.5, 1.0)]
    small = [-0.0, 0.0, -0.04, 0.04, -0.05, 0.05, -0.5, 0.5, -1.5, 2.5, 1e300, -1e300, 2.0**53 + 1.0]
    values = ties + small + rng.normal(0.0, 20.0, 2000).tolist()
    for step in steps:
        for v in values:
            if step > 0 and not math.isfinite(v / step):
                continue                                  # the reference raises (OverflowError)
            assert _bits(ff.round_step(v, step)) == _bits(_round(v, step)), (v, step)


def test_dropout_past_the_horizon_is_refused() -> None:
    inj = Injector(resolve([Dropout(rate=50.0, length=0.01)], AGENTS, 0), "A", dt=DT, noise=NOISE, seed=0,
                   index=0)
    state = ff.injector_state(inj, 1.0)
    for k in range(1001):
        ff.inject_sense(state, k * DT, 1.0, 0.0, 0.0, False)
    with pytest.raises(ValueError, match="horizon"):
        ff.inject_sense(state, 2.0, 1.0, 0.0, 0.0, False)


class _Kernels:
    """An `Injector`'s stand-in for the reference loop: its kernels, burst blocks refilled as asked."""

    def __init__(self, inj: Injector, horizon: float) -> None:
        self.s, self.rng = ff.injector_state(inj, horizon), ff.noise_rng(inj)
        self.lag, self.active = inj.lag, inj.active
        self.blocks = 0

    def sense(self, t: float, reading: tuple[float, float, float], spinning: bool) -> tuple[tuple[float, ...], float]:
        if ff.needs_block(self.s, spinning):
            self.blocks += ff.refill(self.s, self.rng)
        f, tq, lat, stamp = ff.inject_sense(self.s, t, *reading, spinning)
        return (f, tq, lat), stamp

    def act(self, command: tuple[float, float]) -> tuple[float, float]:
        return ff.inject_act(self.s, *command)


def test_reference_loop_with_the_kernels_writes_the_same_trace(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The kernels wired where the reference loop calls its injectors (real readings and spins,
    every fault kind, lag included) give the same outcome and trace bytes. The trace prints 6
    decimals: the tests above are the bit-for-bit ones, this one checks the hand-over."""
    mission = load_mission(Path(__file__).resolve().parents[1] / "specs" / "paper.yaml")
    plans = synthesize(mission)
    seed, duration = 0, 60.0
    texts = ["dropout", "burst", "quantise", "bias", "delay", "saturation", "lag"]
    faults = resolve([parse_fault(t) for t in texts], [a.name for a in mission.agents], seed)
    ref = run(mission, plans, RunOptions(tmp_path / "ref.jsonl", seed=seed, duration=duration, faults=faults,
                                         engine="python"))
    dt = mission.simulation.dt
    horizon = math.floor(duration / dt + 1e-9) * dt          # the loop's last tick
    made: list[_Kernels] = []
    reference = world._injectors

    def kernels(*args: object) -> tuple[_Kernels, ...] | None:
        pair = reference(*args)
        if pair is None:
            return None
        made.extend(_Kernels(inj, horizon) for inj in pair)
        return tuple(made)

    monkeypatch.setattr(world, "_injectors", kernels)
    fast = run(mission, plans, RunOptions(tmp_path / "fast.jsonl", seed=seed, duration=duration, faults=faults,
                                          engine="python"))
    assert len(made) == 2 and min(k.blocks for k in made) >= 2     # spins long enough to refill
    assert fast == ref
    assert (tmp_path / "fast.jsonl").read_bytes() == (tmp_path / "ref.jsonl").read_bytes()
