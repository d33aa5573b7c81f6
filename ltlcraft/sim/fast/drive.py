"""The leader's per-step driving (`ltlcraft.sim.leader.Driver`) as compiled kernels, bit for bit.

The kernels mirror `Driver.filter`, `_slope`, `sense`, `rear`, `command`, `_control`,
`force_guard`, `_halt`, `JointBarrier.clip` and the estimates `joint_angle`, `rod_length` and
`axial_slope` operation for operation (the same expressions, order and branches). Planning a
manoeuvre: `drive_begin` and `drive_plan` call `ltlcraft.sim.legs.manoeuvre` (in Python: the
roadmap's line-of-sight test) exactly as `Driver.begin` and `Driver._plan` do, its search over
Reeds-Shepp words and the paths' samples compiled in an arena without obstacles
(`ltlcraft.sim.fast.manoeuvre`, the reference's results; Python among obstacles), and install
the result into the arrays the kernels read.

A Driver's state is four arrays (`DriveState`):
- `s`, float64: the scalars at the index constants below (ints and flags as floats, a None as
  a flag beside NaN values), then scratch slots for a pending plan, then constants: those the
  reference constructor computed and the leader module's (read by `drive_scalars`/`drive_state`
  from a `Driver`, at run time: nothing the reference may change is compiled in);
- `paths`, float64 (6, capacity): the planned runs' samples (x, y, theta, curvature, direction,
  distance left), the runs concatenated; `offsets`, int64: run k spans
  offsets[k]:offsets[k + 1], s[N_RUNS] runs;
- `route`, float64 (capacity, 2): the targets still ahead, s[N_ROUTE] rows (the via-points, then
  the leg's goal).

`drive_command` returns (status, u, r): OK with the command, ARRIVED where the reference returns
None, or PLAN where the reference's `_control` calls `_plan`: the step is then unfinished, its
rear pose and rod length in the scratch slots; the caller runs `drive_plan` and then
`drive_resume`, which finishes the step as the reference does after that `_plan` call (a
via-point passed: the same step goes on with the next target, and may ask for a plan again;
otherwise: halt), the held command included. `ltlcraft.sim.fast.agent.drive_command` is that loop,
its plans made through numba's objmode.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ltlcraft.sim.fast.jit import njit
from ltlcraft.sim.fast.manoeuvre import plan_leg_fast, sample
from ltlcraft.sim.fast.pymath import hypot, pmax, pmin, square
from ltlcraft.sim.fast.spring import joint_angle, rod_length
from ltlcraft.sim.leader import (
    BRAKE,
    CREEP,
    CUSP_LEFT,
    NUDGE,
    REPLAN_ERROR,
    REPLAN_EVERY,
    SAMPLE_STEP,
    STEER_TOL,
    STUCK_PLANS,
    TWO_PI,
    Driver,
)
from ltlcraft.sim.legs import manoeuvre, passing

if TYPE_CHECKING:
    from collections.abc import Sequence

    from ltlcraft.mission.roadmap import Roadmap
    from ltlcraft.sim.manoeuvre import Arena, PathSamples

_PI = math.pi

# -- the state vector: variables ----------------------------------------------------------------
F = 0            # filtered own F (NaN before the first reading)
TQ = 1           # filtered own T
F_LAST = 2       # the filtered F at the last fresh control tick
T_LAST = 3       # ... and its time (inf: none yet)
RATE = 4         # the own dF/dt, low-passed
V = 5            # the last commanded rear speed
TICK = 6         # steps since the leg began
HELD_U = 7       # the held command (NaN, NaN when None)
HELD_R = 8
HELD_NONE = 9    # 1: the held command is None (arrived)
NUDGE_ON = 10    # 1: a nudge is under way (its start and direction below, else NaN)
NUDGE_X = 11
NUDGE_Y = 12
NUDGE_D = 13
GOAL_X = 14      # the current target
GOAL_Y = 15
N_ROUTE = 16     # rows of `route` in use
N_RUNS = 17      # runs of the manoeuvre (0: none)
RUN = 18         # the run being tracked
SAMPLE = 19      # its nearest sample
RETRY = 20       # when a leader without a manoeuvre plans again
FAILS = 21       # plans in a row that found no manoeuvre
# -- scratch: a plan asked for and not yet made (not reference state) ---------------------------
SITE = 22        # where `drive_resume` goes on: START (none pending), VIA or HALT
PLAN_RX = 23     # the rear pose and rod length `drive_plan` plans from
PLAN_RY = 24
PLAN_RTH = 25
PLAN_LEN = 26
# -- constants (the reference constructor's values) ---------------------------------------------
A = 27           # the F/T filter's coefficient
RATE_A = 28      # the dF/dt filter's coefficient
STOP_A = 29      # time to stop: STOP_A + v · STOP_B
STOP_B = 30
DV = 31          # the commanded speed's growth per control tick
EVERY = 32       # steps per control tick
DIR = 33         # cos β: body speed u = −DIR · ue
BETA = 34
K_E = 35
K_TH = 36
K_PHI = 37
STEER_MAX = 38
BOUND = 39       # the joint barrier's bound and rate
B_RATE = 40
U_MAX = 41
R_MAX = 42
G_LOW = 43       # the force guard: the funnel's edges, the stop distance and the span
G_HIGH = 44
G_STOP = 45
G_SPAN = 46
PASS_LAST = 47   # `legs.passing` at the leg's goal and at a via-point
PASS_VIA = 48
KAPPA = 49       # the object: κ, k_θ, F̄, k_s, L0
TORSION = 50
MAX_FORCE = 51
STIFFNESS = 52
LENGTH = 53
#: The module constants of `ltlcraft.sim.leader` the step uses, read at run time (a cached
#: compilation would otherwise keep the values it was compiled with when leader.py changes).
C_CREEP = 54
C_CUSP = 55      # CUSP_LEFT
C_NUDGE = 56
C_OFF_E = 57     # REPLAN_ERROR (m), and REPLAN_ERROR * 3.0 (rad) as the reference computes it
C_OFF_TH = 58
C_STEER_TOL = 59
C_BRAKE = 60
C_STUCK = 61     # STUCK_PLANS
SIZE = 62
#: The slots that are no reference state (equal states compare outside them).
SCRATCH = slice(SITE, PLAN_LEN + 1)

# -- statuses of a step, and where a step resumes after its plan ----------------------------------
OK = 0
ARRIVED = 1
PLAN = 2
START = 0
VIA = 1
HALT = 2


class DriveState(NamedTuple):
    """A Driver's state as the kernels take it (see the module's docstring)."""

    s: np.ndarray
    paths: np.ndarray
    offsets: np.ndarray
    route: np.ndarray


class Planning(NamedTuple):
    """What planning needs besides the state: the arena, roadmap, turning radius and arrival
    radius the reference Driver was built with."""

    arena: Arena
    roadmap: Roadmap | None
    radius: float
    arrive: float


# -- estimates and the barrier ---------------------------------------------------------------------
@njit
def barrier_clip(bound: float, rate: float, r: float, ue: float, phi: float, length: float) -> float:
    """`JointBarrier(bound, rate).clip(r, ue, phi, length)`."""
    drift = ue * math.sin(phi) / length
    hi = drift + rate * (bound - phi)
    lo = drift - rate * (bound + phi)
    return hi if r > hi else (lo if r < lo else r)


# -- the Driver's per-step methods -------------------------------------------------------------------
@njit
def drive_filter(s: np.ndarray, force: float, torque: float) -> None:
    """`Driver.filter`: low-pass the own F and T."""
    if s[F] != s[F]:
        s[F] = force
        s[TQ] = torque
    else:
        s[F] += s[A] * (force - s[F])
        s[TQ] += s[A] * (torque - s[TQ])


@njit
def drive_slope(s: np.ndarray, t: float) -> None:
    """`Driver._slope`: advance the own dF/dt at a fresh control tick at time t."""
    f = s[F]
    last = s[F_LAST]
    t_last = s[T_LAST]
    if t > t_last:
        s[RATE] += s[RATE_A] * ((f - last) / (t - t_last) - s[RATE])
    s[F_LAST] = f
    s[T_LAST] = t


@njit
def drive_sense(s: np.ndarray) -> tuple[float, float]:
    """`Driver.sense`: the joint angle φ_l and the rod length L."""
    return (-joint_angle(s[KAPPA], s[TORSION], s[TQ]),
            rod_length(s[LENGTH], s[MAX_FORCE], s[STIFFNESS], s[F]))


@njit
def drive_rear(s: np.ndarray, x: float, y: float, theta: float, phi: float,
               length: float) -> tuple[float, float, float]:
    """`Driver.rear`: the follower's point and the rod angle."""
    rod = theta + s[BETA] + _PI - phi
    return x - length * math.cos(rod), y - length * math.sin(rod), rod


