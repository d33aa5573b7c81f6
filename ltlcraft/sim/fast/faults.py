"""One robot's fault injection (`ltlcraft.sim.faults.Injector`) compiled: `sense` and `act`, the
same transforms in the same order as the reference (so the same bits).

State: one float64 vector per injector. First the variables (the held reading, its stamp, whether
a reading was delivered yet, the burst-noise row in use, the delay ring's head), the constants
(whether a burst fault is on, the nominal sensor noise σ its blocks are scaled by) and where the
tables after them lie (at `*_AT` each one's offset, then at `+ ROWS` its rows and at `+ WIDTH` its
row width); then the tables (`part(s, name)` views one):
- `sensor`: the sensor faults in the reference's order of application (`Injector.sensor`), one row
  each: the kind (`BIAS`, `BURST`, `QUANTISE`, `DROPOUT`) and its constants (the offsets, the
  extra-noise gain sqrt(factor² − 1), the steps).
- `clocks` and `onsets`: each dropout's onset process (`DropoutClock`) as its onsets drawn up to
  the run's horizon (a row of `onsets`, padded with inf) and a row of `clocks`: the next onset's
  index, the end of the windows so far (variables), the window length, how many onsets were drawn.
- `block`: the burst noise block in hand (`Injector._block`: BURST_BLOCK rows of σ-scaled normals;
  no rows without a burst fault).
- `actuator`: the actuator faults in order (`Injector.actuator`): `DELAY`, or `SATURATION` with
  its limits scale·u_limit, scale·r_limit.
- `fifo`: a delay's commands in flight (`Injector._fifo`) as a ring, the oldest at `FIFO_HEAD`.
One vector rather than one array per table: numba counts references of every array a call passes,
which cost 45-75 ns a call with seven arrays against 4-14 ns with one (CPU time, njit loop).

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

import numpy as np

from ltlcraft.sim.fast.jit import njit
from ltlcraft.sim.fast.pymath import pmax, pmin
from ltlcraft.sim.faults import _SENSOR_ORDER, Bias, Burst, Delay, DropoutClock, Injector, Quantise, Saturation

# variables
HELD_F, HELD_TQ, HELD_LAT, STAMP, FIRST, USED, BLOCK_LEN, FIFO_HEAD = range(8)
# constants, then the tables' rows and offsets
NOISY, SIGMA_F, SIGMA_TQ, SIGMA_LAT = range(8, 12)
SENSOR_AT, CLOCKS_AT, ONSETS_AT, BLOCK_AT, ACTUATOR_AT, FIFO_AT = range(12, 30, 3)
ROWS, WIDTH = 1, 2
HEAD = 30
TABLES = {"sensor": SENSOR_AT, "clocks": CLOCKS_AT, "onsets": ONSETS_AT, "block": BLOCK_AT,
          "actuator": ACTUATOR_AT, "fifo": FIFO_AT}
# a sensor row: the kind (its rank in the reference's order), then up to three constants
BIAS, BURST, QUANTISE, DROPOUT = (_SENSOR_ORDER.index(k) for k in ("bias", "burst", "quantise", "dropout"))
SENSOR_ROW = 4
# a clock row
C_AT, C_UNTIL, C_LENGTH, C_COUNT = range(4)
CLOCK_ROW = 4
# an actuator row: the kind, then a saturation's limits
DELAY, SATURATION = range(2)
ACTUATOR_ROW = 3
#: Rows of one burst noise block (`Injector._draw` draws (4096, 3) normals at a time).
BURST_BLOCK = 4096


def part(s: np.ndarray, name: str) -> np.ndarray:
    """A view of one table of an injector's vector (`sensor`, `clocks`, `onsets`, `block`,
    `actuator`, `fifo`), one row per entry."""
    at = TABLES[name]
    start, rows, width = int(s[at]), int(s[at + ROWS]), int(s[at + WIDTH])
    return s[start:start + rows * width].reshape(rows, width)


def injector_state(inj: Injector, horizon: float) -> np.ndarray:
    """The kernel vector equal to a reference `Injector`'s current state, its dropout onsets drawn
    (from copies of its clocks' generators) until one lies beyond `horizon`, the last time `sense`
    will be called with (the run's last tick, n_steps·dt)."""
    sensor = np.zeros((len(inj.sensor), SENSOR_ROW))
    for row, fault in zip(sensor, inj.sensor, strict=True):
        row[0] = _SENSOR_ORDER.index(fault.kind)
        if isinstance(fault, (Bias, Quantise)):
            row[1:] = fault.force, fault.torque, fault.lateral
        elif isinstance(fault, Burst):
            row[1] = math.sqrt(fault.factor**2 - 1.0)              # as `Burst.sense` computes it
    drawn = [_onsets(c, horizon) for c in inj._clocks]
    clocks = np.zeros((len(drawn), CLOCK_ROW))
    onsets = np.full((len(drawn), max(map(len, drawn), default=0)), math.inf)
    for c, (clock, times) in enumerate(zip(inj._clocks, drawn, strict=True)):
        clocks[c] = 0.0, clock._until, clock._length, len(times)
        onsets[c, :len(times)] = times
    block = np.zeros((BURST_BLOCK if inj._noisy else 0, 3))
    block[:len(inj._block)] = inj._block
    actuator = np.zeros((len(inj.actuator), ACTUATOR_ROW))
    for row, act in zip(actuator, inj.actuator, strict=True):
        if isinstance(act, Saturation):
            row[:] = SATURATION, act.scale * act.u_limit, act.scale * act.r_limit   # as `Saturation.act`
        else:
            assert isinstance(act, Delay)
            row[0] = DELAY
    fifo = np.array(list(inj._fifo), dtype=np.float64).reshape(-1, 2)
    head = np.zeros(HEAD)
    head[HELD_F], head[HELD_TQ], head[HELD_LAT] = inj._held
    head[STAMP], head[FIRST], head[USED], head[BLOCK_LEN] = inj._stamp, inj._first, inj._used, len(inj._block)
    head[NOISY] = inj._noisy
    head[SIGMA_F], head[SIGMA_TQ], head[SIGMA_LAT] = inj._noise
    tables = (sensor, clocks, onsets, block, actuator, fifo)
    start = HEAD
    for at, table in zip(TABLES.values(), tables, strict=True):
        head[at], head[at + ROWS], head[at + WIDTH] = start, *table.shape
        start += table.size
    return np.concatenate([head, *(t.ravel() for t in tables)])


def _onsets(clock: DropoutClock, horizon: float) -> list[float]:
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


def refill(s: np.ndarray, rng: np.random.Generator) -> bool:
    """Draw the next burst noise block from `rng` (`noise_rng`'s copy) as `Injector._draw` does, if
    the block in hand is used up and the injector has a burst fault; whether it drew. Drawing
    before the tick that needs it changes nothing: the generator is the fast path's own."""
    if not s[NOISY] or s[USED] < s[BLOCK_LEN]:
        return False
    part(s, "block")[:] = rng.standard_normal((BURST_BLOCK, 3)) * s[SIGMA_F:SIGMA_LAT + 1]
    s[USED], s[BLOCK_LEN] = 0.0, BURST_BLOCK
    return True


@njit
def needs_block(s: np.ndarray, spinning: bool) -> bool:
    """Whether `inject_sense` at this tick would draw burst noise beyond the block in hand (the
    caller must `refill` first)."""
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
def _missing(s: np.ndarray, t: float) -> bool:
    """`Injector._missing`: every clock advances to t (`DropoutClock.missing`), then whether any
    window holds t."""
    missing = False
    clocks, onsets, width = int(s[CLOCKS_AT]), int(s[ONSETS_AT]), int(s[ONSETS_AT + WIDTH])
    for c in range(int(s[CLOCKS_AT + ROWS])):
        row, times = clocks + CLOCK_ROW * c, onsets + width * c
        at, count = int(s[row + C_AT]), int(s[row + C_COUNT])
        until, length = s[row + C_UNTIL], s[row + C_LENGTH]
        while at < count and s[times + at] <= t:
            until = pmax(until, s[times + at] + length)
            at += 1
        if at >= count:
            raise ValueError("dropout onsets drawn up to a horizon before t")
        s[row + C_AT], s[row + C_UNTIL] = at, until
        missing = missing or t < until
    return missing


@njit
def inject_sense(s: np.ndarray, t: float, f: float, tq: float, lat: float,
                 spinning: bool) -> tuple[float, float, float, float]:
    """`Injector.sense`: the reading (f, tq, lat) this robot's controller sees at t (`spinning`:
    any robot spins) and the time it was taken. Call `needs_block` (and `refill`) first."""
    n = int(s[SENSOR_AT + ROWS])
    if n == 0:
        return f, tq, lat, t
    missing = s[FIRST] == 0.0 and _missing(s, t)
    nf = nt = nl = 0.0
    if spinning and s[NOISY] != 0.0:
        used = int(s[USED])
        if used >= s[BLOCK_LEN]:
            raise ValueError("burst noise block used up: refill before sensing")
        j = int(s[BLOCK_AT]) + 3 * used
        nf, nt, nl = s[j], s[j + 1], s[j + 2]
        s[USED] = used + 1
    for i in range(n):
        j = int(s[SENSOR_AT]) + SENSOR_ROW * i
        kind = s[j]
        if kind == BIAS:
            f, tq, lat = f + s[j + 1], tq + s[j + 2], lat + s[j + 3]
        elif kind == BURST:
            if spinning:
                g = s[j + 1]
                f, tq, lat = f + g * nf, tq + g * nt, lat + g * nl
        elif kind == QUANTISE:
            f, tq, lat = round_step(f, s[j + 1]), round_step(tq, s[j + 2]), round_step(lat, s[j + 3])
        elif missing:                           # DROPOUT: the held reading
            f, tq, lat = s[HELD_F], s[HELD_TQ], s[HELD_LAT]
    if not missing:
        s[STAMP] = t
    s[HELD_F], s[HELD_TQ], s[HELD_LAT], s[FIRST] = f, tq, lat, 0.0
    return f, tq, lat, s[STAMP]


@njit
def inject_act(s: np.ndarray, u: float, r: float) -> tuple[float, float]:
    """`Injector.act`: the command (u, r) this robot's wheels execute for the one its controller gave."""
    pu, pr = u, r
    n = int(s[FIFO_AT + ROWS])
    if n > 0:
        head = int(s[FIFO_HEAD])
        j = int(s[FIFO_AT]) + 2 * head
        pu, pr = s[j], s[j + 1]
        s[j], s[j + 1] = u, r
        s[FIFO_HEAD] = (head + 1) % n
    for i in range(int(s[ACTUATOR_AT + ROWS])):
        j = int(s[ACTUATOR_AT]) + ACTUATOR_ROW * i
        if s[j] == DELAY:
            u, r = pu, pr
        else:
            u_max, r_max = s[j + 1], s[j + 2]
            u, r = pmax(-u_max, pmin(u_max, u)), pmax(-r_max, pmin(r_max, r))
    return u, r
