"""One robot's decision logic (`ltlcraft.sim.agent.Controller`) compiled: the mode handlers LEAD,
ALIGN, SPIN, WAIT, FOLLOW and the first step, operation for operation (so the same bits).

An agent is a tuple of arrays (`Agent`): its own state vector, its PPC, tone detector, claim
detector, rival watch and driver (`ltlcraft.sim.fast.follower`, `.sense`, `.drive`), and its own
plan (the regions of its waypoints, their services and centres, local to the agent: it holds
nothing of the partner's). The handlers read only the agent's own observation, as the reference.

Events are rows appended to the step's event buffer (`EVENT_*` kinds, payload floats); where the
reference drops the events it was handed (a leader that backs off in the step it claimed) the
rows are cut back to where the step began.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from ltlcraft.sim import agent as ref
from ltlcraft.sim.fast import claim, drive, follower, rival, spring, tone
from ltlcraft.sim.fast.jit import inline, njit, objmode, with_python
from ltlcraft.sim.fast.pymath import hypot, pmax, pmin
from ltlcraft.sim.racing import TIE_OFFSET
from ltlcraft.vocab import EventKind, Mode

# modes: indices into `ltlcraft.trace.MODES` (= tuple(Mode))
LEAD, ALIGN, SPIN, WAIT, FOLLOW = (list(Mode).index(m) for m in (Mode.LEAD, Mode.ALIGN, Mode.SPIN, Mode.WAIT,
                                                                Mode.FOLLOW))
#: Event kinds: indices into `EVENT_KINDS`.
EVENT_KINDS: tuple[EventKind, ...] = tuple(EventKind)
EV_LEAD, EV_ARRIVE, EV_PROVIDE, EV_SPIN_START, EV_SPIN_END, EV_SYNC, EV_CLAIM, EV_YIELD, EV_LOST = (
    EVENT_KINDS.index(k) for k in (EventKind.LEAD, EventKind.ARRIVE, EventKind.PROVIDE, EventKind.SPIN_START,
                                   EventKind.SPIN_END, EventKind.SYNC_DETECTED, EventKind.CLAIM, EventKind.YIELD,
                                   EventKind.CONTACT_LOST))
#: `yield` causes, by code.
CAUSES = ("felt", "moved", "rival", "stuck")
FELT, MOVED, RIVAL, STUCK = range(4)
#: An event row: step, agent, kind, then up to EVENT_DATA payload floats.
EVENT_DATA = 7
EVENT_ROW = 3 + EVENT_DATA

# the agent's variables
(MODE, FIRST, INDEX, N_LED, BACKED_OFF, TQ, HOLD_UNTIL, SPIN_T0, T_CLAIM, RACE_C, RACE_N, RACE_D, RACE_AT,
 ANCHOR_X, ANCHOR_Y, ANCHOR_TH, ANCHOR_T, MOVED_FLAG, LAST_STAMP, REF_X, REF_Y, REF_TH, REF_COS, REF_SIN, REF_KF,
 REF_KT, REF_L, RETRIES, T_DECIDE, QUIET, KEY) = range(31)
# its constants
(DIR, DT, STALE_AFTER, R_TURN, SPIN_FOR, FILTER_A, U_BAND, R_BAND, C_CAP, PARTNER_BY, FAIRNESS, STALL_AFTER,
 BETA, W1, W2, T_SYN, F_SYN, ALIGN_TORQUE, ALIGN_GAIN, ALIGN_HOLD, SPIN_AMP, CLAIM_C0, CLAIM_SLOT, CLAIM_ARM,
 RHO_F0, RHO_TAU0, N_PREFIX, N_SUFFIX, TORSION, KAPPA, MAX_FORCE, STIFFNESS, LENGTH) = range(31, 64)
SIZE = 64

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_INF = math.inf
WAIT_DEADBAND, WAIT_MOVED, WAIT_WINDOW = ref.WAIT_DEADBAND, ref.WAIT_MOVED, ref.WAIT_WINDOW
STALL_MOVE, STALL_TURN, SYNC_RETRIES = ref.STALL_MOVE, ref.STALL_TURN, ref.SYNC_RETRIES
ALIGN_BUDGET, RETRY_MARGIN, CLAIM_DEFER = ref.ALIGN_BUDGET, ref.RETRY_MARGIN, ref.CLAIM_DEFER
RIVAL_WINDOW, LEAD_HELD = ref.RIVAL_WINDOW, ref.LEAD_HELD


def agent_state(c: ref.Controller) -> np.ndarray:
    """The state vector equal to a reference `Controller` that has not stepped yet."""
    s = np.zeros(SIZE)
    p, g, o = c._proto, c._g, c._obj
    s[MODE] = list(Mode).index(c.mode)
    s[FIRST] = 1.0
    s[INDEX], s[N_LED], s[BACKED_OFF], s[TQ] = c.index, c.n_led, c._backed_off, c._tq
    s[HOLD_UNTIL], s[SPIN_T0], s[T_CLAIM] = c._hold_until, c._spin_t0, c._t_claim
    s[ANCHOR_X:ANCHOR_T + 1] = c._anchor
    s[MOVED_FLAG], s[LAST_STAMP] = c._moved, c._last_stamp
    s[REF_X:REF_L + 1] = c._ref
    s[RETRIES], s[T_DECIDE], s[QUIET] = c._retries, c._t_decide, c._quiet
    s[DIR], s[DT], s[STALE_AFTER], s[R_TURN], s[SPIN_FOR] = c._dir, c._dt, c._stale_after, c._r_turn, c._spin_for
    s[FILTER_A], s[U_BAND], s[R_BAND], s[C_CAP], s[PARTNER_BY] = c._a, c._u_band, c._r_band, c._c_cap, c._partner_by
    s[FAIRNESS], s[STALL_AFTER], s[BETA] = c.fairness, c._stall_after, c._beta
    s[W1], s[W2], s[T_SYN], s[F_SYN] = p.w1, p.w2, p.t_syn, p.f_syn
    s[ALIGN_TORQUE], s[ALIGN_GAIN] = g.align_torque, g.align_gain
    s[ALIGN_HOLD], s[SPIN_AMP] = g.align_hold, g.spin_amplitude
    s[CLAIM_C0], s[CLAIM_SLOT], s[CLAIM_ARM] = g.claim_c0, g.claim_slot, g.claim_arm
    s[RHO_F0], s[RHO_TAU0] = g.rho_f0, g.rho_tau0
    s[N_PREFIX], s[N_SUFFIX] = len(c._prefix), len(c._suffix)
    s[TORSION], s[KAPPA], s[MAX_FORCE], s[STIFFNESS], s[LENGTH] = o.torsion, o.kappa, o.max_force, o.stiffness, o.length
    return s


# -- plan ---------------------------------------------------------------------------------------
@njit
def waypoint(a: np.ndarray, i: int) -> int:
    """The position in the agent's plan arrays of the i-th waypoint of its infinite word."""
    n = int(a[N_PREFIX])
    return i if i < n else n + (i - n) % int(a[N_SUFFIX])


