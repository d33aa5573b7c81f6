"""The follower's PPC (`ltlcraft.sim.follower.PPC`, with its `CoastBudget`) compiled: `command`,
`coast`, `start` and `warm_start`, the same operations as the reference (so the same bits).

State: one float64 vector, the PPC's variables then its constants; `budget` 0 means no coast cap
(a PPC built without a `CoastBudget`).
"""
from __future__ import annotations

import math

import numpy as np

from ltlcraft.sim.fast.jit import njit
from ltlcraft.sim.fast.pymath import pmax, pmin
from ltlcraft.sim.follower import PPC, STALE_HOLD, STALE_RAMP, WARM_SHARE, XI_CLIP

# variables
F, TQ, RHO_F, RHO_TAU, SPAN_F, SPAN_TAU, VIOLATIONS, XI_MAX, FRESH_U, FRESH_R = range(10)
# constants: the law (`PPC._law`), the filters, the coast budget
F_D, GAIN_U, GAIN_R, UM, RM, DECAY, RHO_F_INF, RHO_TAU_INF, LOW_A, AVG_B = range(10, 20)
BUDGET, MAX_FORCE, STIFFNESS, LAG, MAX_ACCEL, X_LOW, X_HIGH = range(20, 27)
SIZE = 27


def ppc_state(ppc: PPC) -> np.ndarray:
    """The kernel state equal to a reference `PPC`'s current state."""
    s = np.zeros(SIZE)
    s[F], s[TQ], s[RHO_F], s[RHO_TAU] = ppc.f, ppc.tq, ppc.rho_f, ppc.rho_tau
    s[SPAN_F], s[SPAN_TAU] = ppc._rho_f_span, ppc._rho_tau_span
    s[VIOLATIONS], s[XI_MAX] = ppc.violations, ppc.xi_max
    s[FRESH_U], s[FRESH_R] = ppc._fresh
    f_d, gain_u, gain_r, um, _, rm, _, decay, rho_f_inf, rho_tau_inf = ppc._law
    s[F_D], s[GAIN_U], s[GAIN_R], s[UM], s[RM] = f_d, gain_u, gain_r, um, rm
    s[DECAY], s[RHO_F_INF], s[RHO_TAU_INF], s[LOW_A], s[AVG_B] = decay, rho_f_inf, rho_tau_inf, ppc._a, ppc._b
    b = ppc._budget
    if b is not None:
        s[BUDGET], s[MAX_FORCE], s[STIFFNESS] = 1.0, b.obj.max_force, b.obj.stiffness
        s[LAG], s[MAX_ACCEL] = b.lag, b.max_accel
        s[X_LOW], s[X_HIGH] = b._x_low, b._x_high
    return s


@njit
def stale_scale(age: float, hold: float) -> float:
    """`ltlcraft.sim.follower.stale_scale`."""
    if age <= hold:
        return 1.0
    return pmax(0.0, 1.0 - (age - hold) / STALE_RAMP)


@njit
def ppc_start(s: np.ndarray, force: float, torque: float, rho_f0: float, rho_tau0: float) -> None:
    """`PPC.start`."""
    s[F], s[TQ] = force, torque
    s[FRESH_U] = s[FRESH_R] = 0.0
    s[SPAN_F] = pmax(rho_f0, s[RHO_F]) - s[RHO_F_INF]
    s[SPAN_TAU] = pmax(rho_tau0, s[RHO_TAU]) - s[RHO_TAU_INF]
    s[RHO_F] = s[RHO_F_INF] + s[SPAN_F]
    s[RHO_TAU] = s[RHO_TAU_INF] + s[SPAN_TAU]


@njit
def ppc_warm_start(s: np.ndarray, force: float, torque: float) -> None:
    """`PPC.warm_start`."""
    ppc_start(s, force, torque, pmax(s[RHO_F_INF], (force - s[F_D]) / WARM_SHARE),
              pmax(s[RHO_TAU_INF], abs(torque) / WARM_SHARE))


@njit
def ppc_command(s: np.ndarray, force: float, torque: float) -> tuple[float, float]:
    """`PPC.command`: (u^e, r) for a fresh sample; advances the filter and the funnels."""
    um, rm = s[UM], s[RM]
    a = s[LOW_A]
    f = s[F] + a * (force - s[F])
    tq = s[TQ] + a * (torque - s[TQ])
    s[F], s[TQ] = f, tq
    xf = 2.0 * (f - s[F_D]) / s[RHO_F] - 1.0
    xt = tq / s[RHO_TAU]
    axf, axt = abs(xf), abs(xt)
    m = axf if axf > axt else axt
    if m > s[XI_MAX]:
        s[XI_MAX] = m
    if m >= 1.0:
        s[VIOLATIONS] += 1.0
        xf = pmax(-XI_CLIP, pmin(XI_CLIP, xf))
        xt = pmax(-XI_CLIP, pmin(XI_CLIP, xt))
    u = s[GAIN_U] * math.atanh(xf)
    r = s[GAIN_R] * math.atanh(xt)
    u = um if u > um else (-um if u < -um else u)
    r = rm if r > rm else (-rm if r < -rm else r)
    d = s[DECAY]
    span_f = s[SPAN_F] = s[SPAN_F] * d
    span_tau = s[SPAN_TAU] = s[SPAN_TAU] * d
    s[RHO_F] = s[RHO_F_INF] + span_f
    s[RHO_TAU] = s[RHO_TAU_INF] + span_tau
    b = s[AVG_B]
    uf, rf = s[FRESH_U], s[FRESH_R]
    s[FRESH_U], s[FRESH_R] = uf + b * (u - uf), rf + b * (r - rf)
    return u, r


@njit
def _travel(s: np.ndarray, force: float) -> float:
    share = pmax(-0.99, pmin(0.99, force / s[MAX_FORCE]))
    return s[MAX_FORCE] / s[STIFFNESS] * math.atanh(share)


@njit
def budget_cap(s: np.ndarray, force: float, toward: bool) -> float:
    """`CoastBudget.cap`: the largest coasted speed from the last fresh F."""
    x = _travel(s, force)
    room = s[X_HIGH] - x if toward else x - s[X_LOW]
    if room <= 0.0:
        return 0.0
    lead = s[LAG] + STALE_HOLD
    a = s[MAX_ACCEL]
    linear = room / (lead + 0.5 * STALE_RAMP)
    quadratic = a * (math.sqrt(lead * lead + 2.0 * room / a) - lead)
    return pmin(linear, quadratic)


@njit
def ppc_coast(s: np.ndarray, age: float) -> tuple[float, float]:
    """`PPC.coast`: (u^e, r) on stale data `age` s old."""
    d = s[DECAY]
    s[SPAN_F] *= d
    s[SPAN_TAU] *= d
    s[RHO_F] = s[RHO_F_INF] + s[SPAN_F]
    s[RHO_TAU] = s[RHO_TAU_INF] + s[SPAN_TAU]
    k = stale_scale(age, STALE_HOLD)
    u, r = s[FRESH_U], s[FRESH_R]
    if s[BUDGET] != 0.0:
        cap = budget_cap(s, s[F], u > 0.0)
        u = pmax(-cap, pmin(cap, u))
    return k * u, k * r
