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


def over_samples(name: CheckName, t: np.ndarray, bad: np.ndarray, describe: Callable[[int], str],
                 agent: str | None = None) -> Check:
    """A sample check from its violation mask; `describe(i)` explains the first bad sample i."""
    idx = np.flatnonzero(bad)
    if not idx.size:
        return Check(name, agent, True)
    return Check(name, agent, False, int(idx.size), float(t[idx[0]]), float(t[idx[-1]]), describe(int(idx[0])))


def within(name: CheckName, agent: str | None, peak: float, limit: float, tolerance: float, unit: str,
           allowance: float = 0.0) -> Check | None:
    """The passing `bounded` check when the largest value `peak` is finite and at most
    `limit + allowance + tolerance` (a caller that knows the peak without the values, e.g. from
    a min and a max, skips building them), else None."""
    if math.isfinite(peak) and peak <= limit + allowance + tolerance:
        return Check(name, agent, True, worst=peak, limit=limit, tolerance=tolerance, unit=unit)
    return None


def bounded(name: CheckName, agent: str | None, t: np.ndarray, value: np.ndarray, limit: float,
            tolerance: float, unit: str, what: str, allowance: np.ndarray | float = 0.0) -> Check:
    """`value` (≥ 0, one per time in `t`) must stay at or below `limit + allowance + tolerance`;
    NaN counts as a violation. `what` names the value in the failure line; `allowance` is a
    per-sample addition the model itself justifies (stated in `what`). No values at all (too few
    samples for the quantity) is `not checked`, never a pass."""
    if not value.size:
        return Check(name, agent, None, detail=f"too few samples for {what}", limit=limit, tolerance=tolerance,
                     unit=unit)
    bound = limit + allowance + tolerance
    peak = float(value.max())   # NaN if any is NaN
    if math.isfinite(peak):
        worst: float | None = peak
        if isinstance(bound, float):   # the common case: one pass over the values
            held = within(name, agent, peak, limit, tolerance, unit, float(allowance))
            if held is not None:
                return held
    else:
        finite = value[np.isfinite(value)]
        worst = float(finite.max()) if finite.size else None
    bad = ~(value <= bound)
    idx = np.flatnonzero(bad)
    if not idx.size:
        return Check(name, agent, True, worst=worst, limit=limit, tolerance=tolerance, unit=unit)
    i = int(idx[0])
    worst_i = int(idx[np.nanargmax(np.where(np.isnan(value[idx]), np.inf, value[idx]))])
    at = np.broadcast_to(np.asarray(allowance, dtype=float), value.shape)
    extra = f" + {at[worst_i]:.3g}" if at[worst_i] else ""
    detail = (f"{what} {value[worst_i]:.4g} {unit} at t = {t[worst_i]:.3f} s (worst), above {limit:.4g}{extra} "
              f"+ {tolerance:g} {unit}; first at t = {t[i]:.3f} s ({value[i]:.4g} {unit})")
    return Check(name, agent, False, int(idx.size), float(t[i]), float(t[idx[-1]]), detail,
                 float(value[worst_i]), limit, tolerance, unit)