@njit
def cycles_done(a: np.ndarray) -> int:
    """`Controller.cycles_done`."""
    return max(0, int(a[INDEX]) - int(a[N_PREFIX])) // int(a[N_SUFFIX])


@njit
def _loses_ties(a: np.ndarray) -> bool:
    return a[N_LED] > 0.0 or a[BACKED_OFF] != 0.0


@njit
def _event(ev: np.ndarray, n: np.ndarray, kind: int, d0: float = 0.0, d1: float = 0.0, d2: float = 0.0,
           d3: float = 0.0, d4: float = 0.0, d5: float = 0.0) -> None:
    """Append an event row (its step and agent are filled in by the world)."""
    row = ev[n[0]]
    row[2], row[3], row[4], row[5], row[6], row[7], row[8] = kind, d0, d1, d2, d3, d4, d5
    n[0] += 1


@njit
def _race_event(a: np.ndarray, ev: np.ndarray, n: np.ndarray, kind: int) -> None:
    _event(ev, n, kind, a[RACE_C], a[RACE_N], a[RACE_D], a[RACE_AT])


# -- the components, through the agent tuple ------------------------------------------------------
# `Agent` = (state, ppc, plan regions, plan services, centres, *sense arrays, *drive arrays): see
# `agent_arrays`. The adapters below are the only code that knows where each component sits.
_S, _PPC, _WP, _SVC, _CEN = 0, 1, 2, 3, 4