@njit
def drive_force_guard(s: np.ndarray, direction: float) -> float:
    """`Driver.force_guard`: the share of its speed the leader keeps."""
    ahead = s[RATE] * (s[STOP_A] + s[STOP_B] * s[V])
    if direction > 0:
        margin = s[F] + (ahead if ahead < 0.0 else 0.0) - s[G_LOW]
    else:
        margin = s[G_HIGH] - s[F] - (ahead if ahead > 0.0 else 0.0)
    return pmax(0.0, pmin(1.0, (margin - s[G_STOP]) / s[G_SPAN]))


@njit
def drive_halt(s: np.ndarray, phi: float, length: float) -> tuple[float, float]:
    """`Driver._halt`: stand still, the joint held inside its barrier."""
    s[V] = 0.0
    return 0.0, barrier_clip(s[BOUND], s[B_RATE], 0.0, 0.0, phi, length)


@njit
def drive_planned(s: np.ndarray) -> bool:
    """`Driver.planned`."""
    return s[FAILS] == 0.0


@njit
def drive_stuck(s: np.ndarray) -> bool:
    """`Driver.stuck`."""
    return s[FAILS] >= s[C_STUCK]


@njit
def _ask(s: np.ndarray, site: int, rx: float, ry: float, rth: float, length: float) -> tuple[int, float, float]:
    """Stop the step where the reference plans: what to plan from, where to resume."""
    s[SITE] = site
    s[PLAN_RX] = rx
    s[PLAN_RY] = ry
    s[PLAN_RTH] = rth
    s[PLAN_LEN] = length
    return PLAN, math.nan, math.nan


