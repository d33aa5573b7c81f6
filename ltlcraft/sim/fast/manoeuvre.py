"""The leader's manoeuvre planner (`ltlcraft.sim.manoeuvre.plan_leg`) and `Path.sample` compiled,
bit for bit, for arenas WITHOUT obstacles (`Arena.obstacles is None`); with obstacles `plan_leg`
stays the reference's Python (its clearance to the shapes is numpy geometry not ported here).

`plan_leg` returns what the reference returns: the same pieces, lengths and cusps with the same
float bits, or None. The kernels mirror the reference operation for operation: the same base
formulas under the same transforms in `_words`' order, the same de-duplication, end check,
metric pieces, sums and sorts, the same `goal_poses`, `truncate`, `_best` and via grid. How
the reference's Python is reproduced where numba's defaults would differ:
- `math.hypot` and `math.dist` (CPython's own `vector_norm` for both: 0 differences between
  dist(p, q) and hypot(p - q) in 10^6 random pairs) are `pymath.hypot`; builtin `max` is
  `pymath.pmax`;
- the stable `list.sort`s are stable sorts (an insertion sort of a goal's words by length,
  `_stable_order`'s merge sort elsewhere), so ties keep the reference's order; costs and
  distances are finite, so `<` orders them as Python does;
- `reeds_shepp` skips a word whose key `(steer, round(length, 9))` was seen: `_decimal` gives
  the integer N = round-half-even(length * 10**9), exactly (an error-free product), and two
  keys are equal exactly when their N's are (CPython's `round(x, 9)` is the double nearest to
  N / 10**9, and for |length| < 1e6 different N's have different nearest doubles);
- `Arena.clearance` is only ever compared (>= 0, >= -slack) or negated into `max(0.0, -here)`,
  where a minimum's sign of zero cannot change the result; with finite inputs it has no NaN, so
  a path fits exactly when every sample's four box distances, both points, are >= -slack
  (checked sample by sample, stopping at the first that is not).
- a sine or cosine the reference takes twice of the same value is taken once (a transform's
  phi, a sample's heading for its front point, a piece's end for the next piece's start);
- `hypot(d) > tol` (a word's end check) and `hypot(d) <= reach` (a truncation step) are decided
  from the squared distance where that is certain: more than a relative 1e-9 from tol² (for
  the end check), above reach² (for a step); rounding errors are a few 1e-16. By hypot itself
  otherwise.
np.sin/np.cos on arrays (`_poses`, `Arena.clearance`) equal math.sin/cos here (the equality
tests compare whole plans). The reference's constants are compiled in: numba's cache for them
is keyed on every simulator source (`ltlcraft.sim.fast.jit.cache_dir`). Inputs outside that
ground (a non-finite start, centre, rod or box, a radius <= 0, a word piece of 1e6 radii or
more) return DEFER from the kernel and the Python `plan_leg` plans: `plan_leg_fast` is the
reference's result in every case.

A path in the kernels is its start pose, `n` pieces in two rows of a (2, MAX_PIECES) array
(curvature, signed length in metres), its length and cusps. `plan_kernel` writes its result into
a float64 vector: the status (DEFER, or the number of paths, 0 for None), then per path
START_X, START_Y, START_TH, N_PIECES, LENGTH, CUSPS and the pieces (curvature, length) pairs.
"""
from __future__ import annotations

import functools
import math

import numpy as np

from ltlcraft.sim.fast.jit import njit
from ltlcraft.sim.fast.pymath import hypot, pmax
from ltlcraft.sim.manoeuvre import (
    _EPS,
    _FORMULAS,
    CHECK_STEP,
    CUSP_COST,
    END_TOL,
    GOAL_HEADINGS,
    HALF_PI,
    SHORTLIST,
    STEER_FLIP_COST,
    TWO_PI,
    VIA_GRID,
    VIA_HEADINGS,
    VIA_TRIES,
    Arena,
    Path,
    PathSamples,
    Pose,
    plan_leg,
)

#: The most pieces of a word (L+ R-(π/2) S- L-(π/2) R+) and the most words of one `reeds_shepp`
#: (8 formulas × 4 transforms, 3 of them also read backwards).
MAX_PIECES = 5
MAX_WORDS = 44
#: Whether each base formula's time-reversed form is a word too (`_FORMULAS`' order, `_formula`'s).
_BACKWARDS = tuple(backwards for _, backwards in _FORMULAS)
#: A word piece this long (unit radius) or longer: `_decimal` would not be exact, plan in Python.
_LONGEST = 1e6
#: `plan_kernel`'s status: the kernel cannot promise the reference's bits (see the docstring).
DEFER = -1
# a path's block in `plan_kernel`'s output (after the status at 0)
START_X, START_Y, START_TH, N_PIECES, LENGTH, CUSPS, PIECES = range(7)
BLOCK = PIECES + 2 * MAX_PIECES
OUT_SIZE = 1 + 2 * BLOCK

