"""The plant: two unicycles (eq. 1) holding one compliant object at their mid-axle points.

Geometry, spring models and the derivatives of sim-notes §1; the exact unicycle step of §6; and
each robot's own noisy force/torque sensor. The two-robot `Plant` owns the poses; only `world.py`
touches it.
"""
from __future__ import annotations

import math
from collections.abc import Generator, Iterator, Sequence
from dataclasses import dataclass
from itertools import chain
from typing import NamedTuple, TypeVar

import numpy as np

from ltlcraft.mission.model import Noise, ObjectParams, RobotLimits
from ltlcraft.sim.actuator import REST, wheel_constants

#: A float (the plant, feasibility) or an array of floats (the verifier, the envelope): the same formula for both.
FloatOrArray = TypeVar("FloatOrArray", float, np.ndarray)

TWO_PI = 2.0 * math.pi
_PI = math.pi
_atan2, _cos, _hypot, _sin, _tanh = math.atan2, math.cos, math.hypot, math.sin, math.tanh  # bound once: hot path
#: Compression beyond this share of F̄ is outside what the tanh model represents: the run stops
#: as "crushed" (F = 0.999 F̄ needs δx = 3.8 F̄/k_s, 0.46 m for the default object).
CRUSH_SHARE = 0.999
#: Noise samples drawn per block (per channel); blocks keep the per-tick cost at a list lookup.
NOISE_BLOCK = 8192


def wrap(a: float) -> float:
    """Angle wrapped to [-π, π)."""
    return (a + math.pi) % TWO_PI - math.pi


def mount_angle(own: tuple[float, float, float], partner: tuple[float, float, float]) -> float:
    """β_i: 0 when the rod leaves the robot's front at the start (rear robot), π when it leaves its back."""
    x, y, th = own
    bearing = math.atan2(partner[1] - y, partner[0] - x) - th
    return 0.0 if math.cos(bearing) >= 0.0 else math.pi


def axial_force(obj: ObjectParams, length: float) -> float:
    """F = F̄ tanh(k_s (L0 − L)/F̄): positive in compression, strictly decreasing in L, |F| < F̄."""
    return obj.max_force * math.tanh(obj.stiffness * (obj.length - length) / obj.max_force)


def axial_force_slope(obj: ObjectParams, length: float) -> float:
    """∂F/∂L (< 0)."""
    th = math.tanh(obj.stiffness * (obj.length - length) / obj.max_force)
    return -obj.stiffness * (1.0 - th * th)


def joint_torque(obj: ObjectParams, phi: FloatOrArray) -> FloatOrArray:
    """T(φ) = k_θ φ (1 + κ φ²): odd, strictly increasing, T(0) = 0; of one angle or elementwise."""
    return obj.torsion * phi * (1.0 + obj.kappa * phi * phi)


def joint_torque_slope(obj: ObjectParams, phi: float) -> float:
    """∂T/∂φ (> 0)."""
    return obj.torsion * (1.0 + 3.0 * obj.kappa * phi * phi)


@dataclass(frozen=True, slots=True)
class Geometry:
    """Eq. (2) in the mount-angle convention: L, rod angle θ (follower → leader), φ_l, φ_f."""

    length: float
    theta: float
    phi_l: float
    phi_f: float


def geometry(leader: tuple[float, float, float], beta_l: float,
             follower: tuple[float, float, float], beta_f: float) -> Geometry:
    """L, θ, φ_l = wrap(θ_l + β_l + π − θ) and φ_f = wrap(θ − θ_f − β_f)."""
    dx, dy = leader[0] - follower[0], leader[1] - follower[1]
    theta = math.atan2(dy, dx)
    return Geometry(math.hypot(dx, dy), theta,
                    wrap(leader[2] + beta_l + math.pi - theta), wrap(theta - follower[2] - beta_f))


def effective_speeds(u_l: float, beta_l: float, u_f: float, beta_f: float) -> tuple[float, float]:
    """Body speeds along the effective headings θ_l + β_l + π and θ_f + β_f (eqs. 5–6 use these)."""
    return -math.cos(beta_l) * u_l, math.cos(beta_f) * u_f