@njit
def _control(s: np.ndarray, paths: np.ndarray, offsets: np.ndarray, route: np.ndarray, t: float,
             x: float, y: float, theta: float, site: int) -> tuple[int, float, float]:
    """`Driver._control` from `site`: START (the step's beginning), VIA (after the plan of a
    via-point passed) or HALT (after a plan that ends the step in a halt)."""
    phi, length = drive_sense(s)
    if site == HALT:
        u, r = drive_halt(s, phi, length)
        return OK, u, r
    if site == START:
        if s[NUDGE_ON] != 0.0:
            d = s[NUDGE_D]
            if hypot(x - s[NUDGE_X], y - s[NUDGE_Y]) < s[C_NUDGE]:
                ue = d * s[C_CREEP]
                return OK, -s[DIR] * ue, barrier_clip(s[BOUND], s[B_RATE], 0.0, ue, phi, length)
            s[NUDGE_ON] = 0.0
            s[NUDGE_X] = s[NUDGE_Y] = s[NUDGE_D] = math.nan
    gx = s[GOAL_X]
    gy = s[GOAL_Y]
    rx, ry, rth = drive_rear(s, x, y, theta, phi, length)
    last = s[N_ROUTE] == 1.0
    if site == START and not last and hypot(gx - x, gy - y) <= s[PASS_VIA]:   # a via-point passed
        n = int(s[N_ROUTE])
        for k in range(n - 1):                       # route.pop(0)
            route[k, 0] = route[k + 1, 0]
            route[k, 1] = route[k + 1, 1]
        s[N_ROUTE] = n - 1
        return _ask(s, VIA, rx, ry, rth, length)
    if last and hypot(gx - x, gy - y) <= s[PASS_LAST]:
        return ARRIVED, math.nan, math.nan
    n_runs = int(s[N_RUNS])
    if n_runs == 0:
        if t >= s[RETRY]:
            return _ask(s, HALT, rx, ry, rth, length)
        u, r = drive_halt(s, phi, length)
        return OK, u, r
    run = int(s[RUN])
    base = offsets[run]
    n = offsets[run + 1] - base
    i = int(s[SAMPLE])
    d_i = square(paths[0, base + i] - rx) + square(paths[1, base + i] - ry)
    while i + 1 < n and paths[5, base + i] > 0.0:
        d_next = square(paths[0, base + i + 1] - rx) + square(paths[1, base + i + 1] - ry)
        if d_next >= d_i:
            break
        i, d_i = i + 1, d_next
    s[SAMPLE] = i
    j = base + i
    th_p = paths[2, j]
    dx, dy = rx - paths[0, j], ry - paths[1, j]
    e = -math.sin(th_p) * dx + math.cos(th_p) * dy
    e_th = (rth - th_p + _PI) % TWO_PI - _PI
    if abs(e) > s[C_OFF_E] or abs(e_th) > s[C_OFF_TH]:
        return _ask(s, HALT, rx, ry, rth, length)
    left = paths[5, j]
    if left <= s[C_CUSP]:
        if i + 1 < n:                                # a cusp: the next run drives the other way
            s[SAMPLE] = i + 1
        elif run + 1 < n_runs:
            s[RUN] = run + 1
            s[SAMPLE] = 0
        else:                                        # the path ends, the leader is not there yet
            return _ask(s, HALT, rx, ry, rth, length)
        u, r = drive_halt(s, phi, length)
        return OK, u, r
    d = paths[4, j]
    k_s = paths[3, j]
    sinc = math.sin(e_th) / e_th if abs(e_th) > 1e-9 else 1.0
    kappa = k_s * math.cos(e_th) / (1.0 - k_s * e) - s[K_TH] * d * e_th - s[K_E] * sinc * e
    steer = math.atan(length * kappa)
    sm = s[STEER_MAX] + 0.5 * (s[BOUND] - s[STEER_MAX])
    steer = sm if steer > sm else (-sm if steer < -sm else steer)
    v = pmin(s[U_MAX] * math.cos(phi), s[C_CREEP] + math.sqrt(2.0 * s[C_BRAKE] * left))
    v *= pmax(0.0, 1.0 - abs(steer - phi) / s[C_STEER_TOL])
    v *= drive_force_guard(s, d)
    v = pmin(v, s[V] + s[DV])
    s[V] = v
    ue = d * v / math.cos(phi)
    r = ue * math.sin(phi) / length + s[K_PHI] * (steer - phi)
    r = barrier_clip(s[BOUND], s[B_RATE], r, ue, phi, length)
    rm = s[R_MAX]
    r = rm if r > rm else (-rm if r < -rm else r)
    return OK, -s[DIR] * ue, r