_SPLIT = 134217729.0        # 2**27 + 1: Veltkamp's splitting constant
_SCALE = 1e9                # round(ln, 9)


@njit
def _mod2pi(a: float) -> float:
    """`manoeuvre._mod2pi`: a wrapped to (−π, π]."""
    a = np.fmod(a, TWO_PI)                       # exact, as math.fmod (numba has no math.fmod)
    if a <= -math.pi:
        return a + TWO_PI
    if a > math.pi:
        return a - TWO_PI
    return a


@njit
def _tau_omega(u: float, v: float, xi: float, eta: float, phi: float) -> tuple[float, float]:
    delta = _mod2pi(u - v)
    cu, cd = math.cos(u), math.cos(delta)
    a = math.sin(u) - math.sin(delta)
    b = cu - cd - 1.0
    t1 = math.atan2(eta * a - xi * b, xi * a + eta * b)
    t2 = 2.0 * (cd - math.cos(v) - cu) + 3.0
    tau = _mod2pi(t1 + math.pi) if t2 < 0 else _mod2pi(t1)
    return tau, _mod2pi(tau - u + v - phi)


# -- the base formulas: (found, t, u, v), the word's pieces filled in by `_formula` ---------------
# sp, cp: sin(phi) and cos(phi), computed once for the four transforms (the same value each time)
@njit
def _lsl(x: float, y: float, phi: float, sp: float, cp: float) -> tuple[bool, float, float, float]:
    a, b = x - sp, y - 1.0 + cp
    u, t = hypot(a, b), math.atan2(b, a)
    v = _mod2pi(phi - t)
    return t >= -_EPS and v >= -_EPS, t, u, v


@njit
def _lsr(x: float, y: float, phi: float, sp: float, cp: float) -> tuple[bool, float, float, float]:
    a, b = x + sp, y - 1.0 - cp
    u1, t1 = hypot(a, b), math.atan2(b, a)
    if u1 * u1 < 4.0:
        return False, 0.0, 0.0, 0.0
    u = math.sqrt(u1 * u1 - 4.0)
    t = _mod2pi(t1 + math.atan2(2.0, u))
    v = _mod2pi(t - phi)
    return t >= -_EPS and v >= -_EPS, t, u, v


@njit
def _lrl(x: float, y: float, phi: float, sp: float, cp: float) -> tuple[bool, float, float, float]:
    a, b = x - sp, y - 1.0 + cp
    u1, theta = hypot(a, b), math.atan2(b, a)
    if u1 > 4.0:
        return False, 0.0, 0.0, 0.0
    u = -2.0 * math.asin(0.25 * u1)
    t = _mod2pi(theta + 0.5 * u + math.pi)
    v = _mod2pi(phi - t + u)
    return t >= -_EPS and u <= _EPS, t, u, v


@njit
def _lrlr_a(x: float, y: float, phi: float, sp: float, cp: float) -> tuple[bool, float, float, float]:
    xi, eta = x + sp, y - 1.0 - cp
    rho = 0.25 * (2.0 + hypot(xi, eta))
    if rho > 1.0:
        return False, 0.0, 0.0, 0.0
    u = math.acos(rho)
    t, v = _tau_omega(u, -u, xi, eta, phi)
    return t >= -_EPS and v <= _EPS, t, u, v


@njit
def _lrlr_b(x: float, y: float, phi: float, sp: float, cp: float) -> tuple[bool, float, float, float]:
    xi, eta = x + sp, y - 1.0 - cp
    rho = (20.0 - xi * xi - eta * eta) / 16.0
    if not 0.0 <= rho <= 1.0:
        return False, 0.0, 0.0, 0.0
    u = -math.acos(rho)
    if u < -HALF_PI:
        return False, 0.0, 0.0, 0.0
    t, v = _tau_omega(u, u, xi, eta, phi)
    return t >= -_EPS and v >= -_EPS, t, u, v


@njit
def _lrsl(x: float, y: float, phi: float, sp: float, cp: float) -> tuple[bool, float, float, float]:
    a, b = x - sp, y - 1.0 + cp
    rho, theta = hypot(a, b), math.atan2(b, a)
    if rho < 2.0:
        return False, 0.0, 0.0, 0.0
    r = math.sqrt(rho * rho - 4.0)
    u = 2.0 - r
    t = _mod2pi(theta + math.atan2(r, -2.0))
    v = _mod2pi(phi - HALF_PI - t)
    return t >= -_EPS and u <= _EPS and v <= _EPS, t, u, v


