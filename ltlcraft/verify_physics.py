"""The verifier's physical checks, re-derived from poses, times and the mission only.

Nothing the trace says about its own physics is trusted: the rod length, force, joint angles and
lateral force come from the two recorded poses and the mount convention (sim-notes §1: each
robot's mount angle from the start poses, ψ_i = atan2(p_j − p_i) − θ_i − β_i, unwrapped over
time), velocities and accelerations from pose differences, and the recorded values are checked
against them. The limits are each agent's `RobotLimits` (sim-notes §9); the slacks are the
mission's `Tolerances` (or the caller's). Everything is vectorised over the columns.

Checks: `geometry.recorded` (the recorded L, F, T_f, φ_f, φ_l agree with the poses), per agent
`geometry.joint` (|ψ_i| ≤ joint_limit), `geometry.lateral` (|T(ψ_0) + T(ψ_1)|/L ≤
(T(φ̄_0) + T(φ̄_1))/L_min, L_min = L0 − F̄/k_s), `geometry.clearance` (the footprints apart), per
agent `kinematics.*` (speed, turn rate, accelerations, no sideways motion, recorded (u, r) agree
with the poses) and `workspace` (the footprint inside the bounds), with obstacles `obstacles`
(per agent the footprint, over the run the rod segment between the two poses, off every
obstacle), and `time.*` (strictly increasing, at the header's sample rate, no gaps).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ltlcraft.checks import Bounded, Check, Peak, Samples, bounded, over_samples, within
from ltlcraft.geometry import Shapes
from ltlcraft.mission.model import Mission, RobotLimits, Tolerances
from ltlcraft.sim.rod import RodState, lateral_bound, rod_state, wrap
from ltlcraft.trace import AGENT_FIELDS, Columns
from ltlcraft.vocab import CheckName

#: Rounding of the recorded values (the trace writes 6 decimals): slack on value comparisons.
ROUNDING = 1e-6
#: Gaps listed by place in a failing `time.gap` line (the count says how many there are).
GAPS_SHOWN = 3


def derive(mission: Mission, c: Columns) -> RodState:
    """L, F, ψ, T(ψ) and the lateral force of every sample, from the poses and the mission
    (`ltlcraft.sim.rod`, agent columns in the order of `Columns.agents`)."""
    a, b = c.agents
    return rod_state(mission, (a, b), (c.of("x", a), c.of("x", b)), (c.of("y", a), c.of("y", b)),
                     (c.of("theta", a), c.of("theta", b)))


def of_role(pair: np.ndarray, leader: np.ndarray, follower: bool) -> np.ndarray:
    """The follower's (`follower`) or the leader's column of `pair` (n, 2: agent columns) at each
    sample, by the sample's leader code; agent column 0's where it names neither."""
    return np.where(leader == (0 if follower else 1), pair[:, 1], pair[:, 0])


# ------------------------------------------------------------------------------------------------
# Geometry
# ------------------------------------------------------------------------------------------------

def _recorded_values(mission: Mission, c: Columns, g: RodState, tol: Tolerances, unrecorded: frozenset[str],
              lo: int, hi: int) -> list[tuple[str, np.ndarray, np.ndarray, np.ndarray | float, str, bool]]:
    """For samples lo .. hi - 1, each recorded run-level value the source records (`unrecorded`
    names the others) against the poses': (field, recorded, derived, allowed difference, unit,
    wrapped). Role-based values need the leader recorded."""
    obj, leader = mission.object, c.leader[lo:hi]
    psi = g.psi[lo:hi]
    psi_f, psi_l = of_role(psi, leader, follower=True), of_role(psi, leader, follower=False)
    allowed_torque = np.multiply(psi_f, 3.0 * obj.kappa)   # slope·joint + rounding, the slope of T at ψ_f:
    allowed_torque *= psi_f                                 # k_θ (1 + 3κ ψ_f²), step by step in place
    allowed_torque += 1.0
    allowed_torque *= obj.torsion
    allowed_torque *= tol.joint
    allowed_torque += ROUNDING
    k_s = obj.stiffness
    recorded = [
        ("L", c.value("L")[lo:hi], g.length[lo:hi], tol.length + ROUNDING, "m", False),
        ("F", c.value("F")[lo:hi], g.force[lo:hi], tol.force + k_s * tol.length + ROUNDING, "N", False),
        ("phi_f", c.value("phi_f")[lo:hi], psi_f, tol.joint + ROUNDING, "rad", True),
        ("phi_l", c.value("phi_l")[lo:hi], -psi_l, tol.joint + ROUNDING, "rad", True),
        ("T_f", c.value("T_f")[lo:hi], of_role(g.torque[lo:hi], leader, follower=True), allowed_torque, "N·m", False),
    ]
    roles = "leader" not in unrecorded
    return [r for r in recorded if r[0] not in unrecorded and (roles or r[0] == "L")]


def _recorded_off(recorded: list[tuple[str, np.ndarray, np.ndarray, np.ndarray | float, str, bool]],
                  known: np.ndarray) -> list[np.ndarray]:
    """Per recorded value, where it differs from the poses' by more than allowed (role-based
    values: only where the sample names a leader of the mission, `known`)."""
    offs = []
    for name, rec, der, allowed, _, wrapped in recorded:
        diff = np.subtract(rec, der)
        if wrapped:
            wrap(diff, out=diff)
        off = ~(np.abs(diff, out=diff) <= allowed)
        if name != "L":
            off &= known
        offs.append(off)
    return offs


def geometry_checks(mission: Mission, c: Columns, g: RodState, tol: Tolerances,
                    unrecorded: frozenset[str] = frozenset()) -> list[Check]:
    """The recorded run-level values against the poses (those the source records: `unrecorded`
    names the others); each joint within its limit; the lateral force within what the joint
    limits allow. Made over `BLOCK` samples at a time (the same checks as of the whole run)."""
    t = c.t
    names = [r[0] for r in _recorded_values(mission, c, g, tol, unrecorded, 0, 0)]
    agree = Samples()
    joints = [Bounded(CheckName.GEOMETRY_JOINT, name, mission.agent(name).robot.joint_limit, tol.joint, "rad",
                      f"|psi_{name}| (joint from the poses)") for name in c.agents]
    lateral = Bounded(CheckName.GEOMETRY_LATERAL, None, lateral_bound(mission), tol.lateral, "N",
                      "|lateral| = |T(psi_0) + T(psi_1)|/L")
    for lo in range(0, len(t), BLOCK):
        hi = min(lo + BLOCK, len(t))
        leader = c.leader[lo:hi]
        known = (leader == 0) | (leader == 1)
        bad = np.zeros(hi - lo, dtype=bool)
        for off in _recorded_off(_recorded_values(mission, c, g, tol, unrecorded, lo, hi), known):
            bad |= off
        agree.add(lo, bad)
        for col, acc in enumerate(joints):
            acc.add(t[lo:hi], np.abs(g.psi[lo:hi, col]))
        lateral.add(t[lo:hi], np.abs(g.lateral[lo:hi]))

    def describe(i: int) -> str:
        leader = c.leader[i:i + 1]
        one = _recorded_values(mission, c, g, tol, unrecorded, i, i + 1)
        offs = _recorded_off(one, (leader == 0) | (leader == 1))
        name, rec, der, _, unit, _ = next(r for r, off in zip(one, offs, strict=True) if off[0])
        return (f"recorded {name} = {rec[0]:.6g} {unit} at t = {t[i]:.3f} s, the poses give {der[0]:.6g} {unit}")

    skipped = [name for name in ("L", "F", "phi_f", "phi_l", "T_f") if name not in names]
    checks = [_skipping(replace(agree.check(CheckName.GEOMETRY_RECORDED, t, describe), tolerance=tol.length,
                                unit="m"), skipped)
              if names else Check(CheckName.GEOMETRY_RECORDED, None, None,
                                  detail="not recorded: L, F, T_f, phi_f, phi_l")]
    return [*checks, *(acc.check() for acc in joints), lateral.check()]


def clearance_check(mission: Mission, c: Columns, g: RodState, tol: Tolerances) -> Check:
    """`geometry.clearance`: the two robots' footprints (discs of their radii round their poses)
    never overlap: the distance between the poses (the rod's L) at least the sum of the radii."""
    a, b = (mission.agent(name).robot.radius for name in c.agents)
    overlap = np.subtract(a + b, g.length)
    np.maximum(overlap, 0.0, out=overlap)   # (NaN stays NaN: a violation)
    return bounded(CheckName.GEOMETRY_CLEARANCE, None, c.t, overlap, 0.0, tol.position, "m",
                   f"the footprints (radii {a:g} + {b:g} m) overlap by")


def _skipping(check: Check, skipped: list[str]) -> Check:
    """`check` whose detail also names the quantities it did not compare (not recorded)."""
    if not skipped:
        return check
    note = f"not compared (not recorded): {', '.join(skipped)}"
    return replace(check, detail=f"{check.detail}; {note}" if check.detail else note)


# ------------------------------------------------------------------------------------------------
# Kinematics
# ------------------------------------------------------------------------------------------------

#: Intervals the kinematics checks take at a time. A block's temporaries (some thirty arrays of
#: this length, 256 KiB each) are freed and reused by the next block, so they stay in the cache and
#: are faulted in once, not some thirty arrays of the whole run's length, each first touched page
#: by page (45 MB on an hour's trace). Every value is the same float either way; `Bounded` and
#: `Agreement` make the same checks of the blocks as of the whole run.
BLOCK = 32768


@dataclass(frozen=True, slots=True)
class Motion:
    """One agent's motion over the intervals from sample i to i + k (k from `Tolerances.window`)
    of a run of samples, from its poses: start time, interval, forward speed along the mean
    heading (arc-corrected), turn rate, sideways speed, and the recorded (u, r) averaged over
    the interval (trapezoid)."""

    t: np.ndarray
    dt: np.ndarray
    u: np.ndarray
    r: np.ndarray
    side: np.ndarray
    u_rec: np.ndarray
    r_rec: np.ndarray


@dataclass(frozen=True, slots=True)
class RoundingSlack:
    """What the trace's rounding of every value to ROUNDING (each off by at most ROUNDING/2) can
    add to a quantity derived over an interval h: a coordinate difference is off by ROUNDING, so a
    velocity from the poses by 2·ROUNDING/h (x and y), a turn rate by ROUNDING/h, an acceleration
    from the poses' velocities by 4·ROUNDING/h² (2·ROUNDING/h² turning), one from the recorded
    velocities by ROUNDING/h. Negligible at 100 Hz (2e-4 m/s), not at 1 kHz (4 m/s² on an
    acceleration: positions to a micrometre cannot resolve it)."""

    speed: float
    turn_rate: float
    accel: float
    turn_accel: float
    recorded_accel: float

    @classmethod
    def over(cls, h: float) -> RoundingSlack:
        """The slacks over an interval of h seconds."""
        return cls(2 * ROUNDING / h, ROUNDING / h, 4 * ROUNDING / h**2, 2 * ROUNDING / h**2, ROUNDING / h)


def stride(sample_rate: float, tol: Tolerances) -> int:
    """Samples between the two poses a velocity is taken from: window · rate, at least 1 (a
    window beyond float range: more samples than any trace holds)."""
    span = tol.window * sample_rate
    return max(1, round(span)) if span < 2.0**62 else 2**62


def _area(v: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The trapezoid integral of v from t_0 to each t_i (0 at i = 0)."""
    return np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))))


def _mean(v: np.ndarray, t: np.ndarray, k: int, area: np.ndarray | None) -> np.ndarray:
    """The trapezoid mean of v over [t_i, t_{i+k}] for every i: for k = 1 the two ends' mean,
    else from `area` (`_area` of v, at the same samples)."""
    if area is None:
        mean = np.add(v[1:], v[:-1])
        mean *= 0.5
        return mean
    with np.errstate(divide="ignore", invalid="ignore"):
        return (area[k:] - area[:-k]) / (t[k:] - t[:-k])


def _arc_over_chord(half: np.ndarray) -> np.ndarray:
    """h / sin h (1 at h = 0): an arc's length over its chord for a heading change of 2h. Below
    |h| = 0.05 (a turn of 0.1 rad in one interval) the series 1 + h²/6 + 7h⁴/360, whose error is
    below 1e-11; beyond it h / sin h itself."""
    h2 = half * half
    arc = np.multiply(h2, 7.0 / 360.0)   # 1 + h2·(1/6 + h2·7/360), step by step in place
    arc += 1.0 / 6.0
    arc *= h2
    arc += 1.0
    del h2
    wide = np.flatnonzero(~(np.abs(half) < 0.05))
    if wide.size:
        h = half[wide]
        with np.errstate(divide="ignore", invalid="ignore"):
            arc[wide] = np.where(h == 0, 1.0, h / np.sin(h))
    return arc


def motion(t: np.ndarray, pose: np.ndarray, k: int, dt: np.ndarray, per_s: np.ndarray,
           areas: tuple[np.ndarray, np.ndarray] | None = None) -> Motion:
    """The motion of one agent over every stride of k samples: `pose` (len(t), AGENT_FIELDS) its
    fields at the times `t`, `dt` the strides' intervals and `per_s` their reciprocals (the same
    for every agent), `areas` `_area` of its recorded u and r at these samples (None for k = 1).
    In place where it can be, each step the operation of the plain formula on the same floats:
    fresh memory costs more than the arithmetic."""
    x, y, th = pose[:, 0], pose[:, 1], pose[:, 2]
    u_rec, r_rec = pose[:, 3], pose[:, 4]
    dx, dy = np.subtract(x[k:], x[:-k]), np.subtract(y[k:], y[:-k])
    dth = np.subtract(th[k:], th[:-k])
    wrap(dth, out=dth)
    half = np.multiply(dth, 0.5)
    mid = np.add(th[:-k], half)
    cos = np.cos(mid)
    sin = np.sin(mid, out=mid)
    u = np.multiply(dx, cos)            # u = (dx cos + dy sin) · arc/chord · 1/dt
    side = np.multiply(dy, sin)
    u += side
    np.multiply(dy, cos, out=side)      # side = (dy cos − dx sin) · 1/dt
    del cos
    dx *= sin
    side -= dx
    side *= per_s
    del dx, dy, sin
    u *= _arc_over_chord(half)
    u *= per_s
    r = np.multiply(dth, per_s, out=dth)
    u_area, r_area = areas if areas is not None else (None, None)
    return Motion(t[:-k], dt, u, r, side, _mean(u_rec, t, k, u_area), _mean(r_rec, t, k, r_area))


class Kinematics:
    """One agent's kinematics checks (see `kinematics_checks`), made block by block of intervals
    (`add`) and given at the end (`checks`). Mutable: an accumulator."""

    __slots__ = ("accel", "agree", "areas", "k", "lim", "pose", "rec", "rs", "sideways", "speed", "tol", "turn_accel",
                 "turn_rate")

    def __init__(self, mission: Mission, c: Columns, col: int, k: int, tol: Tolerances, rs: RoundingSlack,
                 unrecorded: frozenset[str]) -> None:
        name = c.agents[col]
        lim = self.lim = mission.agent(name).robot
        self.k, self.tol, self.rs = k, tol, rs
        self.pose = c.agent[:, col, :]
        self.rec = (_recorded(c, col, "u", unrecorded), _recorded(c, col, "r", unrecorded))
        self.areas = None if k == 1 else (_area(self.pose[:, 3], c.t), _area(self.pose[:, 4], c.t))
        self.speed = Bounded(CheckName.KINEMATICS_SPEED, name, lim.max_speed, tol.speed, "m/s",
                             "|u| (from the poses and as recorded; + their rounding)")
        self.turn_rate = Bounded(CheckName.KINEMATICS_TURN_RATE, name, lim.max_turn_rate, tol.turn_rate, "rad/s",
                                 "|r| (from the poses and as recorded; + their rounding)")
        self.accel, self.turn_accel = (
            Bounded(check, name, limit, slack, unit, f"the acceleration (of the recorded velocities, and of the "
                    f"poses' less {pose_round - rs.recorded_accel:.3g} of rounding; + their rounding)")
            for check, limit, slack, unit, pose_round in (
                (CheckName.KINEMATICS_ACCEL, lim.max_accel, tol.accel, "m/s²", rs.accel),
                (CheckName.KINEMATICS_TURN_ACCEL, lim.max_turn_accel, tol.turn_accel, "rad/s²", rs.turn_accel)))
        self.sideways = Bounded(CheckName.KINEMATICS_SIDEWAYS, name, 0.0, tol.sideways, "m/s",
                                "the velocity across the heading (+ the poses' rounding and what a changing (u, r) "
                                "moves off the chord: (u_max turn_accel + accel |r|) dt²/12)")
        self.agree = Agreement(name, tol)

    def add(self, lo: int, n: int, t: np.ndarray, dt: np.ndarray, per_s: np.ndarray) -> None:
        """The intervals lo .. lo + n - 1: `t` the times of samples lo on, through lo + n - 1 + 2k
        where the run has them (the accelerations of the block's last intervals need the next k),
        `dt` and `per_s` the intervals from each of them but the last k and their reciprocals."""
        k, lim, tol, rs = self.k, self.lim, self.tol, self.rs
        hi = lo + len(t)
        areas = None if self.areas is None else (self.areas[0][lo:hi], self.areas[1][lo:hi])
        whole = motion(t, self.pose[lo:hi], k, dt, per_s, areas)
        ok = dt > 0          # a non-increasing time is `time.order`'s failure, not a speed
        every = bool(ok.all())
        m = Motion(*(v[:n] for v in (whole.t, whole.dt, whole.u, whole.r, whole.side, whole.u_rec, whole.r_rec)))
        u_rec, r_rec = (None if v is None else v[lo:lo + n + k] for v in self.rec)
        self.speed.add(m.t, _peak(ok[:n], every, m.u, u_rec, k), rs.speed)
        self.turn_rate.add(m.t, _peak(ok[:n], every, m.r, r_rec, k), rs.turn_rate)
        centres = np.add(dt[k:], dt[:-k])   # means over adjacent intervals
        centres *= 0.5
        for acc, pose, rec, pose_round in ((self.accel, whole.u, u_rec, rs.accel),
                                           (self.turn_accel, whole.r, r_rec, rs.turn_accel)):
            posed = _change_over(pose, k, centres)   # (up to n values: the run's last k have none)
            both = (_where(ok[:n], every, _change_over(rec, k, m.dt))   # the recorded actual velocities
                    if rec is not None else np.zeros_like(m.dt))
            # Each source against its own rounding: the poses' value less the part of their
            # rounding beyond the recorded velocities', so one allowance serves both.
            posed -= pose_round - rs.recorded_accel
            head = both[:len(posed)]
            np.fmax(head, posed if every else np.where(ok[k:] & ok[:-k], posed, 0.0), out=head)
            acc.add(m.t, both, rs.recorded_accel)
        side = _where(ok[:n], every, np.abs(m.side))
        # (the per-interval allowance only when some value needs more than the rounding: else the
        # check passes either way, and the same Check comes without the array)
        off = (rs.speed if side.size and float(side.max()) <= rs.speed + tol.sideways else
               _where(ok[:n], every, _off_chord(m, lim, rs.speed)))
        self.sideways.add(m.t, side, off)
        du = _where(ok[:n], every, _distance(m.u, m.u_rec))
        dr = _where(ok[:n], every, _distance(m.r, m.r_rec))
        self.agree.add(m, du, dr, _excess(du, 0.5 * lim.max_accel, m.dt, tol.speed + rs.speed + ROUNDING),
                       _excess(dr, 0.5 * lim.max_turn_accel, m.dt, tol.turn_rate + rs.turn_rate + ROUNDING))

    def checks(self) -> list[Check]:
        """speed, turn rate, acceleration, turn acceleration, sideways, velocity agreement."""
        return [a.check() for a in (self.speed, self.turn_rate, self.accel, self.turn_accel, self.sideways, self.agree)]


@np.errstate(divide="ignore", invalid="ignore")
def kinematics_checks(mission: Mission, c: Columns, sample_rate: float, tol: Tolerances,
                      unrecorded: frozenset[str] = frozenset()) -> list[Check]:
    """Per agent: speed and turn rate within the limits (from the poses and as recorded), the
    accelerations within theirs (from the recorded actual velocities and from the poses), no
    sideways velocity, and the recorded (u, r) agreeing with the pose differences (up to what the
    acceleration limits let a velocity change inside one interval: a·Δt/2). Velocities a source
    does not record (`unrecorded`: "AGENT.u", "AGENT.r") are left out; the poses still count.
    An interval of no time (a repeated sample time: `time.order`'s failure) gives inf and NaN,
    without numpy's warnings: those intervals are left out (`ok`). Made over `BLOCK` intervals at
    a time."""
    k = stride(sample_rate, tol)
    t = c.t
    if len(t) <= k:
        return unjudged(KINEMATICS, c.agents, f"too few samples: {len(t)}, a velocity needs {k + 1}")
    n = len(t) - k   # intervals
    rs = RoundingSlack.over(k / sample_rate)   # (the nominal interval: `time.*` hold the real ones to it)
    agents = [Kinematics(mission, c, col, k, tol, rs, unrecorded) for col in range(len(c.agents))]
    for lo in range(0, n, BLOCK):
        size = min(BLOCK, n - lo)
        tb = t[lo:lo + size + 2 * k]
        dt = np.subtract(tb[k:], tb[:-k])
        per_s = np.divide(1.0, dt)
        for agent in agents:
            agent.add(lo, size, tb, dt, per_s)
    return [check for agent in agents for check in agent.checks()]


#: The per-agent kinematics checks, in the order `kinematics_checks` gives them.
KINEMATICS = (CheckName.KINEMATICS_SPEED, CheckName.KINEMATICS_TURN_RATE, CheckName.KINEMATICS_ACCEL,
              CheckName.KINEMATICS_TURN_ACCEL, CheckName.KINEMATICS_SIDEWAYS, CheckName.KINEMATICS_VELOCITY)


def unjudged(names: tuple[CheckName, ...], agents: tuple[str | None, ...], why: str) -> list[Check]:
    """Each check of `names` for each of `agents` as `not checked` because of `why`: a check
    that cannot run is reported (and fails --strict), never left out."""
    return [Check(name, agent, None, detail=why) for agent in agents for name in names]


def _off_chord(m: Motion, lim: RobotLimits, rounding: float) -> np.ndarray:
    """Per interval, how fast a unicycle within its limits can move across the chord's heading
    (`Motion.side` is taken across the mid heading θm = (θ0 + θ1)/2), plus `rounding`.

    Over an interval of length h, with φ(t) = θ(t) − θm and s = t − h/2, the sideways
    displacement is S = ∫ u sin φ dt. At constant (u, r) the path is an arc, φ = r̄ s is odd about
    the middle and S = 0: the chord of an arc lies along its mid heading. A turn rate changing
    within the limit α (max_turn_accel) bends θ off its straight line between the ends by at most
    |e(t)| ≤ α t (h − t)/2, and |sin(φ_lin + e) − sin φ_lin| ≤ |e|: at most u_max α h³/12 over the
    interval. A speed changing within a (max_accel), u = u(h/2) + δ with |δ| ≤ a |s|, adds
    |∫ δ sin(r̄ s) ds| ≤ a |r̄| h³/12 (r̄ = (θ1 − θ0)/h, the pose turn rate). So
    |S|/h ≤ (u_max α + a |r̄|) h²/12: 6e-5 m/s at 100 Hz on the default limits, 0.02 m/s at 5 Hz."""
    out = np.abs(m.r)
    out *= lim.max_accel
    out += lim.max_speed * lim.max_turn_accel
    h2 = np.square(m.dt)
    out *= h2
    del h2
    out *= 1.0 / 12.0
    out += rounding
    return out


def _change_over(v: np.ndarray, k: int, interval: np.ndarray) -> np.ndarray:
    """|v[i + k] − v[i]| / interval[i], in one fresh array."""
    out = np.subtract(v[k:], v[:-k])
    np.abs(out, out=out)
    out /= interval
    return out


def _distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a − b|, in one fresh array."""
    out = np.subtract(a, b)
    return np.abs(out, out=out)


def _excess(value: np.ndarray, rate: float, dt: np.ndarray, slack: float) -> np.ndarray:
    """value − rate·dt − slack (> 0: beyond what the interval allows), in one fresh array."""
    out = np.multiply(dt, rate)
    np.subtract(value, out, out=out)
    out -= slack
    return out


def _recorded(c: Columns, col: int, field: str, unrecorded: frozenset[str]) -> np.ndarray | None:
    """Agent column `col`'s recorded velocity `field` ("u" or "r"), None when the source does not record it."""
    return None if f"{c.agents[col]}.{field}" in unrecorded else c.agent[:, col, AGENT_FIELDS.index(field)]


def _where(ok: np.ndarray, every: bool, v: np.ndarray) -> np.ndarray:
    """v where `ok`, 0 elsewhere (`every`: ok holds everywhere, v itself)."""
    return v if every else np.where(ok, v, 0.0)


def _peak(ok: np.ndarray, every: bool, pose: np.ndarray, rec: np.ndarray | None, k: int) -> np.ndarray:
    """Per interval the largest |velocity|: from the poses, or recorded at either end (0 where not
    `ok`); `rec` holds the recorded velocities from each interval's start through the last's end."""
    peak = np.abs(pose)
    if rec is not None:
        a = np.abs(rec)
        np.fmax(peak, a[:-k], out=peak)   # (fmax: the largest non-NaN, in any order)
        np.fmax(peak, a[k:], out=peak)
    return _where(ok, every, peak)


class Agreement:
    """`kinematics.velocity` of one agent, the recorded (u, r) against the pose differences, made
    block by block of intervals (`add`; the same check as of all at once). Mutable: an accumulator."""

    __slots__ = ("count", "detail", "first", "last", "name", "peak", "tol", "worst")

    def __init__(self, name: str, tol: Tolerances) -> None:
        self.name, self.tol = name, tol
        self.peak = Peak()
        self.count = 0
        self.first = self.last = math.nan
        self.detail = ""
        self.worst = 0.0   # the largest finite |u − u_rec| where the check fails (0 if there is none)

    def add(self, m: Motion, du: np.ndarray, dr: np.ndarray, over_u: np.ndarray, over_r: np.ndarray) -> None:
        """The next intervals: their motion, |u − u_rec| and |r − r_rec|, and how far each lies beyond
        what the interval allows (`_excess`; > 0 or NaN fails)."""
        self.peak.add(du)
        if over_u.max(initial=-np.inf) <= 0 and over_r.max(initial=-np.inf) <= 0:   # (NaN fails both)
            return
        bad = ~(over_u <= 0) | ~(over_r <= 0)
        idx = np.flatnonzero(bad)
        if not self.count:
            i = int(idx[0])
            which = "u" if not over_u[i] <= 0 else "r"
            pose, rec, unit = (m.u, m.u_rec, "m/s") if which == "u" else (m.r, m.r_rec, "rad/s")
            tol = self.tol
            self.first = float(m.t[i])
            self.detail = (f"at t = {m.t[i]:.3f} s the poses move at {which} = {pose[i]:.4g} {unit}, the recorded "
                           f"{which} averages {rec[i]:.4g} {unit} over the {m.dt[i]:.3g} s interval (allowed: a·dt/2 "
                           f"+ {tol.speed if which == 'u' else tol.turn_rate:g})")
        self.count += int(idx.size)
        self.last = float(m.t[idx[-1]])
        self.worst = max(self.worst, float(np.max(np.where(bad & np.isfinite(du), du, 0.0))))

    def check(self) -> Check:
        """The check over every interval given."""
        tol = self.tol.speed
        if not self.count:
            return Check(CheckName.KINEMATICS_VELOCITY, self.name, True, worst=self.peak.worst, limit=0.0,
                         tolerance=tol, unit="m/s")
        return Check(CheckName.KINEMATICS_VELOCITY, self.name, False, self.count, self.first, self.last, self.detail,
                     self.worst, 0.0, tol, "m/s")


# ------------------------------------------------------------------------------------------------
# Workspace and time
# ------------------------------------------------------------------------------------------------

def workspace_checks(mission: Mission, c: Columns, tol: Tolerances) -> list[Check]:
    """Per agent: the footprint (a disc of the robot's radius round its pose) inside the bounds."""
    (x0, y0), (x1, y1) = mission.workspace.bounds
    checks = []
    for col, name in enumerate(c.agents):
        radius = mission.agent(name).robot.radius
        x, y = c.agent[:, col, 0], c.agent[:, col, 1]
        # Each term is monotone in x or y (so is its rounding): its largest value is the one at
        # the extreme coordinate, and a footprint inside everywhere needs no per-sample array.
        if len(x):
            x_lo, x_hi, y_lo, y_hi = float(x.min()), float(x.max()), float(y.min()), float(y.max())   # NaN: NaN
            terms = (x0 - (x_lo - radius), (x_hi + radius) - x1, y0 - (y_lo - radius), (y_hi + radius) - y1)
            held = (within(CheckName.WORKSPACE, name, max(*terms, 0.0), 0.0, tol.position, "m")
                    if all(math.isfinite(v) for v in terms) else None)
            if held is not None:
                checks.append(held)
                continue
        outside = np.fmax.reduce([x0 - (x - radius), (x + radius) - x1, y0 - (y - radius), (y + radius) - y1])
        beyond = np.maximum(outside, 0.0)   # (NaN stays NaN: a violation)
        checks.append(bounded(CheckName.WORKSPACE, name, c.t, beyond, 0.0, tol.position, "m",
                              f"the footprint (radius {radius:g} m) outside the bounds by"))
    return checks


def obstacle_checks(mission: Mission, c: Columns, tol: Tolerances) -> list[Check]:
    """With obstacles: per agent, the footprint off every obstacle (its depth inside one at most
    `position`); over the run, the rod (the segment between the two poses) crossing none. Without
    obstacles each holds, and says so: the report lists the same checks whatever the mission."""
    if not mission.obstacles:
        return [Check(CheckName.OBSTACLES, agent, True, detail="the mission has no obstacles")
                for agent in (*c.agents, None)]
    shapes = Shapes.of_obstacles(mission.obstacles)
    checks = []
    for col, name in enumerate(c.agents):
        radius = mission.agent(name).robot.radius
        x, y = c.agent[:, col, 0], c.agent[:, col, 1]
        depth = np.maximum(radius - shapes.clearance(x, y), 0.0)
        depth = np.where(np.isnan(x) | np.isnan(y), np.nan, depth)
        checks.append(bounded(CheckName.OBSTACLES, name, c.t, depth, 0.0, tol.position, "m",
                              f"the footprint (radius {radius:g} m) inside an obstacle by"))
    a, b = c.agent[:, 0, :2], c.agent[:, 1, :2]
    rod = shapes.segment_clearance(a, b)
    bad = ~(rod > 0.0)

    def describe(i: int) -> str:
        return (f"at t = {c.t[i]:.3f} s the object between ({a[i, 0]:.3f}, {a[i, 1]:.3f}) and "
                f"({b[i, 0]:.3f}, {b[i, 1]:.3f}) crosses an obstacle")

    checks.append(over_samples(CheckName.OBSTACLES, c.t, bad, describe))
    return checks


def time_checks(c: Columns, sample_rate: float, tol: Tolerances) -> list[Check]:
    """Sample times strictly increasing (`time.order`), no interval longer than the period
    1/sample_rate by more than `time`·period (`time.gap`, each place given), and none shorter
    (`time.rate`; the last may be: a run ends between two sample times)."""
    t = c.t
    if len(t) < 2:
        return unjudged((CheckName.TIME_ORDER, CheckName.TIME_RATE, CheckName.TIME_GAP), (None,),
                        "too few samples: 1, an interval needs 2")
    period = 1.0 / sample_rate
    dts = np.diff(t)
    repeat = ~(dts > 0)   # NaN too
    idx = np.flatnonzero(repeat)
    if idx.size:
        i = int(idx[0])
        order = Check(CheckName.TIME_ORDER, None, False, int(idx.size), float(t[i + 1]), float(t[idx[-1] + 1]),
                      f"sample {i + 2} at t = {t[i + 1]:.6f} s follows t = {t[i]:.6f} s: times must increase strictly",
                      float(np.min(np.where(np.isnan(dts), np.inf, dts))), 0.0, 0.0, "s")
    else:
        order = Check(CheckName.TIME_ORDER, None, True, worst=float(dts.min()) if dts.size else None, limit=0.0,
                      tolerance=0.0, unit="s")
    slack = tol.time * period
    gaps = np.flatnonzero(~(dts <= period + slack) & (dts > 0))
    worst = float(np.nanmax(dts)) if dts.size else None
    if gaps.size:
        where = ", ".join(f"{t[i]:.3f}–{t[i + 1]:.3f} s" for i in gaps[:GAPS_SHOWN])
        more = f" and {gaps.size - GAPS_SHOWN} more" if gaps.size > GAPS_SHOWN else ""
        gap = Check(CheckName.TIME_GAP, None, False, int(gaps.size), float(t[gaps[0]]), float(t[gaps[-1]]),
                    f"{gaps.size} gap(s) longer than the period {period:g} s: {where}{more}", worst, period, slack, "s")
    else:
        gap = Check(CheckName.TIME_GAP, None, True, worst=worst, limit=period, tolerance=slack, unit="s")
    short = (dts < period - slack) & (dts > 0)
    short[-1:] = False
    idx = np.flatnonzero(short)
    if idx.size:
        i = int(idx[0])
        rate = Check(CheckName.TIME_RATE, None, False, int(idx.size), float(t[i + 1]), float(t[idx[-1] + 1]),
                     f"sample at t = {t[i + 1]:.6f} s comes {dts[i]:.6g} s after the previous one; the header's "
                     f"sample rate {sample_rate:g} Hz gives {period:g} s", float(dts[idx].min()), period, slack, "s")
    else:
        rate = Check(CheckName.TIME_RATE, None, True, worst=float(dts.min()) if dts.size else None, limit=period,
                     tolerance=slack, unit="s")
    return [order, rate, gap]


def start_check(mission: Mission, c: Columns, sample_rate: float, tol: Tolerances) -> Check:
    """`time.start`: the first sample is the mission's start: at t = 0 within one period (and the
    `time` share of it), each agent at its start pose within `position` (heading: `joint`) plus
    what its limits let it drive or turn by then."""
    t0 = float(c.t[0])
    period = 1.0 / sample_rate
    if not abs(t0) <= period * (1.0 + tol.time):
        return Check(CheckName.TIME_START, None, False, 1, t0, t0, f"the first sample is at t = {t0:.6g} s, not "
                     f"within one period ({period:g} s) of the mission's start t = 0", abs(t0), period,
                     period * tol.time, "s")
    worst = 0.0
    for col, name in enumerate(c.agents):
        agent = mission.agent(name)
        x, y, th = (float(c.agent[0, col, k]) for k in range(3))
        off = math.hypot(x - agent.start[0], y - agent.start[1]) - agent.robot.max_speed * abs(t0)
        turn = abs(float(wrap(np.array([th - agent.start[2]]))[0])) - agent.robot.max_turn_rate * abs(t0)
        worst = max(worst, off)
        if not (off <= tol.position and turn <= tol.joint):
            return Check(CheckName.TIME_START, None, False, 1, t0, t0, f"{name}'s first pose ({x:.6g}, {y:.6g}, "
                         f"{th:.6g}) at t = {t0:.6g} s is not its start pose {tuple(agent.start)}", off, 0.0,
                         tol.position, "m")
    return Check(CheckName.TIME_START, None, True, worst=worst, limit=0.0, tolerance=tol.position, unit="m")


def physical_checks(mission: Mission, c: Columns, sample_rate: float, tol: Tolerances,
                    g: RodState | None = None, unrecorded: frozenset[str] = frozenset(),
                    kinematics: list[Check] | None = None) -> list[Check]:
    """Every physical check: geometry, kinematics, workspace, time (`unrecorded`: what the source
    does not record, as in `TraceHeader.unrecorded`; `kinematics`: `kinematics_checks`' result when
    the caller made it already). The kinematics come first: their arrays are freed before the rod
    state is made, so less memory is touched at once (on a long trace fresh memory costs more than
    the arithmetic)."""
    if kinematics is None:
        kinematics = kinematics_checks(mission, c, sample_rate, tol, unrecorded)
    g = derive(mission, c) if g is None else g
    return [*geometry_checks(mission, c, g, tol, unrecorded), clearance_check(mission, c, g, tol), *kinematics,
            *workspace_checks(mission, c, tol), *obstacle_checks(mission, c, tol), *time_checks(c, sample_rate, tol),
            start_check(mission, c, sample_rate, tol)]