@njit
def _enter(a: np.ndarray, mode: int) -> None:
    a[MODE] = mode


@inline
def _law(ag, age: float, force: float, torque: float) -> tuple[float, float]:
    """`Controller._law`: the PPC on fresh data, its bounded coast on stale."""
    if age > ag[_S][STALE_AFTER]:
        return follower.ppc_coast(ag[_PPC], age)
    return follower.ppc_command(ag[_PPC], force, torque)


@inline
def _ppc(ag, t: float, stamp: float, force: float, torque: float) -> tuple[float, float]:
    u, r = _law(ag, t - stamp, force, torque)
    return ag[_S][DIR] * u, r


@inline
def _hold(ag, age: float, force: float, torque: float) -> tuple[float, float]:
    """`Controller._hold`: the PPC outside the waiting deadband."""
    a = ag[_S]
    u, r = _law(ag, age, force, torque)
    ub, rb = a[U_BAND], a[R_BAND]
    u = u - ub if u > ub else (u + ub if u < -ub else 0.0)
    r = r - rb if r > rb else (r + rb if r < -rb else 0.0)
    return a[DIR] * u, r


@inline
def _region(ag, i: int) -> int:
    """The region (index into the agent's own regions) of the plan's i-th waypoint."""
    return int(ag[_WP][waypoint(ag[_S], i)])


@inline
def _begin(ag, t: float, x: float, y: float, theta: float, force: float, torque: float) -> int:
    """`Controller._begin`: plan the leg to the next waypoint; its region."""
    region = _region(ag, int(ag[_S][INDEX]))
    cen = ag[_CEN]
    drive_begin(ag, t, x, y, theta, force, torque, cen[region, 0], cen[region, 1])
    return region


@njit
def _anchor(a: np.ndarray, x: float, y: float, theta: float, t: float) -> None:
    a[ANCHOR_X], a[ANCHOR_Y], a[ANCHOR_TH], a[ANCHOR_T] = x, y, theta, t


@njit
def _discount_from(a: np.ndarray, x: float, y: float, theta: float, force: float, torque: float) -> None:
    """`Controller._discount_from`."""
    psi = spring.joint_angle(a[KAPPA], a[TORSION], torque)
    h = theta + a[BETA]
    a[REF_X], a[REF_Y], a[REF_TH], a[REF_COS], a[REF_SIN] = x, y, theta, math.cos(h), math.sin(h)
    a[REF_KF] = spring.axial_slope(a[MAX_FORCE], a[STIFFNESS], force)
    a[REF_KT] = a[TORSION] * (1.0 + 3.0 * a[KAPPA] * psi * psi)
    a[REF_L] = spring.rod_length(a[LENGTH], a[MAX_FORCE], a[STIFFNESS], force)


@njit
def _claim_time(t_sync: float, c: float, c0: float, slot: float, led_last: bool) -> float:
    """`ltlcraft.sim.racing.claim_time`."""
    return t_sync + c0 + slot * math.ceil(c / slot - 1e-12) + (TIE_OFFSET * slot if led_last else 0.0)