@njit
def _lrsr(x: float, y: float, phi: float, sp: float, cp: float) -> tuple[bool, float, float, float]:
    a, b = -(y - 1.0 - cp), x + sp
    rho, theta = hypot(a, b), math.atan2(b, a)
    if rho < 2.0:
        return False, 0.0, 0.0, 0.0
    t, u = theta, 2.0 - rho
    v = _mod2pi(t + HALF_PI - phi)
    return t >= -_EPS and u <= _EPS and v <= _EPS, t, u, v


@njit
def _lrslr(x: float, y: float, phi: float, sp: float, cp: float) -> tuple[bool, float, float, float]:
    xi, eta = x + sp, y - 1.0 - cp
    rho = hypot(xi, eta)
    if rho < 2.0:
        return False, 0.0, 0.0, 0.0
    u = 4.0 - math.sqrt(rho * rho - 4.0)
    if u > _EPS:
        return False, 0.0, 0.0, 0.0
    t = _mod2pi(math.atan2((4.0 - u) * xi - 2.0 * eta, -2.0 * xi + (u - 4.0) * eta))
    v = _mod2pi(t - phi)
    return t >= -_EPS and v >= -_EPS, t, u, v


@njit
def _formula(f: int, x: float, y: float, phi: float, sp: float, cp: float, steer: np.ndarray,
             length: np.ndarray) -> int:
    """Base formula number f (`_FORMULAS`' order) to (x, y, phi), sp and cp its sine and cosine:
    its word's pieces in `steer` and `length`, and how many (0: no word)."""
    if f == 0:
        ok, t, u, v = _lsl(x, y, phi, sp, cp)
    elif f == 1:
        ok, t, u, v = _lsr(x, y, phi, sp, cp)
    elif f == 2:
        ok, t, u, v = _lrl(x, y, phi, sp, cp)
    elif f == 3:
        ok, t, u, v = _lrlr_a(x, y, phi, sp, cp)
    elif f == 4:
        ok, t, u, v = _lrlr_b(x, y, phi, sp, cp)
    elif f == 5:
        ok, t, u, v = _lrsl(x, y, phi, sp, cp)
    elif f == 6:
        ok, t, u, v = _lrsr(x, y, phi, sp, cp)
    else:
        ok, t, u, v = _lrslr(x, y, phi, sp, cp)
    if not ok:
        return 0
    steer[0], length[0] = 1, t
    if f <= 2:                                   # L S L, L S R, L R L
        steer[1], length[1] = (0 if f < 2 else -1), u
        steer[2], length[2] = (-1 if f == 1 else 1), v
        return 3
    if f <= 4:                                   # L R L R (8.7, 8.8)
        steer[1], length[1] = -1, u
        steer[2], length[2] = 1, (-u if f == 3 else u)
        steer[3], length[3] = -1, v
        return 4
    steer[1], length[1] = -1, -HALF_PI           # L R(π/2) S ...
    steer[2], length[2] = 0, u
    if f == 5:
        steer[3], length[3] = 1, v
        return 4
    if f == 6:
        steer[3], length[3] = -1, v
        return 4
    steer[3], length[3] = 1, -HALF_PI
    steer[4], length[4] = -1, v
    return 5


@njit
def _decimal(x: float) -> float:
    """The integer nearest to x * 10**9 computed exactly, ties to even (|x| < 1e6): what
    CPython's correctly rounded `round(x, 9)` rounds x to, in units of 1e-9."""
    p = x * _SCALE
    t = x * _SPLIT                               # Dekker's exact product: x * 1e9 = p + e
    hi = t - (t - x)
    lo = x - hi
    t = _SCALE * _SPLIT
    shi = t - (t - _SCALE)
    slo = _SCALE - shi
    e = ((hi * shi - p) + hi * slo + lo * shi) + lo * slo
    f = math.floor(p)
    if f == p:                                   # |e| <= ulp(p) / 2 < 1/2
        return p
    d = (p - (f + 0.5)) + e                      # p - (f + 0.5) is exact; the sum's sign is exact
    if d > 0.0:
        return f + 1.0
    if d < 0.0:
        return f
    return f if math.floor(0.5 * f) == 0.5 * f else f + 1.0


@njit
def _beyond(dx: float, dy: float, tol: float) -> bool:
    """`hypot(dx, dy) > tol` (tol > 0 normal, 1e-6 here), hypot only where the squared distance
    is within a relative 1e-9 of tol² (rounding errors are a few 1e-16: the answer is certain
    outside that band; a square that underflows is far below tol²)."""
    d2, t2 = dx * dx + dy * dy, tol * tol
    if d2 < t2 * (1.0 - 1e-9):
        return False
    if d2 > t2 * (1.0 + 1e-9):
        return True
    return hypot(dx, dy) > tol


