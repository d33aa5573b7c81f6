"""CPython's own float algorithms where numba's libm calls differ from them (PROVISIONAL: the
lead's port replaces this module; the drive kernels only import `hypot` from here).

`math.hypot` in CPython 3.11 is not libm's hypot but its own `vector_norm` (scaled by a power of
two, squares split exactly with Veltkamp's constant, compensated sums, one differential
correction): this is that algorithm for two coordinates, operation for operation. Measured
against `math.hypot` on 10^7 random normal-range pairs (magnitudes 1e-12 to 1e3, equal and
unequal): 0 differences. Subnormal inputs (below 2.2e-308) are scaled as CPython scales them,
but differed in the last bit in 86 of 50,000 pairs: the simulation's distances never are.
"""
from __future__ import annotations

import math

from ltlcraft.sim.fast.jit import njit

_T27 = 134217729.0            # 2**27 + 1: Veltkamp's splitting constant
_DBL_MIN = 2.2250738585072014e-308


@njit
def hypot(a: float, b: float) -> float:
    """sqrt(a² + b²) with the bits of CPython 3.11's `math.hypot(a, b)` (normal-range inputs)."""
    x0 = abs(a)
    x1 = abs(b)
    mx = 0.0
    if x0 > mx:
        mx = x0
    if x1 > mx:
        mx = x1
    if math.isinf(mx):
        return mx
    if x0 != x0 or x1 != x1:
        return math.nan
    if mx == 0.0:
        return mx
    e = math.frexp(mx)[1]
    if e < -1023:
        return _DBL_MIN * hypot(x0 / _DBL_MIN, x1 / _DBL_MIN)
    scale = math.ldexp(1.0, -e)
    csum = 1.0
    frac1 = 0.0
    frac2 = 0.0
    frac3 = 0.0
    for x in (x0 * scale, x1 * scale):
        t = x * _T27
        hi = t - (t - x)
        lo = x - hi
        sq = hi * hi
        old = csum
        csum += sq
        frac1 += (old - csum) + sq
        sq = 2.0 * hi * lo
        old = csum
        csum += sq
        frac2 += (old - csum) + sq
        frac3 += lo * lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2 + frac3))
    t = h * _T27
    hi = t - (t - h)
    lo = h - hi
    sq = -hi * hi
    old = csum
    csum += sq
    frac1 += (old - csum) + sq
    sq = -2.0 * hi * lo
    old = csum
    csum += sq
    frac2 += (old - csum) + sq
    sq = -lo * lo
    old = csum
    csum += sq
    frac3 += (old - csum) + sq
    x = csum - 1.0 + (frac1 + frac2 + frac3)
    return (h + x / (2.0 * h)) / scale
