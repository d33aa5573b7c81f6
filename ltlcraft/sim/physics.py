"""The plant: two unicycles (eq. 1) holding one compliant object at their mid-axle points.

Geometry, spring models and the derivatives of sim-notes §1; the exact unicycle step of §6; and
each robot's own noisy force/torque sensor. The two-robot `Plant` owns the poses; only `world.py`
touches it.
"""
from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ltlcraft.mission.model import Noise, ObjectParams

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


def joint_torque(obj: ObjectParams, phi: float) -> float:
    """T(φ) = k_θ φ (1 + κ φ²): odd, strictly increasing, T(0) = 0."""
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
    Iterating gives the same stream as `draw` (one shared iterator), without a call per tick."""

    __slots__ = ("_rngs", "_sigma", "_bias", "_stream")

    def __init__(self, rngs: Sequence[np.random.Generator], noise: Noise,
                 biases: Sequence[tuple[float, float, float]] | None = None) -> None:
        self._rngs = tuple(rngs)
        k = len(self._rngs)
        self._sigma = np.tile([noise.force, noise.torque, noise.lateral], k)[:, None]
        self._bias = np.zeros((3 * k, 1)) if biases is None else np.asarray(biases, dtype=float).reshape(3 * k, 1)
        self._stream = self._blocks()

    def _blocks(self) -> Iterator[tuple[float, ...]]:
        while True:
            z = np.concatenate([rng.standard_normal((NOISE_BLOCK, 3)) for rng in self._rngs], axis=1).T
            # one tuple of Python floats per tick
            yield from zip(*(z * self._sigma + self._bias).tolist(), strict=True)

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
    """Both poses and the true contact state they imply (world side only)."""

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


_new_state = tuple.__new__


class Plant:
    """Two unicycles and the object between them: poses, exact integration, true contact state.

    The joint deflections ψ_i = atan2(p_j − p_i) − θ_i − β_i are tracked unwrapped: a torsion
    spring wound past ±π keeps its sign (the leader's joint is unbounded, sim-notes §8.9), so T
    stays continuous in time.

    `read` and `advance` run once per tick each: they inline `wrap`, `axial_force`,
    `joint_torque` and `unicycle_step` with the object's constants bound once, operation for
    operation the same expressions (so the same bits), at a fraction of the calls.
    """

    __slots__ = ("obj", "betas", "dt", "_x0", "_y0", "_t0", "_x1", "_y1", "_t1", "_psi0", "_psi1", "_const")

    def __init__(self, obj: ObjectParams, poses: tuple[tuple[float, float, float], tuple[float, float, float]],
                 dt: float) -> None:
        self.obj = obj
        self.betas = (mount_angle(poses[0], poses[1]), mount_angle(poses[1], poses[0]))
        self.dt = dt
        (self._x0, self._y0, self._t0), (self._x1, self._y1, self._t1) = poses
        a01 = math.atan2(self._y1 - self._y0, self._x1 - self._x0)
        self._psi0 = wrap(a01 - self._t0 - self.betas[0])
        self._psi1 = wrap(a01 + math.pi - self._t1 - self.betas[1])
        self._const = (*self.betas, obj.length, obj.stiffness, obj.max_force, CRUSH_SHARE * obj.max_force,
                       obj.torsion, obj.kappa)

    def place(self, i: int, pose: tuple[float, float, float]) -> None:
        """Move robot i (tests and set-up); the deflections keep unwrapping from their last values."""
        if i == 0:
            self._x0, self._y0, self._t0 = pose
        else:
            self._x1, self._y1, self._t1 = pose

    def read(self) -> State:
        """Poses and true L, F, ψ, T, lateral force; raises ContactLost outside the force model."""
        b0, b1, l0, ks, fmax, crush, kth, kappa = self._const
        x0, y0, t0, x1, y1, t1 = self._x0, self._y0, self._t0, self._x1, self._y1, self._t1
        dx, dy = x1 - x0, y1 - y0
        length = _hypot(dx, dy)
        a01 = _atan2(dy, dx)
        p0, p1 = self._psi0, self._psi1
        psi0 = self._psi0 = p0 + ((a01 - t0 - b0 - p0 + _PI) % TWO_PI - _PI)
        psi1 = self._psi1 = p1 + ((a01 + _PI - t1 - b1 - p1 + _PI) % TWO_PI - _PI)
        force = fmax * _tanh(ks * (l0 - length) / fmax)
        if length >= l0:
            raise ContactLost("contact_lost", length, force)
        if force >= crush:
            raise ContactLost("crushed", length, force)
        tq0 = kth * psi0 * (1.0 + kappa * psi0 * psi0)
        tq1 = kth * psi1 * (1.0 + kappa * psi1 * psi1)
        return _new_state(State, (x0, y0, t0, x1, y1, t1, length, force, psi0, psi1, tq0, tq1, (tq0 + tq1) / length))

    def advance(self, u0: float, r0: float, u1: float, r1: float) -> None:
        """One exact step of both unicycles under held inputs (`unicycle_step`, inlined)."""
        dt = self.dt
        th = self._t0
        if abs(r0) < 1e-9:
            self._x0 += u0 * dt * _cos(th)
            self._y0 += u0 * dt * _sin(th)
            self._t0 = th + r0 * dt
        else:
            th2 = self._t0 = th + r0 * dt
            k = u0 / r0
            self._x0 += k * (_sin(th2) - _sin(th))
            self._y0 -= k * (_cos(th2) - _cos(th))
        th = self._t1
        if abs(r1) < 1e-9:
            self._x1 += u1 * dt * _cos(th)
            self._y1 += u1 * dt * _sin(th)
            self._t1 = th + r1 * dt
        else:
            th2 = self._t1 = th + r1 * dt
            k = u1 / r1
            self._x1 += k * (_sin(th2) - _sin(th))
            self._y1 -= k * (_cos(th2) - _cos(th))
