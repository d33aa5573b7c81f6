"""The physical envelope of a recorded run, re-derived from the recorded poses and velocities.

Nothing here trusts what the simulator flagged: the joint deflections and the lateral force come
from the poses through `ltlcraft.sim.rod` (the verifier's derivation), the accelerations from finite
differences of the recorded actual velocities, the wall clearances from the positions and the
footprint radius. The report's limits figure, the benchmark and the tests read the same numbers.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ltlcraft.mission.model import Mission, RobotLimits
from ltlcraft.sim import rod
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
        """(T(φ̄_0) + T(φ̄_1))/L_min, L_min = L0 − F̄/k_s: what both joints within range allow
        (`ltlcraft.sim.rod.lateral_bound`)."""
        return rod.lateral_bound(mission)


def envelope(mission: Mission, t: np.ndarray, x: np.ndarray, y: np.ndarray, theta: np.ndarray,
             u: np.ndarray, r: np.ndarray, u_cmd: np.ndarray, r_cmd: np.ndarray) -> Envelope:
    """The envelope from per-agent columns of shape (n, 2) (agents in mission order), t of shape (n,)."""
    names = (mission.agents[0].name, mission.agents[1].name)
    state = rod.rod_state(mission, names, (x[:, 0], x[:, 1]), (y[:, 0], y[:, 1]), (theta[:, 0], theta[:, 1]))
    dt = np.diff(t)[:, None]
    (x0, y0), (x1, y1) = mission.workspace.bounds
    radius = np.array([a.robot.radius for a in mission.agents])
    wall = np.minimum.reduce([x - x0, x1 - x, y - y0, y1 - y]) - radius
    return Envelope(names, tuple(a.robot for a in mission.agents), t, state.psi, state.lateral,
                    u, r, u_cmd, r_cmd, np.diff(u, axis=0) / dt, np.diff(r, axis=0) / dt, wall)


def trace_envelope(mission: Mission, columns: Columns) -> Envelope:
    """The envelope of a columnar trace (`ltlcraft.trace.read_columnar`) recorded for `mission`."""
    order = [columns.agents.index(a.name) for a in mission.agents]

    def col(name: str) -> np.ndarray:
        return columns.per_agent(name)[:, order]

    return envelope(mission, columns.t, col("x"), col("y"), col("theta"), col("u"), col("r"), col("u_cmd"),
                    col("r_cmd"))