@inline
def _enter_wait(ag, t: float, x: float, y: float, theta: float, force: float, torque: float,
                t_sync: float) -> None:
    """`Controller._enter_wait`: C_i from own data at the own sync instant, the claim scheduled;
    the race's figures left in RACE_* for the event."""
    a = ag[_S]
    region = _region(ag, int(a[INDEX]))
    gx, gy = ag[_CEN][region, 0], ag[_CEN][region, 1]
    d = hypot(gx - x, gy - y)
    c = a[W1] * d + a[W2] * a[N_LED]
    a[T_CLAIM] = _claim_time(t_sync, pmin(c, a[C_CAP]), a[CLAIM_C0], a[CLAIM_SLOT], _loses_ties(a))
    a[T_DECIDE] = t_sync + a[PARTNER_BY] if a[N_LED] >= a[FAIRNESS] else _INF
    claim_reset(ag, t_sync + a[CLAIM_ARM])
    _anchor(a, x, y, theta, t)
    a[MOVED_FLAG] = 0.0
    _discount_from(a, x, y, theta, force, torque)
    _enter(a, WAIT)
    a[RACE_C], a[RACE_N], a[RACE_D], a[RACE_AT] = c, a[N_LED], d, a[T_CLAIM]


@inline
def _yield(ag, ev: np.ndarray, n: np.ndarray, t: float, x: float, y: float, theta: float, force: float,
           torque: float, stamp: float, cause: int) -> tuple[float, float]:
    """`Controller._yield`: follow from now on (event `yield` with its cause)."""
    a = ag[_S]
    if cause == RIVAL or cause == STUCK:
        a[BACKED_OFF] = 1.0
    elif a[MODE] != LEAD:
        a[BACKED_OFF] = 0.0
    a[N_LED] = 0.0
    a[RETRIES] = 0.0
    _enter(a, FOLLOW)
    tone_reset(ag)
    _anchor(a, x, y, theta, t)
    u, r = _ppc(ag, t, stamp, force, torque)
    _event(ev, n, EV_YIELD, cause)
    return u, r


# -- the mode handlers ----------------------------------------------------------------------------
@inline
def _follow(ag, ev: np.ndarray, n: np.ndarray, t: float, x: float, y: float, theta: float, force: float,
            torque: float, lateral: float, stamp: float) -> tuple[float, float]:
    """`Controller._follow`."""
    a = ag[_S]
    age = t - stamp
    t_hat = tone_push(ag, t, lateral, age <= a[STALE_AFTER])
    if t_hat != t_hat:                               # None
        if (abs(x - a[ANCHOR_X]) > STALL_MOVE or abs(y - a[ANCHOR_Y]) > STALL_MOVE
                or abs(theta - a[ANCHOR_TH]) > STALL_TURN):
            _anchor(a, x, y, theta, t)
        elif t - a[ANCHOR_T] > a[STALL_AFTER]:
            _enter_wait(ag, t, x, y, theta, force, torque, t)
            u, r = _ppc(ag, t, stamp, force, torque)
            _event(ev, n, EV_SYNC, t, a[RACE_C], a[RACE_N], a[RACE_D], a[RACE_AT], 1.0)
            return u, r
        u, r = _law(ag, age, force, torque)
        return a[DIR] * u, r
    a[BACKED_OFF] = 0.0
    _enter_wait(ag, t, x, y, theta, force, torque, t_hat)
    u, r = _ppc(ag, t, stamp, force, torque)
    _event(ev, n, EV_SYNC, t_hat, a[RACE_C], a[RACE_N], a[RACE_D], a[RACE_AT], 0.0)
    return u, r