@njit
def _hold(s: np.ndarray, status: int, u: float, r: float) -> tuple[int, float, float]:
    """A finished step's command becomes the held one (`self._held = cmd`)."""
    if status == PLAN:
        return status, u, r
    s[SITE] = START
    s[HELD_U] = u
    s[HELD_R] = r
    s[HELD_NONE] = 1.0 if status == ARRIVED else 0.0
    return status, u, r


@njit
def drive_command(s: np.ndarray, paths: np.ndarray, offsets: np.ndarray, route: np.ndarray, t: float,
                  x: float, y: float, theta: float, force: float, torque: float,
                  stale: bool) -> tuple[int, float, float]:
    """`Driver.command`: (OK, u, r), (ARRIVED, NaN, NaN) for None, or (PLAN, NaN, NaN): run
    `drive_plan`, then `drive_resume` with the same t, x, y, theta."""
    tick = int(s[TICK])
    s[TICK] = tick + 1
    if not stale:
        drive_filter(s, force, torque)
    if tick % int(s[EVERY]):
        if s[HELD_NONE] != 0.0:
            return ARRIVED, math.nan, math.nan
        return OK, s[HELD_U], s[HELD_R]
    if not stale:
        drive_slope(s, t)
    status, u, r = _control(s, paths, offsets, route, t, x, y, theta, START)
    return _hold(s, status, u, r)