def force_rate(obj: ObjectParams, g: Geometry, ue_l: float, ue_f: float) -> float:
    """Eq. (5): Ḟ = ∂F/∂L (u_l cos φ_l − u_f cos φ_f), effective speeds."""
    return axial_force_slope(obj, g.length) * (ue_l * math.cos(g.phi_l) - ue_f * math.cos(g.phi_f))


def torque_rate(obj: ObjectParams, g: Geometry, ue_l: float, ue_f: float, r_f: float) -> float:
    """Corrected eq. (6): Ṫ = ∂T/∂φ_f (−r_f + (u_l sin φ_l + u_f sin φ_f)/L); the paper prints cos φ_l."""
    return joint_torque_slope(obj, g.phi_f) * (
        -r_f + (ue_l * math.sin(g.phi_l) + ue_f * math.sin(g.phi_f)) / g.length)


def unicycle_step(x: float, y: float, th: float, u: float, r: float, dt: float) -> tuple[float, float, float]:
    """Exact zero-order-hold step of eq. (1): an arc of curvature r/u (a segment when |r| < 1e-9)."""
    if abs(r) < 1e-9:
        return x + u * dt * math.cos(th), y + u * dt * math.sin(th), th + r * dt
    th2 = th + r * dt
    k = u / r
    return x + k * (math.sin(th2) - math.sin(th)), y - k * (math.cos(th2) - math.cos(th)), th2


class NoiseSource:
    """Seeded Gaussian noise for the sensors of several robots, three channels each (F, T, lateral):
    robot i's channels come from its own generator, drawn in blocks so a tick costs one lookup.
    Iterating gives the same stream as `draw` (one shared iterator), without a call per tick: a
    chain of one `zip` per block, so a tick resumes no Python frame."""

    __slots__ = ("_rngs", "_sigma", "_bias", "_stream")

    def __init__(self, rngs: Sequence[np.random.Generator], noise: Noise,
                 biases: Sequence[tuple[float, float, float]] | None = None) -> None:
        self._rngs = tuple(rngs)
        k = len(self._rngs)
        self._sigma = np.tile([noise.force, noise.torque, noise.lateral], k)[:, None]
        self._bias = np.zeros((3 * k, 1)) if biases is None else np.asarray(biases, dtype=float).reshape(3 * k, 1)
        self._stream: Iterator[tuple[float, ...]] = chain.from_iterable(iter(self._block, None))

    def block(self) -> np.ndarray:
        """The next NOISE_BLOCK ticks as an array, one row per channel (F, T, lateral of robot 0,
        then of robot 1, ...), one column per tick: what iterating yields, drawn the same way
        (the compiled fast path reads the array; both must not be used on one source)."""
        z = np.concatenate([rng.standard_normal((NOISE_BLOCK, 3)) for rng in self._rngs], axis=1).T
        return z * self._sigma + self._bias

    def _block(self) -> Iterator[tuple[float, ...]]:
        """The next NOISE_BLOCK ticks, one tuple of Python floats per tick."""
        return zip(*self.block().tolist(), strict=True)

    def __iter__(self) -> Iterator[tuple[float, ...]]:
        return self._stream

    def draw(self) -> tuple[float, ...]:
        """The next offsets (bias plus noise): F, T, lateral of robot 0, then of robot 1, ..."""
        return next(self._stream)


class ContactLost(Exception):
    """The object fell (F ≤ 0) or was crushed (F ≥ 0.999 F̄); `reason` is "contact_lost" or "crushed"."""

    def __init__(self, reason: str, length: float, force: float) -> None:
        super().__init__(f"{reason}: L = {length:.4f} m, F = {force:.3f} N")
        self.reason = reason
        self.length = length
        self.force = force