@inline
def _lead(ag, ev: np.ndarray, n: np.ndarray, base: int, t: float, x: float, y: float, theta: float,
          force: float, torque: float, lateral: float, stamp: float) -> tuple[float, float]:
    """`Controller._lead`; the events handed in are the rows from `base` on."""
    a = ag[_S]
    age = t - stamp
    stale = age > a[STALE_AFTER]
    if t < rival_until(ag) and not stale and rival_push(ag, t, x, y, theta, force, torque, lateral):
        rival_stop(ag)
        follower.ppc_warm_start(ag[_PPC], force, torque)
        n[0] = base                                  # the reference returns the yield alone
        return _yield(ag, ev, n, t, x, y, theta, force, torque, stamp, RIVAL)
    code, cu, cr = drive_command(ag, t, x, y, theta, force, torque, stale)
    if drive_stuck(ag) and code != drive.ARRIVED:
        follower.ppc_warm_start(ag[_PPC], force, torque)
        n[0] = base
        return _yield(ag, ev, n, t, x, y, theta, force, torque, stamp, STUCK)
    if code != drive.ARRIVED:
        if (abs(x - a[ANCHOR_X]) > STALL_MOVE or abs(y - a[ANCHOR_Y]) > STALL_MOVE
                or abs(theta - a[ANCHOR_TH]) > STALL_TURN):
            _anchor(a, x, y, theta, t)
        elif t - a[ANCHOR_T] > LEAD_HELD and drive_planned(ag):
            follower.ppc_warm_start(ag[_PPC], force, torque)
            n[0] = base
            return _yield(ag, ev, n, t, x, y, theta, force, torque, stamp, RIVAL)
        if stale:
            k = follower.stale_scale(age, 0.0)
            return k * cu, k * cr
        return cu, cr
    i = int(a[INDEX])
    region = _region(ag, i)
    service = int(ag[_SVC][waypoint(a, i)])
    a[INDEX] = i + 1
    a[QUIET] = t
    _enter(a, ALIGN)
    a[TQ] = torque
    a[HOLD_UNTIL] = _INF
    _event(ev, n, EV_ARRIVE, region)
    if service >= 0:
        _event(ev, n, EV_PROVIDE, region, service)
    return 0.0, 0.0


@inline
def _spin(ag, ev: np.ndarray, n: np.ndarray, t: float, x: float, y: float, theta: float, force: float,
          torque: float, stamp: float) -> tuple[float, float]:
    """`Controller._spin`: the profile's exact one-step heading increment as the turn rate."""
    a = ag[_S]
    dt = a[DT]
    tau = t - a[SPIN_T0]
    if tau < a[T_SYN] - 1e-9:
        amp, f_syn = a[SPIN_AMP], a[F_SYN]
        step = (0.0 + amp * math.sin(2.0 * math.pi * f_syn * (tau + dt))) - (0.0 + amp * math.sin(
            2.0 * math.pi * f_syn * tau))
        return 0.0, step / dt
    if tau < a[SPIN_FOR] - 1e-9:
        return 0.0, 0.0
    _enter_wait(ag, t, x, y, theta, force, torque, t)
    follower.ppc_warm_start(ag[_PPC], force, torque)
    u, r = _ppc(ag, t, stamp, force, torque)
    _race_event(a, ev, n, EV_SPIN_END)
    return u, r


@inline
def _align(ag, ev: np.ndarray, n: np.ndarray, t: float, x: float, y: float, theta: float, force: float,
           torque: float, stamp: float) -> tuple[float, float]:
    """`Controller._align`: turn in place until the own joint is relaxed, then hold still."""
    a = ag[_S]
    tq = a[TQ] = a[TQ] + a[FILTER_A] * (torque - a[TQ])
    if a[HOLD_UNTIL] == _INF:
        if abs(tq) >= a[ALIGN_TORQUE]:
            rm = a[R_TURN]
            return 0.0, pmax(-rm, pmin(rm, a[ALIGN_GAIN] * tq))
        a[HOLD_UNTIL] = t + a[ALIGN_HOLD]
    if t < a[HOLD_UNTIL] - 1e-9:
        return 0.0, 0.0
    _enter(a, SPIN)
    a[SPIN_T0] = t
    _event(ev, n, EV_SPIN_START)
    return _spin(ag, ev, n, t, x, y, theta, force, torque, stamp)


@njit
def _realign(a: np.ndarray, torque: float) -> tuple[float, float]:
    """`Controller._realign`: ALIGN, then SPIN again (a sync retry)."""
    _enter(a, ALIGN)
    a[TQ] = torque
    a[HOLD_UNTIL] = _INF
    return 0.0, 0.0