@njit
def drive_resume(s: np.ndarray, paths: np.ndarray, offsets: np.ndarray, route: np.ndarray, t: float,
                 x: float, y: float, theta: float) -> tuple[int, float, float]:
    """The rest of a step `drive_command` (or an earlier resume) left for a plan, once
    `drive_plan` has made it: as `drive_command`'s result."""
    status, u, r = _control(s, paths, offsets, route, t, x, y, theta, int(s[SITE]))
    return _hold(s, status, u, r)


# -- planning (Python) ------------------------------------------------------------------------------
def _install(s: np.ndarray, paths: np.ndarray, offsets: np.ndarray,
             runs: Sequence[PathSamples]) -> tuple[np.ndarray, np.ndarray]:
    """Put the sampled runs into the path arrays (new, larger ones when they do not fit)."""
    total = sum(len(p.x) for p in runs)
    if paths.shape[1] < total:
        paths = np.empty((6, max(total, 2 * paths.shape[1])))
    if len(offsets) < len(runs) + 1:
        offsets = np.empty(max(len(runs) + 1, 2 * len(offsets)), dtype=np.int64)
    at = 0
    offsets[0] = 0
    for k, p in enumerate(runs):
        n = len(p.x)
        for row, values in enumerate((p.x, p.y, p.theta, p.curvature, p.direction, p.left)):
            paths[row, at:at + n] = values
        at += n
        offsets[k + 1] = at
    s[N_RUNS] = len(runs)
    s[RUN] = 0
    s[SAMPLE] = 0
    return paths, offsets


def drive_plan(st: DriveState, planning: Planning, t: float) -> DriveState:
    """`Driver._plan` at time t from the rear pose and rod length the pending step left in the
    scratch slots: the manoeuvre installed (the arrays, grown when needed, returned)."""
    s, route = st.s, st.route
    n = int(s[N_ROUTE])
    targets = [(float(route[k, 0]), float(route[k, 1])) for k in range(n)]
    rear = (float(s[PLAN_RX]), float(s[PLAN_RY]), float(s[PLAN_RTH]))
    done, found = manoeuvre(rear, targets, float(s[PLAN_LEN]), planning.radius, planning.arena,
                            planning.roadmap, planning.arrive, plan_leg_fast)
    route[:n - done] = route[done:n].copy()      # via-points whose successor is in sight are not needed
    s[N_ROUTE] = n - done
    s[GOAL_X], s[GOAL_Y] = route[0]
    fails = int(s[FAILS])
    if found is None:
        fails += 1
        s[RETRY] = t + REPLAN_EVERY * 2.0 ** (fails - 1)
    else:
        fails = 0
        s[RETRY] = t + REPLAN_EVERY
    s[FAILS] = fails
    paths, offsets = _install(s, st.paths, st.offsets, [] if found is None else [sample(p, SAMPLE_STEP) for p in found])
    return DriveState(s, paths, offsets, route)


def drive_begin(st: DriveState, planning: Planning, t: float, x: float, y: float, theta: float,
                force: float, torque: float, goal: tuple[float, float]) -> DriveState:
    """`Driver.begin`: start a leg towards `goal` (the route from the roadmap, a nudge when the
    leader is at its goal already, the estimates restarted, the first plan)."""
    s = st.s
    roadmap = planning.roadmap
    targets = [*(() if roadmap is None else roadmap.between((x, y), goal)), goal]
    route = st.route if len(st.route) >= len(targets) else np.empty((max(len(targets), 2 * len(st.route)), 2))
    route[:len(targets)] = targets
    s[N_ROUTE] = len(targets)
    s[GOAL_X], s[GOAL_Y] = targets[0]
    s[NUDGE_ON] = 0.0
    s[NUDGE_X] = s[NUDGE_Y] = s[NUDGE_D] = math.nan
    s[V] = 0.0
    if math.hypot(goal[0] - x, goal[1] - y) <= planning.arrive:
        h = theta + float(s[BETA]) + _PI
        s[NUDGE_ON] = 1.0
        s[NUDGE_X], s[NUDGE_Y] = x, y
        s[NUDGE_D] = 1.0 if math.cos(h) * (goal[0] - x) + math.sin(h) * (goal[1] - y) >= 0.0 else -1.0
    s[F] = s[TQ] = math.nan
    s[F_LAST], s[T_LAST] = math.nan, math.inf
    s[RATE] = 0.0
    drive_filter(s, force, torque)
    phi, length = drive_sense(s)
    s[TICK] = 0
    s[FAILS] = 0
    s[PLAN_RX], s[PLAN_RY], s[PLAN_RTH] = drive_rear(s, x, y, theta, phi, length)
    s[PLAN_LEN] = length
    st = drive_plan(DriveState(s, st.paths, st.offsets, route), planning, t)
    s[SITE] = START
    return st