@njit
def drive(x: float, y: float, th: float, curvature: float, length: float) -> tuple[float, float, float]:
    """`manoeuvre.drive`: the rear-point pose after driving `length` at constant `curvature`."""
    if abs(curvature) < 1e-12:
        return x + length * math.cos(th), y + length * math.sin(th), th
    th2 = th + curvature * length
    return x + (math.sin(th2) - math.sin(th)) / curvature, y - (math.cos(th2) - math.cos(th)) / curvature, th2


#: The scratch arrays of `plan_kernel` (`scratch`: the kernels allocate nothing, they are
#: compiled without numba's runtime): the candidates of a `_best` (pieces, piece counts, lengths,
#: cusps, costs), a `reeds_shepp`'s seen keys, one word (base steers and lengths, transformed
#: steers and lengths, key), two paths' pieces (a truncation, the best), and the candidates'
#: order with the merge sort's second buffer.
Work = tuple[np.ndarray, ...]
#: `plan_kernel`'s own scratch: the goal poses, the via poses, their distances, order and buffer.
Grid = tuple[np.ndarray, ...]


@njit
def _stable_order(keys: np.ndarray, n: int, order: np.ndarray, spare: np.ndarray) -> None:
    """order[:n]: the indices 0..n-1 by key, ties in index order (what a stable sort gives, as
    `list.sort`); a bottom-up merge sort through `spare`."""
    for i in range(n):
        order[i] = i
    src, dst = order, spare
    in_spare = False
    width = 1
    while width < n:
        for lo in range(0, n, 2 * width):
            mid, hi = min(lo + width, n), min(lo + 2 * width, n)
            i, j = lo, mid
            for k in range(lo, hi):
                if j < hi and (i >= mid or keys[src[j]] < keys[src[i]]):
                    dst[k] = src[j]
                    j += 1
                else:
                    dst[k] = src[i]
                    i += 1
        src, dst = dst, src
        in_spare = not in_spare
        width *= 2
    if in_spare:
        for i in range(n):
            order[i] = spare[i]


@njit
def _take(n: int, backwards: bool, refl: int, flip: float, x: float, y: float, phi: float, radius: float,
          nseen: int, at: int, work: Work) -> tuple[int, int]:
    """The word in the scratch (`_formula`'s) as `_words` yields it to `reeds_shepp`:
    transformed, short pieces dropped, skipped when its key was seen, else (when it ends at the
    goal) appended as candidate `at` in metric pieces. Returns the new (seen count, candidate
    count); candidate count DEFER past `_LONGEST`."""
    pieces, nps, lens, cusps, _, seen, steer, st, length, ln, key, _, _, _, _ = work
    m = 0
    for j in range(n):
        i = n - 1 - j if backwards else j
        piece = flip * length[i]
        if abs(piece) > 1e-10:
            st[m], ln[m] = refl * steer[i], piece
            m += 1
    for j in range(m):
        if not abs(ln[j]) < _LONGEST:
            return nseen, DEFER
    key[0] = m
    for j in range(m):
        key[1 + 2 * j], key[2 + 2 * j] = st[j], _decimal(ln[j])
    for w in range(nseen):
        if seen[w, 0] == m:
            same = True
            for j in range(1, 2 * m + 1):
                if seen[w, j] != key[j]:
                    same = False
                    break
            if same:
                return nseen, at
    for j in range(2 * m + 1):
        seen[nseen, j] = key[j]
    nseen += 1
    ex, ey, eth = 0.0, 0.0, 0.0
    es, ec = 0.0, 1.0                            # sin(0.0), cos(0.0): exact in every libm
    for j in range(m):                           # `_advance` piece by piece, each sine and cosine once
        if st[j] == 0:
            ex, ey = ex + ln[j] * ec, ey + ln[j] * es
        else:
            eth = eth + st[j] * ln[j]
            s2, c2 = math.sin(eth), math.cos(eth)
            ex, ey = ex + (s2 - es) / st[j], ey - (c2 - ec) / st[j]
            es, ec = s2, c2
    if _beyond(ex - x, ey - y, END_TOL) or abs(_mod2pi(eth - phi)) > END_TOL:
        return nseen, at
    total = 0.0
    cusp = 0
    for j in range(m):
        pieces[at, 0, j], pieces[at, 1, j] = st[j] / radius, ln[j] * radius
        total += abs(ln[j] * radius)
        if j > 0 and ln[j - 1] * ln[j] < 0:
            cusp += 1
    nps[at], lens[at], cusps[at] = m, total, cusp
    return nseen, at + 1


