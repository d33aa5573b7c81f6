"""Seeded fault injection: what a robot's sensors report and what its wheels do, made worse on purpose.

Each fault is a frozen dataclass with a pure transform. Sensor faults map one robot's reading
(axial force F, torque T, lateral force f_n) to the reading its controller sees; actuator faults
map the command (u, r) the controller asks for to the one the wheels execute. The world keeps the
little state some faults need (the last delivered reading, past commands, extra noise) in one
`Injector` per robot and calls the transforms every step; nothing here sees the other robot.

Kinds (`--fault KIND[:param=value,...]`):
- `bias`: a constant offset on one robot's readings (default 0.3 N on F: sim-notes §3's warning).
- `dropout`: samples go missing in bursts (Poisson onsets at `rate` per second, each `length` s);
  meanwhile the sensor holds its last value and that value's timestamp (the agent sees the age).
  Each robot has its own onset process (no common-mode failure), drawn onset by onset as the run
  advances, so the windows of a run do not depend on `--duration`.
- `burst`: while any robot spins, the sensor noise of both robots is `factor` times nominal
  (harder sync detection).
- `saturation`: one robot's wheels saturate at `scale` × the nominal actuator limits (uf_max, rf_max).
- `delay`: one robot's commands reach its wheels `delay` seconds late.
- `lag`: the wheels' first-order velocity lag is `lag` s instead of the robot's declared one (the
  agent still plans with the declared value: an unmodelled lag).
- `quantise`: readings are rounded to steps of (`force`, `torque`, `lateral`): a real ADC repeats
  values, so equal readings say nothing about staleness.

`agent` left unset means one robot drawn per run from the run's seed (bias, saturation, delay) or
both robots (dropout, burst, lag, quantise). Draws come from the stream `SeedSequence(seed, spawn_key=(2,))`, so
they are separate from the simulation's own noise and a run replays from its seed alone.
"""
from __future__ import annotations

import difflib
import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, fields, replace
from typing import ClassVar

import numpy as np

from ltlcraft.errors import LtlcraftError

FAULT_STREAM = 2

Reading = tuple[float, float, float]
Twist = tuple[float, float]


class FaultError(LtlcraftError):
    """A bad `--fault` request (unknown kind or parameter, out-of-range value): exit 2."""


@dataclass(frozen=True, slots=True)
class Bias:
    """Constant offset on one robot's F (N), T (N·m) and f_n (N) readings."""

    kind: ClassVar[str] = "bias"
    agent: str | None = None
    force: float = 0.3
    torque: float = 0.0
    lateral: float = 0.0

    def sense(self, reading: Reading, missing: bool, spinning: bool, held: Reading, noise: Reading) -> Reading:
        f, t, n = reading
        return f + self.force, t + self.torque, n + self.lateral


@dataclass(frozen=True, slots=True)
class Dropout:
    """Missing samples: Poisson onsets at `rate` per second, each lasting `length` s; the sensor
    holds its last delivered value meanwhile. `seed` fixes the windows (drawn per run)."""

    kind: ClassVar[str] = "dropout"
    agent: str | None = None
    rate: float = 0.5
    length: float = 0.1
    seed: int = 0

    def sense(self, reading: Reading, missing: bool, spinning: bool, held: Reading, noise: Reading) -> Reading:
        return held if missing else reading

    def clock(self, index: int) -> DropoutClock:
        """Robot `index`'s own onset process (independent of the other robot's)."""
        rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(index,)))
        return DropoutClock(rng, self.rate, self.length)


class DropoutClock:
    """One robot's dropout windows as a streaming Poisson process: exponential gaps between onsets,
    drawn only as time reaches them (so no horizon is needed); windows may overlap."""

    __slots__ = ("_rng", "_mean", "_length", "_next", "_until")

    def __init__(self, rng: np.random.Generator, rate: float, length: float) -> None:
        self._rng = rng
        self._mean = 1.0 / rate if rate > 0 else math.inf
        self._length = length
        self._next = float(rng.exponential(self._mean)) if rate > 0 else math.inf
        self._until = -math.inf

    def missing(self, t: float) -> bool:
        """Whether time t (non-decreasing over calls) falls inside a window."""
        while self._next <= t:
            self._until = max(self._until, self._next + self._length)
            self._next += float(self._rng.exponential(self._mean))
        return t < self._until


@dataclass(frozen=True, slots=True)
class Quantise:
    """Readings rounded to multiples of (`force` N, `torque` N·m, `lateral` N); 0 leaves a channel."""

    kind: ClassVar[str] = "quantise"
    agent: str | None = None
    force: float = 0.1
    torque: float = 0.01
    lateral: float = 0.1

    def sense(self, reading: Reading, missing: bool, spinning: bool, held: Reading, noise: Reading) -> Reading:
        f, t, n = reading
        return _round(f, self.force), _round(t, self.torque), _round(n, self.lateral)


