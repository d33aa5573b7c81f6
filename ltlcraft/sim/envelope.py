"""The physical envelope of a recorded run, re-derived from the recorded poses and velocities.

Nothing here trusts what the simulator flagged: the joint deflections come from the poses (the
rod runs between the two mid-axle points; each robot's mount angle from the start poses), the
lateral force from those deflections through the torque model, the accelerations from finite
differences of the recorded actual velocities, the wall clearances from the positions and the
footprint radius. The report's limits figure, the benchmark and the tests read the same numbers.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ltlcraft.mission.model import Mission, RobotLimits
from ltlcraft.sim.physics import mount_angle
from ltlcraft.trace import Columns


@dataclass(frozen=True, slots=True)
class Envelope:
    """Per-sample signals, columns in the order of `agents`: joint deflection ψ (rad), lateral
    force (N, the same at both contacts), actual and commanded u (m/s) and r (rad/s), the
    actual accelerations between consecutive samples (length n − 1), and each footprint's
    clearance to the nearest wall (m, negative when outside)."""

    agents: tuple[str, ...]
    limits: tuple[RobotLimits, ...]
    t: np.ndarray
    joint: np.ndarray
    lateral: np.ndarray
    u: np.ndarray
    r: np.ndarray
    u_cmd: np.ndarray
    r_cmd: np.ndarray
    du: np.ndarray
    dr: np.ndarray
    wall: np.ndarray

    def lateral_bound(self, mission: Mission) -> float:
        """2·T(joint limit)/L_min, L_min = L0 − F̄/k_s: what both joints within range allow."""
        obj = mission.object
        phi = min(lim.joint_limit for lim in self.limits)
        torque = obj.torsion * phi * (1.0 + obj.kappa * phi * phi)
        return 2.0 * torque / (obj.length - obj.max_force / obj.stiffness)


def _unwrapped_bearing(px: np.ndarray, py: np.ndarray, qx: np.ndarray, qy: np.ndarray) -> np.ndarray:
    return np.unwrap(np.arctan2(qy - py, qx - px))


def envelope(mission: Mission, t: np.ndarray, x: np.ndarray, y: np.ndarray, theta: np.ndarray,
             u: np.ndarray, r: np.ndarray, u_cmd: np.ndarray, r_cmd: np.ndarray) -> Envelope:
    """The envelope from per-agent columns of shape (n, 2) (agents in mission order), t of shape (n,)."""
    obj = mission.object
    starts = [a.start for a in mission.agents]
    joints = []
    for i in (0, 1):
        j = 1 - i
        beta = mount_angle(starts[i], starts[j])
        rel = _unwrapped_bearing(x[:, i], y[:, i], x[:, j], y[:, j]) - np.unwrap(theta[:, i]) - beta
        rel -= 2.0 * np.pi * np.round(rel[0] / (2.0 * np.pi))   # the start deflection in [-π, π]
        joints.append(rel)
    joint = np.stack(joints, axis=1)
    torque = obj.torsion * joint * (1.0 + obj.kappa * joint * joint)
    length = np.hypot(x[:, 1] - x[:, 0], y[:, 1] - y[:, 0])
    lateral = (torque[:, 0] + torque[:, 1]) / length
    dt = np.diff(t)[:, None]
    (x0, y0), (x1, y1) = mission.workspace.bounds
    radius = np.array([a.robot.radius for a in mission.agents])
    wall = np.minimum.reduce([x - x0, x1 - x, y - y0, y1 - y]) - radius
    return Envelope(tuple(a.name for a in mission.agents), tuple(a.robot for a in mission.agents), t, joint, lateral,
                    u, r, u_cmd, r_cmd, np.diff(u, axis=0) / dt, np.diff(r, axis=0) / dt, wall)


def trace_envelope(mission: Mission, columns: Columns) -> Envelope:
    """The envelope of a columnar trace (`ltlcraft.trace.read_columnar`) recorded for `mission`."""
    order = [columns.agents.index(a.name) for a in mission.agents]

    def col(name: str) -> np.ndarray:
        return columns.per_agent(name)[:, order]

    return envelope(mission, columns.t, col("x"), col("y"), col("theta"), col("u"), col("r"), col("u_cmd"),
                    col("r_cmd"))