@njit
def _reeds_shepp(sx: float, sy: float, sth: float, gx: float, gy: float, gth: float, radius: float, at: int,
                 work: Work) -> int:
    """`manoeuvre.reeds_shepp` from (sx, sy, sth) to (gx, gy, gth): its paths, shortest first,
    appended to the scratch's candidates from `at`; returns the new count (DEFER: plan in Python)."""
    pieces, nps, lens, cusps, _, _, steer, _, length, _, _, _, _, _, _ = work
    dx, dy = gx - sx, gy - sy
    c, s = math.cos(sth), math.sin(sth)
    x, y, phi = (c * dx + s * dy) / radius, (-s * dx + c * dy) / radius, _mod2pi(gth - sth)
    nseen = 0
    first = at
    xb, yb = x * math.cos(phi) + y * math.sin(phi), x * math.sin(phi) - y * math.cos(phi)
    # the transforms' phi, flip * refl * phi, is one of two values: their sines and cosines
    p1, p2 = 1 * phi, -1 * phi
    s1, c1, s2, c2 = math.sin(p1), math.cos(p1), math.sin(p2), math.cos(p2)
    for f in range(8):
        for flip in (1, -1):
            for refl in (1, -1):
                fp, sp, cp = (p1, s1, c1) if flip * refl == 1 else (p2, s2, c2)
                n = _formula(f, flip * x, refl * y, fp, sp, cp, steer, length)
                if n > 0:
                    nseen, at = _take(n, False, refl, float(flip), x, y, phi, radius, nseen, at, work)
                    if at < 0:
                        return DEFER
                if _BACKWARDS[f]:
                    n = _formula(f, flip * xb, refl * yb, fp, sp, cp, steer, length)
                    if n > 0:
                        nseen, at = _take(n, True, refl, float(flip), x, y, phi, radius, nseen, at, work)
                        if at < 0:
                            return DEFER
    for i in range(first + 1, at):               # stable insertion sort by length (list.sort)
        j = i
        while j > first and lens[j - 1] > lens[j]:
            _swap(pieces, nps, lens, cusps, j - 1, j)
            j -= 1
    return at


@njit
def _swap(pieces: np.ndarray, nps: np.ndarray, lens: np.ndarray, cusps: np.ndarray, i: int, j: int) -> None:
    for r in range(2):
        for c in range(MAX_PIECES):
            pieces[i, r, c], pieces[j, r, c] = pieces[j, r, c], pieces[i, r, c]
    nps[i], nps[j] = nps[j], nps[i]
    lens[i], lens[j] = lens[j], lens[i]
    cusps[i], cusps[j] = cusps[j], cusps[i]


@njit
def _cost(pieces: np.ndarray, n: int, length: float, cusps: int) -> float:
    """`manoeuvre.path_cost`: length plus the cusp and steering-flip penalties."""
    flips = 0
    for j in range(1, n):
        if pieces[0, j - 1] * pieces[0, j] < 0:
            flips += 1
    return length + CUSP_COST * cusps + STEER_FLIP_COST * flips


@njit
def _inside(x: float, y: float, box: np.ndarray, at: int, slack: float) -> bool:
    """Whether the point's four distances to box `at` of `boxes` (x0, y0, x1, y1) are >= -slack."""
    return (x - box[at] >= -slack and box[at + 2] - x >= -slack
            and y - box[at + 1] >= -slack and box[at + 3] - y >= -slack)


@njit
def _pose_fits(x: float, y: float, c: float, s: float, rod: float, boxes: np.ndarray, slack: float) -> bool:
    """One sample of `Arena.clearance(...) >= -slack`: the rear point in the rear box, the front
    point (rod ahead along the heading whose cosine and sine are c, s) in the front box."""
    return _inside(x, y, boxes, 0, slack) and _inside(x + rod * c, y + rod * s, boxes, 4, slack)


@njit
def _clearance(x: float, y: float, th: float, rod: float, boxes: np.ndarray) -> float:
    """`Arena.clearance` of one pose (no obstacles)."""
    fx, fy = x + rod * math.cos(th), y + rod * math.sin(th)
    worst = math.inf
    for at, px, py in ((0, x, y), (4, fx, fy)):
        inside = min(min(px - boxes[at], boxes[at + 2] - px), min(py - boxes[at + 1], boxes[at + 3] - py))
        worst = min(worst, inside)
    return worst


@njit
def _fits(sx: float, sy: float, sth: float, pieces: np.ndarray, n: int, rod: float, boxes: np.ndarray,
          slack: float) -> bool:
    """`manoeuvre.fits`: every `_poses` sample (every ≤ CHECK_STEP, piece by piece in closed
    form from the piece's start) inside the arena within `slack`. A sample's heading is the
    angle the rear point's closed form took the sine and cosine of: the front point reuses them."""
    if not _pose_fits(sx, sy, math.cos(sth), math.sin(sth), rod, boxes, slack):
        return False
    x, y, th = sx, sy, sth
    for j in range(n):
        k, ln = pieces[0, j], pieces[1, j]
        m = max(1, int(math.ceil(abs(ln) / CHECK_STEP)))
        straight = abs(k) < 1e-12
        c, s = math.cos(th), math.sin(th)
        for i in range(1, m + 1):
            d = ln * i / m
            if straight:
                ok = _pose_fits(x + d * c, y + d * s, c, s, rod, boxes, slack)
            else:
                pth = th + k * d
                cp, sp = math.cos(pth), math.sin(pth)
                ok = _pose_fits(x + (sp - s) / k, y - (cp - c) / k, cp, sp, rod, boxes, slack)
            if not ok:
                return False
        x, y, th = drive(x, y, th, k, ln)
    return True