def _round(value: float, step: float) -> float:
    return step * round(value / step) if step > 0 else value


@dataclass(frozen=True, slots=True)
class Burst:
    """Sensor noise × `factor` on both robots while any robot spins: the injector adds independent
    noise of σ·sqrt(factor² − 1), so the total has σ·factor."""

    kind: ClassVar[str] = "burst"
    agent: str | None = None
    factor: float = 3.0

    def sense(self, reading: Reading, missing: bool, spinning: bool, held: Reading, noise: Reading) -> Reading:
        if not spinning:
            return reading
        g = math.sqrt(self.factor**2 - 1.0)
        return reading[0] + g * noise[0], reading[1] + g * noise[1], reading[2] + g * noise[2]


@dataclass(frozen=True, slots=True)
class Saturation:
    """One robot's wheels saturate at `scale` × the nominal actuator limits (u ≤ uf_max, r ≤ rf_max)."""

    kind: ClassVar[str] = "saturation"
    agent: str | None = None
    scale: float = 0.5
    u_limit: float = 0.6
    r_limit: float = 1.5

    def act(self, command: Twist, past: Twist) -> Twist:
        u_max, r_max = self.scale * self.u_limit, self.scale * self.r_limit
        u, r = command
        return max(-u_max, min(u_max, u)), max(-r_max, min(r_max, r))


@dataclass(frozen=True, slots=True)
class Delay:
    """One robot's commands reach its wheels `delay` seconds late (zero command before that)."""

    kind: ClassVar[str] = "delay"
    agent: str | None = None
    delay: float = 0.01

    def act(self, command: Twist, past: Twist) -> Twist:
        return past


@dataclass(frozen=True, slots=True)
class Lag:
    """The wheels' velocity lag is `lag` s (the world builds the robot's actuator with it)."""

    kind: ClassVar[str] = "lag"
    agent: str | None = None
    lag: float = 0.1


Fault = Bias | Dropout | Burst | Saturation | Delay | Lag | Quantise
SensorFault = Bias | Dropout | Burst | Quantise
ActuatorFault = Saturation | Delay
KINDS: dict[str, type] = {c.kind: c for c in (Bias, Dropout, Burst, Saturation, Delay, Lag, Quantise)}
# Sensor faults apply in this order: a held sample holds the biased, noisy, quantised value it last delivered.
_SENSOR_ORDER = ("bias", "burst", "quantise", "dropout")
# Per-run drawn fields are not user parameters.
_DRAWN = frozenset({"seed", "u_limit", "r_limit"})


def _check(fault: Fault) -> Fault:
    bad: str | None = None
    values = {f.name: getattr(fault, f.name) for f in fields(fault) if f.name != "agent"}
    if any(isinstance(v, float) and not math.isfinite(v) for v in values.values()):
        bad = "parameters must be finite"
    elif isinstance(fault, Dropout) and (fault.rate < 0 or fault.length <= 0):
        bad = "rate must be >= 0 and length > 0"
    elif isinstance(fault, Burst) and fault.factor < 1:
        bad = "factor must be >= 1"
    elif isinstance(fault, Saturation) and not 0 < fault.scale <= 1:
        bad = "scale must be in (0, 1]"
    elif isinstance(fault, Delay) and not 0 <= fault.delay <= 2.0:
        bad = "delay must be in [0, 2] s"
    elif isinstance(fault, Lag) and not 0 <= fault.lag <= 2.0:
        bad = "lag must be in [0, 2] s"
    elif isinstance(fault, Quantise) and min(fault.force, fault.torque, fault.lateral) < 0:
        bad = "steps must be >= 0"
    if bad:
        raise FaultError(f"--fault {fault.kind}: {bad}")
    return fault


