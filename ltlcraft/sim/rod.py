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


def wrap(a: np.ndarray) -> np.ndarray:
    """Each angle wrapped to [−π, π] (an angle already there is returned exactly)."""
    return a - TWO_PI * np.rint(a * (1.0 / TWO_PI))


def unwrap(a: np.ndarray) -> np.ndarray:
    """`a` (1-d) with the 2π jumps between consecutive elements removed (`numpy.unwrap`'s result;
    `a` itself when it never jumps, which is the rule for joint angles)."""
    if len(a) < 2:
        return a
    turns = np.rint(np.diff(a) * (1.0 / TWO_PI))
    if not turns.any():
        return a
    out = a.copy()
    out[1:] -= TWO_PI * np.cumsum(turns)
    return out


def torque(obj: ObjectParams, phi: np.ndarray | float) -> np.ndarray:
    """T(φ) = k_θ φ (1 + κ φ²), elementwise."""
    return joint_torque(obj, np.asarray(phi, dtype=float))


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
    one 1-d array per agent, in that order) and the mission's start poses and object."""
    obj = mission.object
    starts = [mission.agent(name).start for name in agents]
    dx, dy = x[1] - x[0], y[1] - y[0]
    length = np.hypot(dx, dy)
    bearing = np.arctan2(dy, dx)   # from agents[0] to agents[1]
    psi0 = unwrap(wrap(bearing - theta[0] - mount_angle(starts[0], starts[1])))
    psi1 = unwrap(wrap(bearing + math.pi - theta[1] - mount_angle(starts[1], starts[0])))
    psi = np.stack([psi0, psi1], axis=1)
    tq = torque(obj, psi)
    with np.errstate(divide="ignore", invalid="ignore"):
        lateral = (tq[:, 0] + tq[:, 1]) / length
    force = obj.max_force * np.tanh(obj.stiffness * (obj.length - length) / obj.max_force)
    return RodState(length, force, psi, tq, lateral)