@njit
def _truncate(sx: float, sy: float, sth: float, pieces: np.ndarray, n: int, length: float, cusps: int,
              cx: float, cy: float, rod: float, reach: float, out: np.ndarray) -> tuple[int, float, int]:
    """`manoeuvre.truncate`: the path up to where the front point first comes within `reach` of
    (cx, cy), its pieces in `out`; returns (pieces, length, cusps). Each step is `drive` from
    the piece's start written out, the front point reusing its sine and cosine; `hypot` is
    skipped where the squared distance is so far above reach² that hypot > reach is certain
    (a relative margin of 1e-9 against rounding errors of a few 1e-16; for reach ≥ 1e-100,
    where no square underflows to matter)."""
    x, y, th = sx, sy, sth
    done = 0.0
    far = reach * reach * (1.0 + 1e-9) if reach >= 1e-100 else math.inf
    for j in range(n):
        k, ln = pieces[0, j], pieces[1, j]
        m = max(1, int(math.ceil(abs(ln) / CHECK_STEP)))
        straight = abs(k) < 1e-12
        c, s = math.cos(th), math.sin(th)
        for i in range(1, m + 1):
            d = ln * i / m
            if straight:
                qx, qy, qc, qs = x + d * c, y + d * s, c, s
            else:
                th2 = th + k * d
                qc, qs = math.cos(th2), math.sin(th2)
                qx, qy = x + (qs - s) / k, y - (qc - c) / k
            ex, ey = qx + rod * qc - cx, qy + rod * qs - cy
            if ex * ex + ey * ey > far:
                continue
            if hypot(ex, ey) <= reach:
                _copy(pieces, out, j)
                out[0, j], out[1, j] = k, d
                cusp = 0
                for p in range(1, j + 1):
                    if out[1, p - 1] * out[1, p] < 0:
                        cusp += 1
                return j + 1, done + abs(ln) * i / m, cusp
        done += abs(ln)
        x, y, th = drive(x, y, th, k, ln)
    _copy(pieces, out, n)
    return n, length, cusps


@njit
def _copy(src: np.ndarray, dst: np.ndarray, n: int) -> None:
    """A path's first n pieces from src to dst."""
    for j in range(n):
        dst[0, j], dst[1, j] = src[0, j], src[1, j]


@njit
def _put(out: np.ndarray, at: int, sx: float, sy: float, sth: float, pieces: np.ndarray, n: int, length: float,
         cusps: int) -> None:
    """A path into `out`'s block from `at`."""
    out[at + START_X], out[at + START_Y], out[at + START_TH] = sx, sy, sth
    out[at + N_PIECES], out[at + LENGTH], out[at + CUSPS] = n, length, cusps
    for j in range(n):
        out[at + PIECES + 2 * j], out[at + PIECES + 2 * j + 1] = pieces[0, j], pieces[1, j]


@njit
def _best(sx: float, sy: float, sth: float, goals: np.ndarray, ngoals: int, radius: float, boxes: np.ndarray,
          rod: float, slack: float, target: bool, cx: float, cy: float, reach: float, out: np.ndarray,
          at: int, work: Work) -> int:
    """`manoeuvre._best` from (sx, sy, sth) to the first `ngoals` rows of `goals` (with `target`:
    each word cut at (cx, cy) within `reach`): the path into `out` from `at`; returns 1 (found),
    0 (None) or DEFER."""
    pieces, nps, lens, cusps, costs, _, _, _, _, _, _, q, best, order, spare = work
    count = 0
    for g in range(ngoals):
        count = _reeds_shepp(sx, sy, sth, goals[g, 0], goals[g, 1], goals[g, 2], radius, count, work)
        if count < 0:
            return DEFER
    for i in range(count):
        costs[i] = _cost(pieces[i], nps[i], lens[i], cusps[i])
    _stable_order(costs, count, order, spare)
    if not target:
        for i in order[:count]:
            if _fits(sx, sy, sth, pieces[i], nps[i], rod, boxes, slack):
                _put(out, at, sx, sy, sth, pieces[i], nps[i], lens[i], cusps[i])
                return 1
        return 0
    found = False
    best_n, best_len, best_cusps, best_cost = 0, 0.0, 0, 0.0
    for i in order[:min(count, SHORTLIST)]:
        qn, qlen, qcusps = _truncate(sx, sy, sth, pieces[i], nps[i], lens[i], cusps[i], cx, cy, rod, reach, q)
        qcost = _cost(q, qn, qlen, qcusps)
        if (not found or qcost < best_cost) and _fits(sx, sy, sth, q, qn, rod, boxes, slack):
            found = True
            _copy(q, best, qn)
            best_n, best_len, best_cusps, best_cost = qn, qlen, qcusps, qcost
    if found:
        _put(out, at, sx, sy, sth, best, best_n, best_len, best_cusps)
        return 1
    for i in order[SHORTLIST:count]:
        if _fits(sx, sy, sth, pieces[i], nps[i], rod, boxes, slack):
            qn, qlen, qcusps = _truncate(sx, sy, sth, pieces[i], nps[i], lens[i], cusps[i], cx, cy, rod, reach, q)
            _put(out, at, sx, sy, sth, q, qn, qlen, qcusps)
            return 1
    return 0


