"""The object's springs read backwards from a robot's own sensors (`ltlcraft.sim.leader`'s
`joint_angle`, `rod_length` and `axial_slope`) compiled, for objects given by their parameters:
the leader's estimates, the waiting robot's own-motion discount and the rival watch all use them."""
from __future__ import annotations

import math

from ltlcraft.sim.fast.jit import njit
from ltlcraft.sim.fast.pymath import pmax, pmin


@njit
def joint_angle(kappa: float, torsion: float, torque: float) -> float:
    """`leader.joint_angle` for an object with κ = kappa and k_θ = torsion."""
    if kappa <= 0.0:
        return torque / torsion
    p = 1.0 / (3.0 * kappa)
    q = torque / (2.0 * torsion * kappa)
    root = math.sqrt(q * q + p * p * p)
    return (math.copysign(abs(q + root) ** (1.0 / 3.0), q + root)
            + math.copysign(abs(q - root) ** (1.0 / 3.0), q - root))


@njit
def rod_length(length: float, max_force: float, stiffness: float, force: float) -> float:
    """`leader.rod_length` for an object with L0 = length, F̄ = max_force and k_s = stiffness."""
    share = pmax(0.0, pmin(0.99, force / max_force))
    return length - max_force / stiffness * math.atanh(share)


@njit
def axial_slope(max_force: float, stiffness: float, force: float) -> float:
    """`leader.axial_slope` for an object with F̄ = max_force and k_s = stiffness."""
    share = pmax(-0.99, pmin(0.99, force / max_force))
    return stiffness * (1.0 - share * share)
