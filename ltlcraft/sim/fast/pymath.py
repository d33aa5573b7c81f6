"""Math functions whose CPython results numba does not reproduce, written out so the fast path
gives the reference's bits.

`math.hypot` in CPython 3.11 is not the C library's `hypot` (which numba calls): it scales by a
power of two, squares each coordinate exactly (Veltkamp splitting) and sums with compensation,
then corrects the square root once (`vector_norm` in Modules/mathmodule.c). `hypot` here is that
algorithm for two coordinates, operation for operation.

`x ** 2` in CPython is the C library's `pow(x, 2.0)`, which glibc does not always round
correctly: it differs from the correctly rounded `x * x` by an ulp in ~0.08 % of random inputs
(248 of 300,000, glibc 2.36; 360 of 801 whose square lies within 1e-4 ulp of a rounding
midpoint). numba compiles `x ** 2`, `x ** 2.0` and `math.pow(x, 2.0)` all to
`x * x` (LLVM rewrites a pow by the constant 2). `square` calls libm's `pow` under a name LLVM
does not know, so it cannot be rewritten.
"""
from __future__ import annotations

import math
from typing import Any

from ltlcraft.sim.fast.jit import LIBM_POW, njit

_pow: Any = math.pow                  # not compiled (no numba, or NUMBA_DISABLE_JIT): CPython's libm pow
if LIBM_POW is not None:
    from numba import config

    if not config.DISABLE_JIT:  # type: ignore[attr-defined]
        from llvmlite import binding  # type: ignore[import-untyped]
        from numba import types

        binding.add_symbol("ltlcraft_libm_pow", LIBM_POW)
        _pow = types.ExternalFunction("ltlcraft_libm_pow", types.float64(types.float64, types.float64))

_T27 = 134217729.0          # 2**27 + 1: Veltkamp's splitting constant
_DBL_MIN = 2.2250738585072014e-308


@njit
def _norm2(a: float, b: float, big: float) -> float:
    """CPython's `vector_norm` of (a, b), both finite and ≥ 0, `big` the larger, > 0."""
    _, e = math.frexp(big)
    if e < -1023:                        # subnormal: rescale (ldexp(1, -e) would overflow)
        return _DBL_MIN * _norm2(a / _DBL_MIN, b / _DBL_MIN, big / _DBL_MIN)
    scale = math.ldexp(1.0, -e)
    csum = 1.0
    frac1 = frac2 = frac3 = 0.0
    for x in (a, b):
        x *= scale
        t = x * _T27
        hi = t - (t - x)
        lo = x - hi
        x = hi * hi
        old = csum
        csum += x
        frac1 += (old - csum) + x
        x = 2.0 * hi * lo
        old = csum
        csum += x
        frac2 += (old - csum) + x
        frac3 += lo * lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2 + frac3))
    x = h
    t = x * _T27
    hi = t - (t - x)
    lo = x - hi
    x = -hi * hi
    old = csum
    csum += x
    frac1 += (old - csum) + x
    x = -2.0 * hi * lo
    old = csum
    csum += x
    frac2 += (old - csum) + x
    x = -lo * lo
    old = csum
    csum += x
    frac3 += (old - csum) + x
    x = csum - 1.0 + (frac1 + frac2 + frac3)
    return (h + x / (2.0 * h)) / scale


@njit
def hypot(x: float, y: float) -> float:
    """√(x² + y²) with CPython 3.11's `math.hypot` bits (inf beats nan, as there)."""
    a, b = abs(x), abs(y)
    if a == math.inf or b == math.inf:
        return math.inf
    if a != a or b != b:
        return math.nan
    big = a if a > b else b
    if big == 0.0:
        return 0.0
    return _norm2(a, b, big)


@njit
def pmax(a: float, b: float) -> float:
    """Python's `max(a, b)`: the first argument unless the second is greater (NaN, ±0 alike)."""
    return b if b > a else a


@njit
def pmin(a: float, b: float) -> float:
    """Python's `min(a, b)`: the first argument unless the second is smaller (NaN, ±0 alike)."""
    return b if b < a else a


@njit
def square(x: float) -> float:
    """CPython's `x ** 2` (libm `pow(x, 2.0)`): not always `x * x` (see the module's docstring).
    Compiled, a square that overflows is inf (CPython raises OverflowError)."""
    return float(_pow(x, 2.0))
