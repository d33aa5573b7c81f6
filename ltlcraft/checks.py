"""One verifier check's result, and how a vectorised check over samples becomes one.

Kept apart from `ltlcraft.verify` so the physical checks (`ltlcraft.verify_physics`) and the
mission-level ones build the same `Check` without importing each other.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ltlcraft.vocab import CheckName


@dataclass(frozen=True, slots=True)
class Check:
    """One check over the run (`agent` None) or one agent: whether it holds (None: not checked,
    its data is not recorded), how many samples or events break it, the first and last time they
    do, and a line on the first failure (or on what is missing).

    Numeric checks also give the `worst` value seen (failing or not), the `limit` it is held to,
    the `tolerance` added to that limit and their `unit`, so every check states what it allowed.
    """

    name: CheckName
    agent: str | None
    ok: bool | None
    count: int = 0
    first: float | None = None
    last: float | None = None
    detail: str = ""
    worst: float | None = None
    limit: float | None = None
    tolerance: float | None = None
    unit: str = ""


class Samples:
    """`over_samples` of a violation mask given block by block, in sample order: the same check as
    of the whole mask at once. Mutable: an accumulator, one per check."""

    __slots__ = ("count", "first", "last")

    def __init__(self) -> None:
        self.count = 0
        self.first = self.last = -1   # the first and last bad sample (-1: none yet)

    def add(self, lo: int, bad: np.ndarray) -> None:
        """The mask of samples lo, lo + 1, ... (True: the sample breaks the check)."""
        idx = np.flatnonzero(bad)
        if idx.size:
            if self.first < 0:
                self.first = lo + int(idx[0])
            self.count += int(idx.size)
            self.last = lo + int(idx[-1])

    def check(self, name: CheckName, t: np.ndarray, describe: Callable[[int], str], agent: str | None = None) -> Check:
        """The check over every sample given; `describe(i)` explains the first bad sample i."""
        if self.first < 0:
            return Check(name, agent, True)
        return Check(name, agent, False, self.count, float(t[self.first]), float(t[self.last]),
                     describe(self.first))


def over_samples(name: CheckName, t: np.ndarray, bad: np.ndarray, describe: Callable[[int], str],
                 agent: str | None = None) -> Check:
    """A sample check from its violation mask; `describe(i)` explains the first bad sample i."""
    acc = Samples()
    acc.add(0, bad)
    return acc.check(name, t, describe, agent)


def within(name: CheckName, agent: str | None, peak: float, limit: float, tolerance: float, unit: str,
           allowance: float = 0.0) -> Check | None:
    """The passing `bounded` check when the largest value `peak` is finite and at most
    `limit + allowance + tolerance` (a caller that knows the peak without the values, e.g. from
    a min and a max, skips building them), else None."""
    if math.isfinite(peak) and peak <= limit + allowance + tolerance:
        return Check(name, agent, True, worst=peak, limit=limit, tolerance=tolerance, unit=unit)
    return None


class Peak:
    """The largest of values given block by block, as a check reports it (`worst`): the largest
    value when every value is finite, else the largest finite one (None when there is none)."""

    __slots__ = ("finite", "top")

    def __init__(self) -> None:
        self.top = -math.inf      # the largest value, NaN once a NaN is seen
        self.finite = -math.inf   # the largest finite value

    def add(self, value: np.ndarray) -> float:
        """Take one block of values in; its own largest value (NaN if it holds one; NaN if empty)."""
        top = float(value.max()) if value.size else math.nan   # NaN if any is NaN
        if value.size:
            self.top = max(self.top, top) if not (math.isnan(top) or math.isnan(self.top)) else math.nan
        if math.isfinite(top):
            self.finite = max(self.finite, top)
        elif value.size:
            finite = value[np.isfinite(value)]
            if finite.size:
                self.finite = max(self.finite, float(finite.max()))
        return top

    @property
    def worst(self) -> float | None:
        if math.isfinite(self.top):
            return self.top
        return self.finite if self.finite > -math.inf else None


class Bounded:
    """`bounded` over values given block by block, in time order: the same check as over all of
    them at once (counts, first and last time, worst value bit for bit), with the values' arrays
    only a block long. Mutable: an accumulator, one per check, dropped once `check` is made."""

    __slots__ = ("agent", "count", "first", "last", "limit", "name", "peak", "size", "tolerance", "unit", "what",
                 "worst")

    def __init__(self, name: CheckName, agent: str | None, limit: float, tolerance: float, unit: str,
                 what: str) -> None:
        self.name, self.agent, self.what = name, agent, what
        self.limit, self.tolerance, self.unit = limit, tolerance, unit
        self.peak = Peak()
        self.size = 0                                         # values given
        self.count = 0
        self.first: tuple[float, float] | None = None        # (t, value) of the first violation
        self.last = math.nan                                  # t of the last
        self.worst: tuple[float, float, float, float] | None = None   # (key, value, t, allowance) of the worst

    def add(self, t: np.ndarray, value: np.ndarray, allowance: np.ndarray | float = 0.0) -> None:
        """The next block: `value` (≥ 0, NaN a violation) at the times `t`, each held to
        `limit + allowance + tolerance` (`allowance`: a float, or one per value)."""
        bound = self.limit + allowance + self.tolerance
        self.size += value.size
        top = self.peak.add(value)
        if math.isfinite(top) and isinstance(bound, float) and top <= bound:
            return   # (the common case: one pass over the values)
        idx = np.flatnonzero(~(value <= bound))
        if not idx.size:
            return
        if self.first is None:
            self.first = (float(t[idx[0]]), float(value[idx[0]]))
        self.count += int(idx.size)
        self.last = float(t[idx[-1]])
        bad = value[idx]
        j = int(np.argmax(np.where(np.isnan(bad), np.inf, bad)))   # the first of the largest, NaN largest
        key = math.inf if math.isnan(bad[j]) else float(bad[j])
        if self.worst is None or key > self.worst[0]:
            at = float(np.broadcast_to(np.asarray(allowance, dtype=float), value.shape)[idx[j]])
            self.worst = (key, float(bad[j]), float(t[idx[j]]), at)

    def check(self) -> Check:
        """The check over every value given (none at all: `not checked`, never a pass)."""
        if not self.size:
            return Check(self.name, self.agent, None, detail=f"too few samples for {self.what}", limit=self.limit,
                         tolerance=self.tolerance, unit=self.unit)
        if self.first is None or self.worst is None:
            return Check(self.name, self.agent, True, worst=self.peak.worst, limit=self.limit,
                         tolerance=self.tolerance, unit=self.unit)
        (t0, v0), (_, value, at_t, at) = self.first, self.worst
        unit = self.unit
        extra = f" + {at:.3g}" if at else ""
        detail = (f"{self.what} {value:.4g} {unit} at t = {at_t:.3f} s (worst), above {self.limit:.4g}{extra} "
                  f"+ {self.tolerance:g} {unit}; first at t = {t0:.3f} s ({v0:.4g} {unit})")
        return Check(self.name, self.agent, False, self.count, t0, self.last, detail, value, self.limit,
                     self.tolerance, unit)


def bounded(name: CheckName, agent: str | None, t: np.ndarray, value: np.ndarray, limit: float,
            tolerance: float, unit: str, what: str, allowance: np.ndarray | float = 0.0) -> Check:
    """`value` (≥ 0, one per time in `t`) must stay at or below `limit + allowance + tolerance`;
    NaN counts as a violation. `what` names the value in the failure line; `allowance` is a
    per-sample addition the model itself justifies (stated in `what`). No values at all (too few
    samples for the quantity) is `not checked`, never a pass."""
    acc = Bounded(name, agent, limit, tolerance, unit, what)
    acc.add(t, value, allowance)
    return acc.check()
