"""One robot's fault injection (`ltlcraft.sim.faults.Injector`) compiled: `sense` and `act`, the
same transforms in the same order as the reference (so the same bits).

An injector is a tuple of float64 arrays (indexed by `STATE`, `SENSOR`, ...):
- `STATE`: the variables (the held reading, its stamp, whether a reading was delivered yet, the
  burst-noise row in use, the delay ring's head), then the constants (whether a burst fault is on,
  the nominal sensor noise σ the burst blocks are scaled by).
- `SENSOR`: the sensor faults in the reference's order of application (`Injector.sensor`), one row
  each: the kind (`BIAS`, `BURST`, `QUANTISE`, `DROPOUT`) and its constants (the offsets, the
  extra-noise gain sqrt(factor² − 1), the steps).
- `CLOCKS` and `ONSETS`: each dropout's onset process (`DropoutClock`) as its onsets drawn up to
  the run's horizon (one row of `ONSETS` each, padded with inf) and a row of `CLOCKS`: the next
  onset's index, the end of the windows so far, the window length, how many onsets were drawn.
- `BLOCK`: the burst noise block in hand (`Injector._block`: BURST_BLOCK rows of σ-scaled normals).
- `ACTUATOR`: the actuator faults in order (`Injector.actuator`): `DELAY`, or `SATURATION` with
  its limits scale·u_limit, scale·r_limit.
- `FIFO`: a delay's commands in flight (`Injector._fifo`) as a ring, oldest at the head.

Random draws stay in Python, from copies of the reference's generators, with the reference's calls
in its order, so the kernels see the reference's numbers. Dropout onsets do not depend on the run
(each clock's own stream, drawn onset by onset as time reaches them), so `injector_state` draws
them all up to the horizon at once (a few per simulated second). Burst noise is drawn only while
a robot spins, which the run decides: precomputing it for the horizon would cost 3 normals a tick
of the whole run, mostly unused, so the noise is drawn a block at a time as the reference does
it: `needs_block` says (in compiled code, before the tick) that this tick's reading would start a
new block, and the caller leaves compiled code and draws it with `refill`.

Python's `round` of a float (`Quantise`) is half to even and returns an int (no signed zero):
`round_step` is `np.rint` with -0.0 made 0.0. Readings are finite (the reference raises on an
infinite or NaN quotient; the kernel does not check).
"""
from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np

from ltlcraft.sim.fast.jit import njit
from ltlcraft.sim.fast.pymath import pmax, pmin
from ltlcraft.sim.faults import _SENSOR_ORDER, Bias, Burst, Delay, Injector, Quantise, Saturation

# the injector's arrays
STATE, SENSOR, CLOCKS, ONSETS, BLOCK, ACTUATOR, FIFO = range(7)
# STATE: variables, then constants
HELD_F, HELD_TQ, HELD_LAT, STAMP, FIRST, USED, BLOCK_LEN, FIFO_AT = range(8)
NOISY, SIGMA_F, SIGMA_TQ, SIGMA_LAT = range(8, 12)
SIZE = 12
# SENSOR rows: the kind (its rank in the reference's order), then up to three constants
BIAS, BURST, QUANTISE, DROPOUT = (_SENSOR_ORDER.index(k) for k in ("bias", "burst", "quantise", "dropout"))
SENSOR_ROW = 4
# CLOCKS rows
C_AT, C_UNTIL, C_LENGTH, C_COUNT = range(4)
CLOCK_ROW = 4
# ACTUATOR rows: the kind, then a saturation's limits
DELAY, SATURATION = range(2)
ACTUATOR_ROW = 3
#: Rows of one burst noise block (`Injector._draw` draws (4096, 3) normals at a time).
BURST_BLOCK = 4096


def injector_state(inj: Injector, horizon: float) -> tuple[np.ndarray, ...]:
    """The kernel arrays equal to a reference `Injector`'s current state, its dropout onsets drawn
    (from copies of its clocks' generators) until one lies beyond `horizon`, the last time `sense`
    will be called with (the run's last tick, n_steps·dt)."""
    s = np.zeros(SIZE)
    s[HELD_F], s[HELD_TQ], s[HELD_LAT] = inj._held
    s[STAMP], s[FIRST], s[USED], s[BLOCK_LEN] = inj._stamp, inj._first, inj._used, len(inj._block)
    s[NOISY] = inj._noisy
    s[SIGMA_F], s[SIGMA_TQ], s[SIGMA_LAT] = inj._noise
    sensor = np.zeros((len(inj.sensor), SENSOR_ROW))
    for row, fault in zip(sensor, inj.sensor, strict=True):
        row[0] = _SENSOR_ORDER.index(fault.kind)
        if isinstance(fault, (Bias, Quantise)):
            row[1:] = fault.force, fault.torque, fault.lateral
        elif isinstance(fault, Burst):
            row[1] = math.sqrt(fault.factor**2 - 1.0)              # as `Burst.sense` computes it
    onsets = [_onsets(c, horizon) for c in inj._clocks]
    clocks = np.zeros((len(onsets), CLOCK_ROW))
    ons = np.full((len(onsets), max(map(len, onsets), default=1)), math.inf)
    for c, (clock, drawn) in enumerate(zip(inj._clocks, onsets, strict=True)):
        clocks[c] = 0.0, clock._until, clock._length, len(drawn)
        ons[c, :len(drawn)] = drawn
    block = np.zeros((BURST_BLOCK, 3))
    block[:len(inj._block)] = inj._block
    actuator = np.zeros((len(inj.actuator), ACTUATOR_ROW))
    for row, act in zip(actuator, inj.actuator, strict=True):
        if isinstance(act, Saturation):
            row[:] = SATURATION, act.scale * act.u_limit, act.scale * act.r_limit   # as `Saturation.act`
        else:
            assert isinstance(act, Delay)
            row[0] = DELAY
    fifo = np.array(list(inj._fifo), dtype=np.float64).reshape(-1, 2)
    return s, sensor, clocks, ons, block, actuator, fifo


