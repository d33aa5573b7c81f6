"""The rod between the two robots, re-derived from their recorded poses alone.

One derivation, used by the verifier's physical checks (`ltlcraft.verify_physics`) and by the
physical envelope of a run (`ltlcraft.sim.envelope`, the report's limits figure and the tests):
the rod runs between the two mid-axle points; each robot's mount angle β_i comes from the start
poses (sim-notes §1), its joint deflection is ψ_i = atan2(p_j − p_i) − θ_i − β_i, wrapped to
[−π, π] on the first sample and unwrapped over time; the torques T(ψ_i) and the lateral force
(T(ψ_0) + T(ψ_1))/L follow from the torque model, the axial force F̄ tanh(k_s (L0 − L)/F̄) from
the rod's length. Nothing the recording says about its own physics is used.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ltlcraft.mission.model import Mission, ObjectParams
from ltlcraft.sim.physics import joint_torque, mount_angle

TWO_PI = 2.0 * math.pi


def wrap(a: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Each angle wrapped to [−π, π] (an angle already there is returned exactly); into `out`
    when given (`a` itself may be: the wrap in place)."""
    turns = np.multiply(a, 1.0 / TWO_PI)
    np.rint(turns, out=turns)
    turns *= TWO_PI
    return np.subtract(a, turns, out=out)


def unwrap(a: np.ndarray) -> np.ndarray:
    """`a` (1-d) with the 2π jumps between consecutive elements removed (`numpy.unwrap`'s result;
    `a` itself when it never jumps, which is the rule for joint angles)."""
    if len(a) < 2:
        return a
    turns = np.diff(a)
    turns *= 1.0 / TWO_PI
    np.rint(turns, out=turns)
    if not turns.any():
        return a
    out = a.copy()
    out[1:] -= TWO_PI * np.cumsum(turns)
    return out


def torque(obj: ObjectParams, phi: np.ndarray | float) -> np.ndarray:
    """T(φ) = k_θ φ (1 + κ φ²), elementwise: `joint_torque`'s operations in its order (so the same
    floats), with two arrays of fresh memory instead of five."""
    phi = np.asarray(phi, dtype=float)
    if phi.ndim == 0:
        return np.asarray(joint_torque(obj, phi))
    grow = np.multiply(phi, obj.kappa)
    grow *= phi
    grow += 1.0
    out = np.multiply(phi, obj.torsion)
    out *= grow
    return out


def min_length(obj: ObjectParams) -> float:
    """L_min = L0 − F̄/k_s: the shortest rod the force bound allows in the linear spring's terms."""
    return obj.length - obj.max_force / obj.stiffness


def lateral_bound(mission: Mission) -> float:
    """(T(φ̄_0) + T(φ̄_1))/L_min: the most lateral force joints within their limits give
    (2T(φ̄)/L_min for equal limits, sim-notes §9); infinite when L_min ≤ 0."""
    obj = mission.object
    lmin = min_length(obj)
    if lmin <= 0:
        return math.inf
    return float(sum(torque(obj, a.robot.joint_limit) for a in mission.agents)) / lmin


@dataclass(frozen=True, slots=True)
class RodState:
    """The pair's true state from the poses alone, one row per sample, agent columns in the
    order the poses were given: rod length L (m), axial force F (N), joint deflections ψ (rad,
    unwrapped from the first sample) and their torques (N·m), lateral force (N)."""

    length: np.ndarray
    force: np.ndarray
    psi: np.ndarray
    torque: np.ndarray
    lateral: np.ndarray


def rod_state(mission: Mission, agents: tuple[str, str], x: tuple[np.ndarray, np.ndarray],
              y: tuple[np.ndarray, np.ndarray], theta: tuple[np.ndarray, np.ndarray]) -> RodState:
    """L, F, ψ, T(ψ) and the lateral force of every sample from the poses of `agents` (x, y, θ:
    one 1-d array per agent, in that order) and the mission's start poses and object.

    Computed in place where it can be (each step the same operation on the same floats as the
    plain expression): on a long trace fresh memory costs more than the arithmetic."""
    obj = mission.object
    starts = [mission.agent(name).start for name in agents]
    dx, dy = np.subtract(x[1], x[0]), np.subtract(y[1], y[0])
    length = np.hypot(dx, dy)
    bearing = np.arctan2(dy, dx)   # from agents[0] to agents[1]
    psi = np.empty((len(length), 2), order="F")   # (each agent's column contiguous)
    np.subtract(bearing, theta[0], out=psi[:, 0])
    psi[:, 0] -= mount_angle(starts[0], starts[1])
    bearing += math.pi
    np.subtract(bearing, theta[1], out=psi[:, 1])
    psi[:, 1] -= mount_angle(starts[1], starts[0])
    del bearing
    for col in (0, 1):
        wrapped = wrap(psi[:, col], out=psi[:, col])
        unwrapped = unwrap(wrapped)
        if unwrapped is not wrapped:
            psi[:, col] = unwrapped
    tq = torque(obj, psi)
    lateral = np.add(tq[:, 0], tq[:, 1], out=dx)
    with np.errstate(divide="ignore", invalid="ignore"):
        lateral /= length
    force = np.subtract(obj.length, length, out=dy)
    force *= obj.stiffness
    force /= obj.max_force
    np.tanh(force, out=force)
    force *= obj.max_force
    return RodState(length, force, psi, tq, lateral)