def parse_fault(text: str) -> Fault:
    """Parse `KIND` or `KIND:param=value,...` (e.g. `bias:agent=A,force=0.2`) into a checked fault."""
    kind, _, rest = text.partition(":")
    kind = kind.strip()
    cls = KINDS.get(kind)
    if cls is None:
        close = difflib.get_close_matches(kind, KINDS, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise FaultError(f"--fault: unknown kind {kind!r}{hint}; kinds: {', '.join(KINDS)}")
    params = [f.name for f in fields(cls) if f.name not in _DRAWN]
    values: dict[str, object] = {}
    for item in filter(None, (p.strip() for p in rest.split(","))):
        name, eq, value = item.partition("=")
        name = name.strip()
        if not eq or name not in params:
            raise FaultError(f"--fault {text!r}: {kind} takes {', '.join(p + '=' for p in params)} "
                             f"(got {item!r})")
        if name == "agent":
            values[name] = value.strip() or None
            continue
        try:
            values[name] = float(value)
        except ValueError:
            raise FaultError(f"--fault {text!r}: {name} must be a number (got {value!r})") from None
    return _check(cls(**values))


def describe(fault: Fault) -> dict[str, object]:
    """JSON-ready record of a fault and its parameters (as resolved for a run)."""
    return {"kind": fault.kind, **{f.name: getattr(fault, f.name) for f in fields(fault)}}


def resolve(faults: Sequence[Fault], agents: Sequence[str], seed: int, *,
            u_limit: float = 0.6, r_limit: float = 1.5) -> tuple[Fault, ...]:
    """The run's concrete faults: unset one-robot targets drawn from `seed`, dropout windows seeded,
    saturation limits taken from the mission's nominal ones. Raises FaultError for an unknown agent."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(FAULT_STREAM,)))
    out: list[Fault] = []
    for fault in faults:
        if fault.agent is not None and fault.agent not in agents:
            raise FaultError(f"--fault {fault.kind}: unknown agent {fault.agent!r}; agents: {', '.join(agents)}")
        pick = agents[int(rng.integers(len(agents)))]
        if isinstance(fault, (Bias, Saturation, Delay)) and fault.agent is None:
            fault = replace(fault, agent=pick)
        if isinstance(fault, Dropout):
            fault = replace(fault, seed=int(rng.integers(2**32)))
        if isinstance(fault, Saturation):
            fault = replace(fault, u_limit=u_limit, r_limit=r_limit)
        out.append(fault)
    return tuple(out)


class Injector:
    """One robot's faults with the state they need; `sense` and `act` are called once per step.
    `lag` is the wheels' lag a `lag` fault imposes on this robot (None: the declared one)."""

    def __init__(self, faults: Sequence[Fault], agent: str, *, dt: float, noise: Reading, seed: int,
                 index: int) -> None:
        mine = [f for f in faults if f.agent in (None, agent)]
        self.sensor: list[SensorFault] = sorted((f for f in mine if isinstance(f, (Bias, Dropout, Burst, Quantise))),
                                                key=lambda f: _SENSOR_ORDER.index(f.kind))
        # A delayed command is what then saturates: delay first.
        self.actuator: list[ActuatorFault] = sorted((f for f in mine if isinstance(f, (Saturation, Delay))),
                                                    key=lambda f: f.kind != "delay")
        self.active = bool(mine)
        self.lag = max((f.lag for f in mine if isinstance(f, Lag)), default=None)
        self._noise = noise
        self._rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(FAULT_STREAM, index + 1)))
        self._block = np.empty((0, 3))
        self._used = 0
        self._held: Reading = (0.0, 0.0, 0.0)
        self._stamp = 0.0
        self._first = True
        self._clocks = [f.clock(index) for f in self.sensor if isinstance(f, Dropout)]
        self._noisy = any(isinstance(f, Burst) for f in self.sensor)
        lag = max((round(f.delay / dt) for f in self.actuator if isinstance(f, Delay)), default=0)
        self._fifo: deque[Twist] = deque([(0.0, 0.0)] * lag)
        self._delayed = lag > 0

    def _missing(self, t: float) -> bool:
        return any([c.missing(t) for c in self._clocks])   # every clock advances (a list, not a short circuit)

    def _draw(self) -> Reading:
        if self._used == len(self._block):
            self._block = self._rng.standard_normal((4096, 3)) * self._noise
            self._used = 0
        row = self._block[self._used]
        self._used += 1
        return float(row[0]), float(row[1]), float(row[2])

    def sense(self, t: float, reading: Reading, spinning: bool) -> tuple[Reading, float]:
        """The reading this robot's controller sees at time t (`spinning`: any robot spins) and
        the time that reading was taken (earlier than t while a dropout holds it)."""
        if not self.sensor:
            return reading, t
        missing = not self._first and self._missing(t)
        noise = self._draw() if spinning and self._noisy else (0.0, 0.0, 0.0)
        for fault in self.sensor:
            reading = fault.sense(reading, missing, spinning, self._held, noise)
        if not missing:
            self._stamp = t
        self._held, self._first = reading, False
        return reading, self._stamp

    def act(self, command: Twist) -> Twist:
        """The command this robot's wheels execute for the one its controller gave."""
        past = command
        if self._delayed:
            self._fifo.append(command)
            past = self._fifo.popleft()
        for fault in self.actuator:
            command = fault.act(command, past)
        return command
