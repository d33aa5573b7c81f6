"""The second-leader watch (`ltlcraft.sim.racing.RivalWatch`) compiled: `start` and `push`, with
the rod's length and axial slope from the force (`ltlcraft.sim.leader.rod_length`,
`axial_slope`), the same operations in the same order as the reference (so the same bits).

State: one float64 vector, the variables then the constants (built by `rival_state`). `UNTIL` is
the reference's public `until` (the agent ends the watch by setting it to −inf); the filtered F
is NaN until the first reading after `start`, as in the reference.
"""
from __future__ import annotations

import math

import numpy as np

from ltlcraft.sim.fast.jit import njit
from ltlcraft.sim.fast.pymath import pmin
from ltlcraft.sim.fast.spring import axial_slope, rod_length
from ltlcraft.sim.racing import RivalWatch

# variables
UNTIL, TP0, F, TP, D, PREV_T, PREV_X, PREV_Y, SINCE, SINCE_F = range(10)
# constants
LENGTH, MAX_FORCE, STIFFNESS, BETA, A, T_MAX, F_LO, F_HI, NEED, NEED_F, EXPLAIN = range(10, 21)
SIZE = 21


def rival_state(watch: RivalWatch) -> np.ndarray:
    """The kernel state equal to a reference `RivalWatch`'s current state."""
    s = np.zeros(SIZE)
    s[UNTIL], s[TP0], s[F], s[TP], s[D] = watch.until, watch._tp0, watch._f, watch._tp, watch._d
    s[PREV_T], s[PREV_X], s[PREV_Y] = watch._prev
    s[SINCE], s[SINCE_F] = watch._since, watch._since_f
    o = watch._obj
    s[LENGTH], s[MAX_FORCE], s[STIFFNESS], s[BETA], s[A] = o.length, o.max_force, o.stiffness, watch._beta, watch._a
    s[T_MAX], s[F_LO], s[F_HI] = watch._limits
    s[NEED], s[NEED_F], s[EXPLAIN] = watch._need, watch._need_f, watch._explain
    return s


@njit
def rival_start(s: np.ndarray, until: float, baseline: float) -> None:
    """`RivalWatch.start`: watch from the next reading until `until`, the partner torque's
    baseline `baseline`."""
    s[UNTIL] = until
    s[TP0] = baseline
    s[F] = s[TP] = math.nan
    s[D] = 0.0
    s[PREV_T], s[PREV_X], s[PREV_Y] = math.nan, 0.0, 0.0
    s[SINCE] = s[SINCE_F] = math.inf


@njit
def rival_push(s: np.ndarray, t: float, x: float, y: float, theta: float, force: float, torque: float,
               lateral: float) -> bool:
    """`RivalWatch.push`: one fresh reading with the own pose; True once the partner has shown a
    leader's signature for its hold."""
    max_force, stiffness = s[MAX_FORCE], s[STIFFNESS]
    tp = rod_length(s[LENGTH], max_force, stiffness, force) * lateral - torque
    t0, x0, y0 = s[PREV_T], s[PREV_X], s[PREV_Y]
    s[PREV_T], s[PREV_X], s[PREV_Y] = t, x, y
    if s[F] != s[F]:
        s[F], s[TP] = force, tp
    else:
        a = s[A]
        s[F] += a * (force - s[F])
        s[TP] += a * (tp - s[TP])
        h = theta + s[BETA]
        s[D] = s[D] * math.exp(-(t - t0) / s[EXPLAIN]) + (x - x0) * math.cos(h) + (y - y0) * math.sin(h)
    t_max, f_lo, f_hi = s[T_MAX], s[F_LO], s[F_HI]
    slack = axial_slope(max_force, stiffness, s[F]) * s[D]
    if slack < 0.0:
        f_lo += slack
    else:
        f_hi += slack
    if abs(s[TP] - s[TP0]) > t_max:
        s[SINCE] = pmin(s[SINCE], t)
    else:
        s[SINCE] = math.inf
    if not f_lo < s[F] < f_hi:
        s[SINCE_F] = pmin(s[SINCE_F], t)
    else:
        s[SINCE_F] = math.inf
    return t - s[SINCE] >= s[NEED] - 1e-9 or t - s[SINCE_F] >= s[NEED_F] - 1e-9