@njit
def plan_kernel(sx: float, sy: float, sth: float, cx: float, cy: float, rod: float, radius: float,
                boxes: np.ndarray, reach: float, out: np.ndarray, work: Work, grid: Grid) -> None:
    """`manoeuvre.plan_leg` from the rear pose (sx, sy, sth) to the front point on (cx, cy) in the
    obstacle-free arena `boxes` (rear box, front box: x0, y0, x1, y1 each): the status and the
    paths into `out` (the module's docstring); `work` and `grid` from `scratch`."""
    goals, vias, dist, vorder, vspare = grid
    out[0] = 0
    ngoals = 0
    extra = (sth, math.atan2(cy - sy, cx - sx))
    for h in range(2 + GOAL_HEADINGS):
        th = extra[h] if h < 2 else -math.pi + TWO_PI * (h - 2) / GOAL_HEADINGS
        gx, gy = cx - rod * math.cos(th), cy - rod * math.sin(th)
        if _clearance(gx, gy, th, rod, boxes) >= 0.0:
            goals[ngoals, 0], goals[ngoals, 1], goals[ngoals, 2] = gx, gy, th
            ngoals += 1
    if ngoals == 0:
        return
    slack = pmax(0.0, -_clearance(sx, sy, sth, rod, boxes)) + 1e-6
    found = _best(sx, sy, sth, goals, ngoals, radius, boxes, rod, slack, True, cx, cy, reach, out, 1, work)
    if found != 0:
        out[0] = found
        return
    x0, y0, x1, y1 = boxes[0], boxes[1], boxes[2], boxes[3]
    nvias = 0
    for i in range(VIA_GRID):
        for j in range(VIA_GRID):
            for k in range(VIA_HEADINGS):
                vx, vy = x0 + (x1 - x0) * (i + 0.5) / VIA_GRID, y0 + (y1 - y0) * (j + 0.5) / VIA_GRID
                vth = -math.pi + TWO_PI * k / VIA_HEADINGS
                if _clearance(vx, vy, vth, rod, boxes) >= 0.0:
                    vias[nvias, 0], vias[nvias, 1], vias[nvias, 2] = vx, vy, vth
                    nvias += 1
    for v in range(nvias):
        dist[v] = hypot(sx - vias[v, 0], sy - vias[v, 1]) + hypot(vias[v, 0] - cx, vias[v, 1] - cy)
    _stable_order(dist, nvias, vorder, vspare)
    for v in vorder[:min(nvias, VIA_TRIES)]:
        first = _best(sx, sy, sth, vias[v:v + 1], 1, radius, boxes, rod, slack, False, cx, cy, reach, out, 1, work)
        if first < 0:
            out[0] = DEFER
            return
        if first == 0:
            continue
        vx, vy, vth = vias[v, 0], vias[v, 1], vias[v, 2]
        second = _best(vx, vy, vth, goals, ngoals, radius, boxes, rod, 1e-6, True, cx, cy, reach, out, 1 + BLOCK,
                       work)
        if second < 0:
            out[0] = DEFER
            return
        if second == 1:
            out[0] = 2
            return