class State(NamedTuple):
    """Both poses, the true contact state they imply and the wheels' actual velocities over the
    step that led here (world side only)."""

    x0: float
    y0: float
    th0: float
    x1: float
    y1: float
    th1: float
    length: float
    force: float
    psi0: float     # unwrapped joint deflections ψ_i
    psi1: float
    tq0: float      # T(ψ_i)
    tq1: float
    lateral: float  # (T(ψ_0) + T(ψ_1))/L, felt by both robots
    u0: float       # actual body speeds and turn rates (0 before the first step)
    r0: float
    u1: float
    r1: float


#: The commanded (u0, r0, u1, r1) one step of the plant takes.
Commands = tuple[float, float, float, float]
#: A `State`'s values as a plain tuple, in its field order: what the clock yields (a NamedTuple
#: instance is built outside the tuple free list and copied into: ~0.25 µs a step more, measured).
Values = tuple[float, ...]
_new_state = tuple.__new__


class Plant:
    """Two robots and the object between them: wheels, poses, exact integration, true contact state.

    Each robot's wheels (`ltlcraft.sim.actuator`, its `RobotLimits`) turn the commanded (u, r)
    into actual velocities, which the exact unicycle step (eq. 1) integrates.

    The joint deflections ψ_i = atan2(p_j − p_i) − θ_i − β_i are tracked unwrapped: a torsion
    spring wound past ±π keeps its sign (the leader's joint is unbounded, sim-notes §8.9), so T
    stays continuous in time.

    `ticks` is the plant's clock, a generator: it yields the State now, and for each
    `ticks.send(commands)` the State one step later, each as `Values` (the State's fields as a
    plain tuple), raising ContactLost when the force model no longer holds. `read` and
    `advance` are the same clock as `State`s for callers that take one step at a time; `place`
    moves a robot before the clock starts.

    The clock runs ~10⁵ times per simulated minute on an interpreter where each operation
    counts, so its state lives in generators' locals (no attribute traffic, three resumes a
    step instead of five calls: the plant's and each robot's `_body`), and it inlines `wrap`,
    `axial_force`, `joint_torque`, `Actuator.step` and `unicycle_step`, operation for operation
    the same expressions (so the same bits; tests hold them equal).
    """

    __slots__ = ("obj", "betas", "dt", "robots", "_poses", "_psi", "_state", "ticks")

    def __init__(self, obj: ObjectParams, poses: tuple[tuple[float, float, float], tuple[float, float, float]],
                 dt: float, robots: tuple[RobotLimits, RobotLimits] = (RobotLimits(), RobotLimits())) -> None:
        self.obj = obj
        self.betas = (mount_angle(poses[0], poses[1]), mount_angle(poses[1], poses[0]))
        self.dt = dt
        self.robots = robots
        (x0, y0, t0), (x1, y1, t1) = self._poses = list(poses)
        a01 = math.atan2(y1 - y0, x1 - x0)
        self._psi = (wrap(a01 - t0 - self.betas[0]), wrap(a01 + math.pi - t1 - self.betas[1]))
        self._state: State | None = None
        self.ticks: Generator[Values, Commands, None] = self._clock()

    def place(self, i: int, pose: tuple[float, float, float]) -> None:
        """Move robot i before the clock starts (tests and set-up); the deflections unwrap from
        those of the poses the plant was built with."""
        if self._state is not None:
            msg = "Plant.place after the clock started"
            raise RuntimeError(msg)
        self._poses[i] = pose

    def read(self) -> State:
        """The state now (the first call starts the clock); raises ContactLost outside the force model."""
        if self._state is None:
            self._state = _new_state(State, next(self.ticks))
        return self._state

    def advance(self, u0: float, r0: float, u1: float, r1: float) -> State:
        """One step under the commanded (u, r) of each robot; the state after it."""
        self.read()
        self._state = _new_state(State, self.ticks.send((u0, r0, u1, r1)))
        return self._state

    def _clock(self) -> Generator[Values, Commands, None]:
        """`ticks`: the contact state (`geometry`, `axial_force`, `joint_torque`, inlined) of the
        poses each robot's `_body` moves to under the commands sent."""
        obj, dt = self.obj, self.dt
        b0, b1 = self.betas
        l0, ks, fmax, crush, kth, kappa = (obj.length, obj.stiffness, obj.max_force, CRUSH_SHARE * obj.max_force,
                                           obj.torsion, obj.kappa)
        pi, two_pi, atan2, hypot, tanh = _PI, TWO_PI, _atan2, _hypot, _tanh
        psi0, psi1 = self._psi
        body0, body1 = (_body(limits, pose, dt) for limits, pose in zip(self.robots, self._poses, strict=True))
        x0, y0, t0, u0, r0 = next(body0)
        x1, y1, t1, u1, r1 = next(body1)
        move0, move1 = body0.send, body1.send
        while True:
            dx, dy = x1 - x0, y1 - y0
            length = hypot(dx, dy)
            a01 = atan2(dy, dx)
            psi0 = psi0 + ((a01 - t0 - b0 - psi0 + pi) % two_pi - pi)
            psi1 = psi1 + ((a01 + pi - t1 - b1 - psi1 + pi) % two_pi - pi)
            force = fmax * tanh(ks * (l0 - length) / fmax)
            if length >= l0:
                raise ContactLost("contact_lost", length, force)
            if force >= crush:
                raise ContactLost("crushed", length, force)
            tq0 = kth * psi0 * (1.0 + kappa * psi0 * psi0)
            tq1 = kth * psi1 * (1.0 + kappa * psi1 * psi1)
            cu0, cr0, cu1, cr1 = yield (x0, y0, t0, x1, y1, t1, length, force, psi0, psi1, tq0, tq1,
                                        (tq0 + tq1) / length, u0, r0, u1, r1)
            x0, y0, t0, u0, r0 = move0((cu0, cr0))
            x1, y1, t1, u1, r1 = move1((cu1, cr1))


