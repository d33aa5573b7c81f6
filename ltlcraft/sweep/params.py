"""`--vary KEY=LOW:HIGH` ranges, per-run seeds, and overrides applied to a Mission along dotted paths.

Run i of a sweep with seed S gets the seed `run_seed(S, i)` (numpy `SeedSequence(S).spawn`, so it
does not depend on the number of runs). Everything random about run i — the simulation's own
noise, its parameter draws and its fault draws — comes from that one integer, each from its own
stream, so a run can be replayed alone from its seed.
"""
from __future__ import annotations

import difflib
import functools
import math
import typing
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, fields, is_dataclass, replace
from typing import Any

import numpy as np

from ltlcraft.errors import LtlcraftError
from ltlcraft.mission.model import Mission

# Streams spawned from a run's seed; the simulation itself is seeded with the run seed directly.
PARAM_STREAM = 1
FAULT_STREAM = 2

# Fields a sweep sets itself (per run, or through --duration/--cycles), never drawn.
_RESERVED = frozenset({"simulation.seed", "version"})
# Keys that are not fields: a factor applied to the base mission's values of several fields.
SCALES = {"simulation.noise.scale": ("simulation.noise.force", "simulation.noise.torque",
                                     "simulation.noise.lateral")}


class SweepError(LtlcraftError):
    """A bad sweep request (unknown key, empty range, bad fault): a usage error, exit 2."""


@dataclass(frozen=True, slots=True)
class Range:
    """One varied parameter: its dotted path in the Mission and the uniform range [low, high]."""

    key: str
    low: float
    high: float
    integer: bool = False

    def draw(self, rng: np.random.Generator) -> float | int:
        """One value drawn uniformly from [low, high] (an integer one when `integer`)."""
        if self.integer:
            return int(rng.integers(int(self.low), int(self.high) + 1))
        return float(rng.uniform(self.low, self.high))

    def __str__(self) -> str:
        return f"{self.key}={_num(self.low)}:{_num(self.high)}"


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else repr(float(x))


def _numeric_leaves(cls: type, prefix: str = "") -> Iterator[tuple[str, type]]:
    """(dotted path, float or int) for every numeric field reachable through nested dataclasses."""
    hints = typing.get_type_hints(cls, vars(__import__(cls.__module__, fromlist=["_"])))
    for f in fields(cls):
        tp = hints[f.name]
        path = f"{prefix}{f.name}"
        if isinstance(tp, type) and is_dataclass(tp):
            yield from _numeric_leaves(tp, path + ".")
        elif tp in (float, int) and path not in _RESERVED:
            yield path, tp


def tunable_keys() -> dict[str, type]:
    """Every key `--vary` accepts, mapped to its type (float or int); SCALES keys are factors."""
    return dict(_tunable_keys())


@functools.cache
def _tunable_keys() -> tuple[tuple[str, type], ...]:
    """`tunable_keys` once per process: walking Mission's type hints costs ~4 ms, once per run."""
    return (*_numeric_leaves(Mission), *((k, float) for k in SCALES))


def _unknown(key: str, known: Sequence[str]) -> SweepError:
    close = difflib.get_close_matches(key, known, n=1, cutoff=0.5)
    if not close:  # a bare field name such as "stiffness" still finds "object.stiffness"
        close = [k for k in known if k.rsplit(".", 1)[-1] == key.rsplit(".", 1)[-1]][:1]
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return SweepError(f"--vary: unknown parameter {key!r}{hint}; "
                      f"run 'ltlcraft sweep --list-keys' to see them all")


def parse_vary(text: str) -> Range:
    """Parse `KEY=LOW:HIGH` (or `KEY=VALUE` for a fixed override) into a validated Range."""
    key, eq, rng = text.partition("=")
    key = key.strip()
    if not eq or not key:
        raise SweepError(f"--vary {text!r}: expected KEY=LOW:HIGH, e.g. object.stiffness=150:350")
    known = tunable_keys()
    if key not in known:
        raise _unknown(key, sorted(known))
    low_s, colon, high_s = rng.partition(":")
    try:
        low = float(low_s)
        high = float(high_s) if colon else low
    except ValueError:
        raise SweepError(f"--vary {text!r}: LOW and HIGH must be numbers") from None
    if not (math.isfinite(low) and math.isfinite(high)):
        raise SweepError(f"--vary {text!r}: the range must be finite")
    if low > high:
        raise SweepError(f"--vary {text!r}: LOW ({_num(low)}) is above HIGH ({_num(high)})")
    if low < 0:
        raise SweepError(f"--vary {text!r}: {key} cannot be negative")
    integer = known[key] is int
    if integer and not (low.is_integer() and high.is_integer()):
        raise SweepError(f"--vary {text!r}: {key} takes whole numbers")
    return Range(key, low, high, integer)


def check_unique(ranges: Sequence[Range]) -> None:
    """Reject a key given twice (the second would silently win)."""
    seen: set[str] = set()
    for r in ranges:
        if r.key in seen:
            raise SweepError(f"--vary: {r.key} is given twice")
        seen.add(r.key)


def run_seed(seed: int, index: int) -> int:
    """The seed of run `index` of a sweep seeded with `seed`: SeedSequence(seed).spawn(n)[index]."""
    child = np.random.SeedSequence(seed, spawn_key=(index,))
    return int(child.generate_state(1, dtype=np.uint32)[0])


def stream(seed: int, which: int) -> np.random.Generator:
    """An independent generator derived from a run seed: PARAM_STREAM or FAULT_STREAM."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(which,)))


def draw(ranges: Sequence[Range], seed: int) -> dict[str, float | int]:
    """The run's parameter values, drawn uniformly (in the order given) from its own seed."""
    rng = stream(seed, PARAM_STREAM)
    return {r.key: r.draw(rng) for r in ranges}


def apply_overrides(mission: Mission, overrides: Mapping[str, float | int]) -> Mission:
    """A copy of `mission` with each dotted path set (dataclasses.replace at every level); a SCALES
    key multiplies the base mission's values, and a field given explicitly wins over a scale."""
    known = tunable_keys()
    for key in overrides:
        if key not in known and key not in _RESERVED:
            raise _unknown(key, sorted(known))
    values: dict[str, Any] = {}
    for key, factor in overrides.items():
        for target in SCALES.get(key, ()):
            values[target] = get(mission, target) * factor
    values.update({k: v for k, v in overrides.items() if k not in SCALES})
    for key, value in values.items():
        mission = _set(mission, key.split("."), known.get(key, int)(value))
    return mission


def _set(obj: Any, path: list[str], value: Any) -> Any:
    head, *rest = path
    return replace(obj, **{head: _set(getattr(obj, head), rest, value) if rest else value})


def get(mission: Mission, key: str) -> Any:
    """The value at a dotted path (for reports and tests)."""
    obj: Any = mission
    for part in key.split("."):
        obj = getattr(obj, part)
    return obj


__all__ = [
    "FAULT_STREAM", "PARAM_STREAM", "SCALES", "Range", "SweepError", "apply_overrides", "check_unique",
    "draw", "get", "parse_vary", "run_seed", "stream", "tunable_keys",
]