@njit
def sample_kernel(sx: float, sy: float, sth: float, pieces: np.ndarray, n: int, ds: float, out: np.ndarray) -> None:
    """`Path.sample(ds)` into the rows of `out` (7, m), m the samples (`sample_count`): x, y, theta,
    curvature, direction, distance left, and the distance driven (scratch)."""
    m = out.shape[1]
    dist = out[6]
    out[0, 0], out[1, 0], out[2, 0] = sx, sy, sth
    dist[0] = 0.0
    x, y, th = sx, sy, sth
    at = 1
    for j in range(n):
        k, ln = pieces[0, j], pieces[1, j]
        steps = max(1, int(math.ceil(abs(ln) / ds)))
        step = ln / steps
        for _ in range(steps):
            x, y, th = drive(x, y, th, k, step)
            out[0, at], out[1, at], out[2, at] = x, y, th
            out[3, at] = k
            out[4, at] = 1.0 if ln > 0 else -1.0
            dist[at] = dist[at - 1] + abs(step)
            at += 1
    if n > 0:
        out[3, 0], out[4, 0] = out[3, 1], out[4, 1]
    else:                                       # no pieces (already at the goal): the start alone
        out[3, 0], out[4, 0] = 0.0, 1.0
    end = m - 1
    for i in range(m - 1, -1, -1):              # a cusp sample ends its run: the next one turns back
        if i < m - 1 and out[4, i + 1] != out[4, i]:
            end = i
        out[5, i] = dist[end] - dist[i]


# -- Python side -----------------------------------------------------------------------------------
@functools.lru_cache(maxsize=1)
def scratch() -> tuple[Work, Grid]:
    """`plan_kernel`'s scratch arrays, one set a process: a plan overwrites the last one's (the
    kernels hold the GIL, so two threads cannot plan at once)."""
    cap = (2 + GOAL_HEADINGS) * MAX_WORDS
    vias = VIA_GRID * VIA_GRID * VIA_HEADINGS
    work = (np.empty((cap, 2, MAX_PIECES)), np.empty(cap, dtype=np.int64), np.empty(cap),
            np.empty(cap, dtype=np.int64), np.empty(cap), np.empty((MAX_WORDS, 2 * MAX_PIECES + 1)),
            np.empty(MAX_PIECES, dtype=np.int64), np.empty(MAX_PIECES, dtype=np.int64), np.empty(MAX_PIECES),
            np.empty(MAX_PIECES), np.empty(2 * MAX_PIECES + 1), np.empty((2, MAX_PIECES)),
            np.empty((2, MAX_PIECES)), np.empty(cap, dtype=np.int64), np.empty(cap, dtype=np.int64))
    grid = (np.empty((2 + GOAL_HEADINGS, 3)), np.empty((vias, 3)), np.empty(vias), np.empty(vias, dtype=np.int64),
            np.empty(vias, dtype=np.int64))
    return work, grid


def _pieces(path: Path) -> np.ndarray:
    a = np.zeros((2, MAX_PIECES))
    for j, (k, ln) in enumerate(path.pieces):
        a[0, j], a[1, j] = k, ln
    return a


def _path(out: np.ndarray, at: int, start: Pose) -> Path:
    """The Path of `plan_kernel`'s block from `at` (starting at `start`, the reference's own tuple)."""
    n = int(out[at + N_PIECES])
    pieces = tuple((float(out[at + PIECES + 2 * j]), float(out[at + PIECES + 2 * j + 1])) for j in range(n))
    length: float = float(out[at + LENGTH]) if n else 0          # the reference's sum() of no pieces: int 0
    return Path(start, pieces, length, int(out[at + CUSPS]))


def plan_leg_fast(start: Pose, center: tuple[float, float], rod: float, radius: float, arena: Arena,
                  reach: float) -> tuple[Path, ...] | None:
    """`manoeuvre.plan_leg`'s result, compiled in an arena without obstacles (the reference
    otherwise, and for inputs the kernels do not cover: see the module's docstring)."""
    boxes = np.array((*arena.rear, *arena.front), dtype=np.float64)
    given = (*start, *center, rod, radius)
    if arena.obstacles is not None or not (all(map(math.isfinite, given)) and np.all(np.isfinite(boxes))
                                           and radius > 0.0):
        return plan_leg(start, center, rod, radius, arena, reach)
    out = np.empty(OUT_SIZE)
    plan_kernel(float(start[0]), float(start[1]), float(start[2]), float(center[0]), float(center[1]), float(rod),
                float(radius), boxes, float(reach), out, *scratch())
    status = int(out[0])
    if status == DEFER:
        return plan_leg(start, center, rod, radius, arena, reach)
    if status == 0:
        return None
    first = _path(out, 1, start)
    if status == 1:
        return (first,)
    via = (float(out[1 + BLOCK + START_X]), float(out[1 + BLOCK + START_Y]), float(out[1 + BLOCK + START_TH]))
    return first, _path(out, 1 + BLOCK, via)


def sample(path: Path, ds: float) -> PathSamples:
    """`path.sample(ds)`, compiled: as many samples as the reference takes (its own count)."""
    m = 1 + sum(max(1, math.ceil(abs(ln) / ds)) for _, ln in path.pieces)
    a = np.empty((7, m))
    sample_kernel(float(path.start[0]), float(path.start[1]), float(path.start[2]), _pieces(path),
                  len(path.pieces), float(ds), a)
    return PathSamples(a[0], a[1], a[2], a[3], a[4], a[5])