@inline
def _wait(ag, ev: np.ndarray, n: np.ndarray, base: int, t: float, x: float, y: float, theta: float,
          force: float, torque: float, lateral: float, stamp: float) -> tuple[float, float]:
    """`Controller._wait`."""
    a = ag[_S]
    if stamp != a[LAST_STAMP]:
        a[LAST_STAMP] = stamp
        d = (x - a[REF_X]) * a[REF_COS] + (y - a[REF_Y]) * a[REF_SIN]
        dt_q = a[REF_KT] * (theta - a[REF_TH])
        if claim_push(ag, t, force - a[REF_KF] * d, torque + dt_q, lateral + dt_q / a[REF_L]):
            return _yield(ag, ev, n, t, x, y, theta, force, torque, stamp, FELT)
    ax, ay, at = a[ANCHOR_X], a[ANCHOR_Y], a[ANCHOR_T]
    if t >= a[T_DECIDE] and a[MOVED_FLAG] == 0.0:
        a[T_DECIDE] = a[T_CLAIM] = _INF
        if (a[RETRIES] < SYNC_RETRIES
                and t + ALIGN_BUDGET + a[SPIN_FOR] <= a[QUIET] + a[STALL_AFTER] - RETRY_MARGIN):
            a[RETRIES] += 1.0
            return _realign(a, torque)
    if t < a[T_CLAIM] - 1e-9:
        if t - at >= WAIT_WINDOW:
            moved = hypot(x - ax, y - ay) > WAIT_MOVED
            a[MOVED_FLAG] = 1.0 if moved else 0.0
            _anchor(a, x, y, theta, t)
            if moved and a[T_CLAIM] == _INF:
                return _yield(ag, ev, n, t, x, y, theta, force, torque, stamp, MOVED)
        return _hold(ag, t - stamp, force, torque)
    if a[MOVED_FLAG] != 0.0 or hypot(x - ax, y - ay) > WAIT_MOVED:
        return _yield(ag, ev, n, t, x, y, theta, force, torque, stamp, MOVED)
    if claim_building(ag) and t < a[T_CLAIM] + CLAIM_DEFER:
        return _hold(ag, t - stamp, force, torque)
    region = _begin(ag, t, x, y, theta, force, torque)
    if not drive_planned(ag):
        a[T_CLAIM] = a[T_DECIDE] = _INF
        return _hold(ag, t - stamp, force, torque)
    _race_event(a, ev, n, EV_CLAIM)
    a[RETRIES] = 0.0
    if _loses_ties(a):
        f_w, t_w, l_w = claim_level(ag)
        rival_start(ag, t + RIVAL_WINDOW,
                    spring.rod_length(a[LENGTH], a[MAX_FORCE], a[STIFFNESS], f_w) * l_w - t_w)
    a[BACKED_OFF] = 0.0
    a[N_LED] += 1.0
    _anchor(a, x, y, theta, t)
    _enter(a, LEAD)
    _event(ev, n, EV_LEAD, region)
    return _lead(ag, ev, n, base, t, x, y, theta, force, torque, lateral, stamp)


@inline
def _first(ag, ev: np.ndarray, n: np.ndarray, base: int, t: float, x: float, y: float, theta: float,
           force: float, torque: float, lateral: float, stamp: float) -> tuple[float, float]:
    """`Controller._first`: the initial leader announces its leg; the follower opens its funnels cold."""
    a = ag[_S]
    a[FIRST] = 0.0
    if a[MODE] == LEAD:
        _anchor(a, x, y, theta, t)
        region = _begin(ag, t, x, y, theta, force, torque)
        _event(ev, n, EV_LEAD, region)
        return _lead(ag, ev, n, base, t, x, y, theta, force, torque, lateral, stamp)
    follower.ppc_start(ag[_PPC], force, torque, a[RHO_F0], a[RHO_TAU0])
    _anchor(a, x, y, theta, t)
    _enter(a, FOLLOW)
    return _follow(ag, ev, n, t, x, y, theta, force, torque, lateral, stamp)