#: A robot's (x, y, θ, u, r): its pose and the actual velocities that brought it there.
Body = tuple[float, float, float, float, float]
Pose = tuple[float, float, float]


def _body(limits: RobotLimits, pose: Pose, dt: float) -> Generator[Body, tuple[float, float], None]:
    """One robot's clock: yields its pose and velocities, and for each commanded (u, r) sent, the
    same one step later: the command through the wheels (`Actuator.step`), then the exact
    unicycle step (`unicycle_step`) under the actual velocities. Both inlined with the same
    operations (the clip bounds negated once: −x is exact), sin and cos of the heading kept
    from the step that set it, |r| < 1e-9 as −1e-9 < r < 1e-9."""
    um, rm, du, dr, a = wheel_constants(limits, dt)
    nu, nr, ndu, ndr = -um, -rm, -du, -dr
    rest, sin, cos = REST, _sin, _cos
    x, y, th = pose
    s, c = sin(th), cos(th)
    wu = wr = 0.0                  # the wheels' rate-limited set-points
    u = r = 0.0                    # the actual velocities
    still = True                   # the wheels at rest (`Actuator`'s rest)
    cu, cr = yield (x, y, th, u, r)
    while True:
        if still and cu == 0.0 and cr == 0.0:      # at rest and asked to stay: one test
            u = r = 0.0
        else:
            cu = um if cu > um else (nu if cu < nu else cu)
            cr = rm if cr > rm else (nr if cr < nr else cr)
            d = cu - wu
            wu = wu + (du if d > du else (ndu if d < ndu else d))
            d = cr - wr
            wr = wr + (dr if d > dr else (ndr if d < ndr else d))
            u = u + (wu - u) * a
            r = r + (wr - r) * a
            still = wu == 0.0 and wr == 0.0 and -rest < u < rest and -rest < r < rest
            if still:
                u = r = 0.0
        if -1e-9 < r < 1e-9:
            x += u * dt * c
            y += u * dt * s
            t = th + r * dt
            if t != th or t == 0.0:                # a new heading (or a zero, whose sign sin keeps)
                s, c = sin(t), cos(t)
            th = t
        else:
            th = th + r * dt
            k = u / r
            s2, c2 = sin(th), cos(th)
            x += k * (s2 - s)
            y -= k * (c2 - c)
            s, c = s2, c2
        cu, cr = yield (x, y, th, u, r)
