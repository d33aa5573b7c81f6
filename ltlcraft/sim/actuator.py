"""What a robot's wheels do with a command: saturation, acceleration limit, first-order lag.

Per channel (body speed u, turn rate r): the command is clipped to ±max, a rate limiter moves an
internal set-point w towards it by at most max_accel·dt a step, and the actual velocity v follows w
through the exact discrete first-order lag v⁺ = v + (w − v)(1 − e^{−dt/lag}) (sim-notes §9). The
plant integrates v. With |Δw| ≤ ᾱ dt the lag's step obeys |v⁺ − v| ≤ ᾱ dt too (the error w − v
stays below ᾱ dt (1 − a)/a), and v stays within ±max as a convex mix of values within it: the
actual velocities keep every limit whatever the controller asks.
"""
from __future__ import annotations

import math

from ltlcraft.mission.model import RobotLimits


def lag_coefficient(lag: float, dt: float) -> float:
    """a = 1 − e^{−dt/lag} of the exact one-step lag (1 without lag)."""
    return 1.0 if lag <= 0.0 else 1.0 - math.exp(-dt / lag)


#: An actual velocity below this, with a zero set-point, is taken as rest (the lag's tail would
#: otherwise decay geometrically for ever; the cut moves a robot by less than 1e-9 m).
REST = 1e-9


def wheel_constants(limits: RobotLimits, dt: float) -> tuple[float, float, float, float, float]:
    """(speed limit, turn-rate limit, speed step, turn-rate step, lag coefficient): what a step reads."""
    return (limits.max_speed, limits.max_turn_rate, limits.max_accel * dt, limits.max_turn_accel * dt,
            lag_coefficient(limits.lag, dt))


class Actuator:
    """One robot's two velocity loops; `step(u_cmd, r_cmd)` once per dt returns the actual (u, r).

    The model of the wheels: the simulator runs the same operations inlined in
    `ltlcraft.sim.physics.Plant.advance` (a test holds the two equal bit for bit)."""

    __slots__ = ("_const", "_rest", "_wr", "_wu", "r", "u")

    def __init__(self, limits: RobotLimits, dt: float) -> None:
        self._const = wheel_constants(limits, dt)
        self._wu = self._wr = 0.0
        self.u = self.r = 0.0
        self._rest = True

    def step(self, u_cmd: float, r_cmd: float) -> tuple[float, float]:
        """Advance both loops by one step under the held commands; the new actual velocities.
        A robot at rest that is asked to stay there costs one test (waits are long)."""
        if self._rest and u_cmd == 0.0 and r_cmd == 0.0:
            return 0.0, 0.0
        um, rm, du, dr, a = self._const
        u_cmd = um if u_cmd > um else (-um if u_cmd < -um else u_cmd)
        r_cmd = rm if r_cmd > rm else (-rm if r_cmd < -rm else r_cmd)
        wu, wr = self._wu, self._wr
        d = u_cmd - wu
        wu = self._wu = wu + (du if d > du else (-du if d < -du else d))
        d = r_cmd - wr
        wr = self._wr = wr + (dr if d > dr else (-dr if d < -dr else d))
        u = self.u + (wu - self.u) * a
        r = self.r + (wr - self.r) * a
        if wu == 0.0 and wr == 0.0 and -REST < u < REST and -REST < r < REST:
            u = r = 0.0
            self._rest = True
        else:
            self._rest = False
        self.u, self.r = u, r
        return u, r