@inline
def act(ag, ev: np.ndarray, n: np.ndarray, t: float, x: float, y: float, theta: float, force: float,
        torque: float, lateral: float, stamp: float) -> tuple[float, float]:
    """One step of the agent (`Controller.act`): its command; its events appended from row n[0]."""
    a = ag[_S]
    base = n[0]
    if a[FIRST] != 0.0:
        return _first(ag, ev, n, base, t, x, y, theta, force, torque, lateral, stamp)
    mode = a[MODE]
    if mode == FOLLOW:
        return _follow(ag, ev, n, t, x, y, theta, force, torque, lateral, stamp)
    if mode == WAIT:
        return _wait(ag, ev, n, base, t, x, y, theta, force, torque, lateral, stamp)
    if mode == LEAD:
        return _lead(ag, ev, n, base, t, x, y, theta, force, torque, lateral, stamp)
    if mode == ALIGN:
        return _align(ag, ev, n, t, x, y, theta, force, torque, stamp)
    return _spin(ag, ev, n, t, x, y, theta, force, torque, stamp)


# -- the components' adapters ----------------------------------------------------------------------
# positions in `Agent` of the sense components (after state, PPC and plan)
_TONE, _TONE_WIN, _TONE_HIST, _CLAIM, _RIVAL = 5, 6, 7, 8, 9


@inline
def tone_push(ag, t: float, value: float, fresh: bool) -> float:
    return tone.tone_push(ag[_TONE], ag[_TONE_WIN], ag[_TONE_HIST], t, value, fresh)


@inline
def tone_reset(ag) -> None:
    tone.tone_reset(ag[_TONE])


@inline
def tone_c(ag) -> float:
    """The tone index C_ML of the last window (`ToneDetector.c`)."""
    return ag[_TONE][tone.C]


@inline
def claim_push(ag, t: float, force: float, torque: float, lateral: float) -> bool:
    return claim.claim_push(ag[_CLAIM], t, force, torque, lateral)


@inline
def claim_reset(ag, arm_t: float) -> None:
    claim.claim_reset(ag[_CLAIM], arm_t)


@inline
def claim_building(ag) -> bool:
    return ag[_CLAIM][claim.BUILDING] != 0.0


@inline
def claim_level(ag) -> tuple[float, float, float]:
    return claim.claim_level(ag[_CLAIM])


@inline
def rival_until(ag) -> float:
    return ag[_RIVAL][rival.UNTIL]


@inline
def rival_stop(ag) -> None:
    ag[_RIVAL][rival.UNTIL] = -_INF


@inline
def rival_push(ag, t: float, x: float, y: float, theta: float, force: float, torque: float, lateral: float) -> bool:
    return rival.rival_push(ag[_RIVAL], t, x, y, theta, force, torque, lateral)


@inline
def rival_start(ag, until: float, baseline: float) -> None:
    rival.rival_start(ag[_RIVAL], until, baseline)


# positions in `Agent` of the driver's arrays (`ltlcraft.sim.fast.drive.DriveState`)
_DRIVE, _PATHS, _OFFSETS, _ROUTE = 10, 11, 12, 13
#: Room in the driver's arrays: path samples (1 cm apart: 655 m of manoeuvre a leg), runs, targets.
PATH_ROOM, RUN_ROOM, ROUTE_ROOM = 1 << 16, 256, 1024
#: Each running agent's planning context (arena, roadmap, radii: Python objects the compiled code
#: cannot hold), by the key in its state vector; `ltlcraft.sim.fast.run` registers and removes them.
PLANNING: dict[int, drive.Planning] = {}


def _state(key: float, s: np.ndarray, paths: np.ndarray, offsets: np.ndarray,
           route: np.ndarray) -> tuple[drive.Planning, drive.DriveState]:
    return PLANNING[int(key)], drive.DriveState(s, paths, offsets, route)


def _same_arrays(old: drive.DriveState, new: drive.DriveState) -> None:
    """The compiled code holds the arrays it passed in: a plan must fit them (PATH_ROOM ...)."""
    if any(a is not b for a, b in zip(old, new, strict=True)):
        msg = f"a leg's manoeuvre needs more than the compiled path's room ({PATH_ROOM} samples, {ROUTE_ROOM} targets)"
        raise RuntimeError(msg)