def _onsets(clock: Any, horizon: float) -> list[float]:
    """A `DropoutClock`'s next onset and the ones after it, drawn as `missing` draws them, until
    one lies beyond `horizon` (its own generator is left alone: a copy draws)."""
    rng = copy.deepcopy(clock._rng)
    nxt: float = clock._next
    out = [nxt]
    while nxt <= horizon:
        nxt += float(rng.exponential(clock._mean))
        out.append(nxt)
    return out


def noise_rng(inj: Injector) -> np.random.Generator:
    """A copy of the injector's burst-noise generator as it stands (the fast path draws from it
    with `refill`, leaving the reference's own alone)."""
    return copy.deepcopy(inj._rng)


def refill(inj: tuple[np.ndarray, ...], rng: np.random.Generator) -> bool:
    """Draw the next burst noise block from `rng` (`noise_rng`'s copy) as `Injector._draw` does, if
    the block in hand is used up and the injector has a burst fault; whether it drew. Drawing
    before the tick that needs it changes nothing: the generator is the fast path's own."""
    s = inj[STATE]
    if not s[NOISY] or s[USED] < s[BLOCK_LEN]:
        return False
    inj[BLOCK][:] = rng.standard_normal((BURST_BLOCK, 3)) * s[SIGMA_F:SIGMA_LAT + 1]
    s[USED], s[BLOCK_LEN] = 0.0, BURST_BLOCK
    return True


@njit
def needs_block(inj: tuple[np.ndarray, ...], spinning: bool) -> bool:
    """Whether `inject_sense` at this tick would draw burst noise beyond the block in hand (the
    caller must `refill` first)."""
    s = inj[STATE]
    return spinning and s[NOISY] != 0.0 and s[USED] >= s[BLOCK_LEN]


@njit
def round_step(value: float, step: float) -> float:
    """`ltlcraft.sim.faults._round`: `step * round(value / step)` (Python's round: half to even, an
    int, so a zero is +0.0), or `value` when `step` is 0."""
    if step > 0.0:
        q = np.rint(value / step)
        if q == 0.0:
            q = 0.0
        return step * q
    return value


@njit
def _missing(clocks: np.ndarray, onsets: np.ndarray, t: float) -> bool:
    """`Injector._missing`: every clock advances to t (`DropoutClock.missing`), then whether any
    window holds t."""
    missing = False
    for c in range(clocks.shape[0]):
        row = clocks[c]
        at, until, length, count = int(row[C_AT]), row[C_UNTIL], row[C_LENGTH], int(row[C_COUNT])
        while at < count and onsets[c, at] <= t:
            until = pmax(until, onsets[c, at] + length)
            at += 1
        if at >= count:
            raise ValueError("dropout onsets drawn up to a horizon before t")
        row[C_AT], row[C_UNTIL] = at, until
        missing = missing or t < until
    return missing


@njit
def inject_sense(inj: tuple[np.ndarray, ...], t: float, f: float, tq: float, lat: float,
                 spinning: bool) -> tuple[float, float, float, float]:
    """`Injector.sense`: the reading (f, tq, lat) this robot's controller sees at t (`spinning`:
    any robot spins) and the time it was taken. Call `needs_block` (and `refill`) first."""
    s, sensor = inj[STATE], inj[SENSOR]
    if sensor.shape[0] == 0:
        return f, tq, lat, t
    missing = s[FIRST] == 0.0 and _missing(inj[CLOCKS], inj[ONSETS], t)
    nf = nt = nl = 0.0
    if spinning and s[NOISY] != 0.0:
        used = int(s[USED])
        if used >= s[BLOCK_LEN]:
            raise ValueError("burst noise block used up: refill before sensing")
        block = inj[BLOCK]
        nf, nt, nl = block[used, 0], block[used, 1], block[used, 2]
        s[USED] = used + 1
    for i in range(sensor.shape[0]):
        row = sensor[i]
        kind = row[0]
        if kind == BIAS:
            f, tq, lat = f + row[1], tq + row[2], lat + row[3]
        elif kind == BURST:
            if spinning:
                g = row[1]
                f, tq, lat = f + g * nf, tq + g * nt, lat + g * nl
        elif kind == QUANTISE:
            f, tq, lat = round_step(f, row[1]), round_step(tq, row[2]), round_step(lat, row[3])
        elif missing:
            f, tq, lat = s[HELD_F], s[HELD_TQ], s[HELD_LAT]
    if not missing:
        s[STAMP] = t
    s[HELD_F], s[HELD_TQ], s[HELD_LAT], s[FIRST] = f, tq, lat, 0.0
    return f, tq, lat, s[STAMP]


@njit
def inject_act(inj: tuple[np.ndarray, ...], u: float, r: float) -> tuple[float, float]:
    """`Injector.act`: the command (u, r) this robot's wheels execute for the one its controller gave."""
    s, fifo, actuator = inj[STATE], inj[FIFO], inj[ACTUATOR]
    pu, pr = u, r
    n = fifo.shape[0]
    if n > 0:
        at = int(s[FIFO_AT])
        pu, pr = fifo[at, 0], fifo[at, 1]
        fifo[at, 0], fifo[at, 1] = u, r
        s[FIFO_AT] = (at + 1) % n
    for i in range(actuator.shape[0]):
        row = actuator[i]
        if row[0] == DELAY:
            u, r = pu, pr
        else:
            u_max, r_max = row[1], row[2]
            u, r = pmax(-u_max, pmin(u_max, u)), pmax(-r_max, pmin(r_max, r))
    return u, r
