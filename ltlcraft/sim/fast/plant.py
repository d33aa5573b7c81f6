"""The plant's clock (`ltlcraft.sim.physics.Plant`) compiled: both robots' wheels and exact unicycle
steps, then the true contact state of the poses they reach, the same operations in the same order
as `Plant._clock` and `_body` (so the same bits).

State: one float64 vector. Per robot i a block at `body(i)` (BODY floats): pose, actual velocities,
the wheels' rate-limited set-points, the at-rest flag, sin and cos of the heading kept from the
step that set it, then the wheel constants (`ltlcraft.sim.actuator.wheel_constants`). After both
blocks: the unwrapped joint deflections ψ_i, the contact values of the current poses, and the
object's constants.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ltlcraft.mission.model import ObjectParams, RobotLimits
from ltlcraft.sim.actuator import REST, wheel_constants
from ltlcraft.sim.fast.jit import njit
from ltlcraft.sim.fast.pymath import hypot
from ltlcraft.sim.physics import CRUSH_SHARE, TWO_PI, mount_angle, wrap

# one robot's block (offsets from `body(i)`)
X, Y, TH, U, R, WU, WR, STILL, SIN, COS, UM, RM, DU, DR, A = range(15)
BODY = 15
# the pair's values after both blocks
PSI0, PSI1, LENGTH, FORCE, TQ0, TQ1, LATERAL = range(2 * BODY, 2 * BODY + 7)
BETA0, BETA1, L0, KS, FMAX, CRUSH, KTH, KAPPA, DT = range(2 * BODY + 7, 2 * BODY + 16)
SIZE = 2 * BODY + 16

#: `plant_step`'s results: the contact holds, the object fell, it was crushed (`ContactLost.reason`).
HELD, LOST, CRUSHED = 0, 1, 2
_PI = math.pi
_TWO_PI = TWO_PI
_REST = REST


def body(i: int) -> int:
    """The offset of robot i's block."""
    return i * BODY


def plant_state(obj: ObjectParams, poses: Sequence[tuple[float, float, float]], dt: float,
                robots: Sequence[RobotLimits]) -> np.ndarray:
    """The state of a `Plant(obj, poses, dt, robots)` whose clock has not started: robots at rest,
    the deflections unwrapped from the poses as the reference does, the contact values unset
    (`plant_contact` computes them, as the clock's first value)."""
    s = np.zeros(SIZE)
    p0, p1 = poses
    betas = (mount_angle(p0, p1), mount_angle(p1, p0))
    for i, (pose, limits) in enumerate(zip(poses, robots, strict=True)):
        o = body(i)
        s[o + X], s[o + Y], s[o + TH] = pose
        s[o + SIN], s[o + COS] = math.sin(pose[2]), math.cos(pose[2])
        s[o + STILL] = 1.0
        s[o + UM: o + A + 1] = wheel_constants(limits, dt)
    a01 = math.atan2(p1[1] - p0[1], p1[0] - p0[0])
    s[PSI0] = wrap(a01 - p0[2] - betas[0])
    s[PSI1] = wrap(a01 + math.pi - p1[2] - betas[1])
    s[BETA0], s[BETA1] = betas
    s[L0], s[KS], s[FMAX], s[CRUSH] = obj.length, obj.stiffness, obj.max_force, CRUSH_SHARE * obj.max_force
    s[KTH], s[KAPPA], s[DT] = obj.torsion, obj.kappa, dt
    return s


@njit
def body_move(s: np.ndarray, o: int, cu: float, cr: float) -> None:
    """One robot's step under the command (cu, cr): `physics._body`'s loop body."""
    um, rm, du, dr, a = s[o + UM], s[o + RM], s[o + DU], s[o + DR], s[o + A]
    dt = s[DT]
    u, r = s[o + U], s[o + R]
    if s[o + STILL] != 0.0 and cu == 0.0 and cr == 0.0:
        u = r = 0.0
    else:
        nu, nr, ndu, ndr = -um, -rm, -du, -dr
        cu = um if cu > um else (nu if cu < nu else cu)
        cr = rm if cr > rm else (nr if cr < nr else cr)
        wu, wr = s[o + WU], s[o + WR]
        d = cu - wu
        wu = wu + (du if d > du else (ndu if d < ndu else d))
        d = cr - wr
        wr = wr + (dr if d > dr else (ndr if d < ndr else d))
        u = u + (wu - u) * a
        r = r + (wr - r) * a
        still = wu == 0.0 and wr == 0.0 and -_REST < u < _REST and -_REST < r < _REST
        if still:
            u = r = 0.0
        s[o + WU], s[o + WR], s[o + STILL] = wu, wr, 1.0 if still else 0.0
    x, y, th, sn, cs = s[o + X], s[o + Y], s[o + TH], s[o + SIN], s[o + COS]
    if -1e-9 < r < 1e-9:
        x += u * dt * cs
        y += u * dt * sn
        t = th + r * dt
        if t != th or t == 0.0:
            sn, cs = math.sin(t), math.cos(t)
        th = t
    else:
        th = th + r * dt
        k = u / r
        s2, c2 = math.sin(th), math.cos(th)
        x += k * (s2 - sn)
        y -= k * (c2 - cs)
        sn, cs = s2, c2
    s[o + X], s[o + Y], s[o + TH], s[o + U], s[o + R], s[o + SIN], s[o + COS] = x, y, th, u, r, sn, cs


@njit
def plant_contact(s: np.ndarray) -> int:
    """The contact state of the current poses (`Plant._clock`'s loop head): HELD, or LOST / CRUSHED
    where the reference raises `ContactLost` (the values are set either way)."""
    o1 = BODY
    x0, y0, t0 = s[X], s[Y], s[TH]
    x1, y1, t1 = s[o1 + X], s[o1 + Y], s[o1 + TH]
    fmax = s[FMAX]
    dx, dy = x1 - x0, y1 - y0
    length = hypot(dx, dy)
    a01 = math.atan2(dy, dx)
    psi0, psi1 = s[PSI0], s[PSI1]
    psi0 = psi0 + ((a01 - t0 - s[BETA0] - psi0 + _PI) % _TWO_PI - _PI)
    psi1 = psi1 + ((a01 + _PI - t1 - s[BETA1] - psi1 + _PI) % _TWO_PI - _PI)
    force = fmax * math.tanh(s[KS] * (s[L0] - length) / fmax)
    kth, kappa = s[KTH], s[KAPPA]
    tq0 = kth * psi0 * (1.0 + kappa * psi0 * psi0)
    tq1 = kth * psi1 * (1.0 + kappa * psi1 * psi1)
    s[PSI0], s[PSI1], s[LENGTH], s[FORCE] = psi0, psi1, length, force
    s[TQ0], s[TQ1], s[LATERAL] = tq0, tq1, (tq0 + tq1) / length
    if length >= s[L0]:
        return LOST
    if force >= s[CRUSH]:
        return CRUSHED
    return HELD


@njit
def plant_step(s: np.ndarray, cu0: float, cr0: float, cu1: float, cr1: float) -> int:
    """One step of both robots under the commands, then the contact state (`plant_contact`)."""
    body_move(s, 0, cu0, cr0)
    body_move(s, BODY, cu1, cr1)
    return plant_contact(s)