# -- from a reference Driver ---------------------------------------------------------------------------
def drive_scalars(d: Driver) -> np.ndarray:
    """The state vector `s` equal to the reference Driver `d`'s current state and constants (no
    arrays: cheap enough to compare at every step)."""
    s = np.full(SIZE, math.nan)
    s[F], s[TQ] = d._f, d._tq
    s[F_LAST], s[T_LAST] = d._f_last
    s[RATE], s[V], s[TICK] = d._rate, d._v, d._tick
    s[HELD_NONE] = 1.0 if d._held is None else 0.0
    if d._held is not None:
        s[HELD_U], s[HELD_R] = d._held
    s[NUDGE_ON] = 0.0 if d._nudge is None else 1.0
    if d._nudge is not None:
        s[NUDGE_X], s[NUDGE_Y], s[NUDGE_D] = d._nudge
    s[GOAL_X], s[GOAL_Y] = d._goal
    s[N_ROUTE], s[N_RUNS], s[RUN], s[SAMPLE] = len(d._route), len(d._runs), d._run, d._i
    s[RETRY], s[FAILS] = d._retry, d._fails
    s[SITE] = START
    s[A], s[RATE_A], s[DV], s[EVERY] = d._a, d._rate_a, d._dv, d._every
    s[STOP_A], s[STOP_B] = d._stop
    s[DIR], s[BETA] = d._dir, d._beta
    s[K_E], s[K_TH], s[K_PHI] = d._k_e, d._k_th, d._k_phi
    s[STEER_MAX], s[BOUND], s[B_RATE] = d._steer_max, d.barrier.bound, d.barrier.rate
    s[U_MAX], s[R_MAX] = d._u_max, d._r_max
    s[G_LOW], s[G_HIGH], s[G_STOP], s[G_SPAN] = d._guard
    arrive = d._gains.arrive_radius
    s[PASS_LAST], s[PASS_VIA] = passing(True, arrive), passing(False, arrive)
    obj = d._obj
    s[KAPPA], s[TORSION], s[MAX_FORCE], s[STIFFNESS], s[LENGTH] = (obj.kappa, obj.torsion, obj.max_force,
                                                                 obj.stiffness, obj.length)
    s[C_CREEP], s[C_CUSP], s[C_NUDGE], s[C_STEER_TOL], s[C_BRAKE] = CREEP, CUSP_LEFT, NUDGE, STEER_TOL, BRAKE
    s[C_OFF_E], s[C_OFF_TH], s[C_STUCK] = REPLAN_ERROR, REPLAN_ERROR * 3.0, STUCK_PLANS
    return s


def drive_state(d: Driver) -> DriveState:
    """The kernels' state equal to the reference Driver `d`'s current state (its constants too),
    so the kernels can take over from `d` at any step."""
    route = np.zeros((max(4, len(d._route)), 2))
    for k, target in enumerate(d._route):
        route[k] = target
    paths = np.zeros((6, max(sum(len(run[0]) for run in d._runs), 256)))
    offsets = np.zeros(max(len(d._runs) + 1, 8), dtype=np.int64)
    at = 0
    for k, run in enumerate(d._runs):
        paths[:, at:at + len(run[0])] = run
        at += len(run[0])
        offsets[k + 1] = at
    return DriveState(drive_scalars(d), paths, offsets, route)


def drive_planning(d: Driver) -> Planning:
    """What `drive_begin` and `drive_plan` need of the reference Driver `d` (agreed before start)."""
    return Planning(d._arena, d._roadmap, d._radius, d._gains.arrive_radius)