def _py_plan(key: float, s: np.ndarray, paths: np.ndarray, offsets: np.ndarray, route: np.ndarray,
             t: float) -> None:
    """`drive.drive_plan` into the agent's own arrays (called from compiled code)."""
    planning, st = _state(key, s, paths, offsets, route)
    _same_arrays(st, drive.drive_plan(st, planning, t))


def _py_begin(key: float, s: np.ndarray, paths: np.ndarray, offsets: np.ndarray, route: np.ndarray, t: float,
              x: float, y: float, theta: float, force: float, torque: float, gx: float, gy: float) -> None:
    """`drive.drive_begin` into the agent's own arrays (called from compiled code)."""
    planning, st = _state(key, s, paths, offsets, route)
    _same_arrays(st, drive.drive_begin(st, planning, t, x, y, theta, force, torque, (gx, gy)))


@inline
def drive_command(ag, t: float, x: float, y: float, theta: float, force: float, torque: float,
                  stale: bool) -> tuple[int, float, float]:
    """`Driver.command` (status OK or ARRIVED, and the command), each plan it needs made in Python."""
    return _drive_command(ag[_S][KEY], ag[_DRIVE], ag[_PATHS], ag[_OFFSETS], ag[_ROUTE], t, x, y, theta, force,
                          torque, stale)


@with_python
def _drive_command(key: float, s: np.ndarray, paths: np.ndarray, offsets: np.ndarray, route: np.ndarray, t: float,
                   x: float, y: float, theta: float, force: float, torque: float,
                   stale: bool) -> tuple[int, float, float]:
    """`drive_command` on the driver's own arrays (a function of its own: it holds an objmode block)."""
    code, u, r = drive.drive_command(s, paths, offsets, route, t, x, y, theta, force, torque, stale)
    while code == drive.PLAN:
        with objmode():
            _py_plan(key, s, paths, offsets, route, t)
        code, u, r = drive.drive_resume(s, paths, offsets, route, t, x, y, theta)
    return code, u, r


@inline
def drive_begin(ag, t: float, x: float, y: float, theta: float, force: float, torque: float, gx: float,
                gy: float) -> None:
    """`Driver.begin` (in Python: the route and the first plan)."""
    _drive_begin(ag[_S][KEY], ag[_DRIVE], ag[_PATHS], ag[_OFFSETS], ag[_ROUTE], t, x, y, theta, force, torque, gx, gy)


@with_python
def _drive_begin(key: float, s: np.ndarray, paths: np.ndarray, offsets: np.ndarray, route: np.ndarray, t: float,
                 x: float, y: float, theta: float, force: float, torque: float, gx: float, gy: float) -> None:
    with objmode():
        _py_begin(key, s, paths, offsets, route, t, x, y, theta, force, torque, gx, gy)


@inline
def drive_planned(ag) -> bool:
    return drive.drive_planned(ag[_DRIVE])


@inline
def drive_stuck(ag) -> bool:
    return drive.drive_stuck(ag[_DRIVE])


def agent_arrays(c: ref.Controller, key: int, wp: np.ndarray, svc: np.ndarray,
                 centers: np.ndarray) -> tuple[Any, ...]:
    """The `Agent` tuple of a reference `Controller` that has not stepped, with its own plan's
    arrays (`ltlcraft.sim.fast.run`), planning under `key` (registered in PLANNING)."""
    ts, win, hist = tone.tone_state(c.tone)
    d = drive.drive_state(c._drive)
    paths = np.zeros((6, max(PATH_ROOM, d.paths.shape[1])))
    offsets = np.zeros(max(RUN_ROOM, len(d.offsets)), dtype=np.int64)
    route = np.zeros((max(ROUTE_ROOM, len(d.route)), 2))
    paths[:, :d.paths.shape[1]], offsets[:len(d.offsets)], route[:len(d.route)] = d.paths, d.offsets, d.route
    PLANNING[key] = drive.drive_planning(c._drive)
    a = agent_state(c)
    a[KEY] = key
    return (a, follower.ppc_state(c.ppc), wp, svc, centers, ts, win, hist,
            claim.claim_state(c._claim), rival.rival_state(c._rival), d.s, paths, offsets, route)
