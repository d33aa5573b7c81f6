"""The leader's closed-loop steering to a waypoint: Aicardi, Casalino, Bicchi, Balestrino (1995).

Goal frame at the waypoint centre with zero orientation; e = ‖c − p‖, ϑ = atan2(c − p),
α = wrap(ϑ − θ). With u = γ e cos α and r = kα + γ (cos α sin α/α)(α + hϑ) the Lyapunov function
V = ½(λe² + α² + hϑ²) has V̇ = −λγe²cos²α − kα² ≤ 0; both inputs are scaled by one factor to meet
the speed limits, which re-parametrises time but keeps the path (sim-notes §2).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ltlcraft.mission.model import Gains

TWO_PI = 2.0 * math.pi
_PI = math.pi
_atan2, _cos, _hypot, _sin = math.atan2, math.cos, math.hypot, math.sin   # bound once: called every step


@dataclass(frozen=True, slots=True)
class Steering:
    """The law's gains, speed limits and arrival rule (e ≤ radius and |θ| ≤ heading)."""

    gamma: float
    k: float
    h: float
    u_max: float
    r_max: float
    radius: float
    heading: float  # rad

    @classmethod
    def from_gains(cls, g: Gains) -> Steering:
        """The steering law with the gains of a mission's `controllers` section."""
        return cls(g.gamma, g.k, g.h, g.u_max, g.r_max, g.arrive_radius, math.radians(g.arrive_heading_deg))

    def command(self, x: float, y: float, th: float, gx: float, gy: float) -> tuple[float, float] | None:
        """(u, r) towards the goal (gx, gy) from pose (x, y, th), or None once arrived: inside the
        arrival ball with near-zero heading (the ball test alone lets 30° through)."""
        dx, dy = gx - x, gy - y
        e = _hypot(dx, dy)
        if e <= self.radius and abs((th + _PI) % TWO_PI - _PI) <= self.heading:
            return None
        vt = _atan2(dy, dx)
        a = (vt - th + _PI) % TWO_PI - _PI
        ca = _cos(a)
        sinc = _sin(a) / a if abs(a) > 1e-9 else 1.0
        gamma = self.gamma
        u = gamma * e * ca
        r = self.k * a + gamma * ca * sinc * (a + self.h * vt)
        s = 1.0
        au, ar = abs(u), abs(r)
        if au > self.u_max:
            s = self.u_max / au
        if ar * s > self.r_max:
            s = self.r_max / ar
        return s * u, s * r
