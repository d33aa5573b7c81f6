"""What a mission must satisfy for the co-simulation to serve it within the robots' limits.

`ltlcraft.mission.validate.problems` yields these after the mission's structural rules (so
the YAML loader locates them, file:line:col, and every other way of building a mission gets the
same message); each names the spec path it is about (e.g. `regions.P2.center`):
- the paper's funnel feasibility (sim-notes §3): 0 < F(0) − F_d < ρ_f(0) (i.e. ρ_f(0) > 2|e_f(0)|),
  ρ_f < F̄ − F_d, |T(0)| < ρ_τ(0) and ρ_τ < T(joint limit), so the follower's joint stays in range;
- the robots: joint limits below π/2, a spin amplitude each robot's turn rate and turn
  acceleration can produce (`ltlcraft.sim.sync.spin_limit`);
- the arena: both footprints inside the bounds at the start, and for each region an agent serves
  a radius no smaller than the arrival radius (the leader stops within it and provides there) and
  a manoeuvre from the start configuration that brings the leader there with both robots inside
  (`ltlcraft.sim.manoeuvre.plan_leg`, as the leader will plan it).
"""
from __future__ import annotations

import math

from ltlcraft.mission.model import Mission
from ltlcraft.mission.validate import Problem
from ltlcraft.sim.leader import ACCEL, PLAN_MARGIN, TRACK_MARGIN, axial_slope, rod_length
from ltlcraft.sim.manoeuvre import Arena, reachable
from ltlcraft.sim.physics import axial_force, joint_torque, mount_angle, wrap
from ltlcraft.sim.sync import spin_limit


def problems(mission: Mission) -> list[Problem]:
    """Everything that keeps the co-simulation from serving `mission` within the limits (empty: fine)."""
    out = _funnels(mission) + _robots(mission) + _detection(mission)
    arena = _starts(mission)
    return out + (arena or _regions(mission))


def _funnels(m: Mission) -> list[Problem]:
    g, obj = m.controllers, m.object
    out = []
    room = obj.max_force - g.f_d
    for key in ("rho_f0", "rho_f_inf"):
        if getattr(g, key) >= room:
            out.append(Problem(f"controllers.{key}", f"{key} = {getattr(g, key):g} N must be below F̄ − F_d = "
                               f"{room:g} N (the force funnel must fit the object's force range)"))
    phi = min(a.robot.joint_limit for a in m.agents)
    t_max = joint_torque(obj, phi)
    for key in ("rho_tau0", "rho_tau_inf"):
        if getattr(g, key) >= t_max:
            out.append(Problem(f"controllers.{key}", f"{key} = {getattr(g, key):g} N·m must be below "
                               f"T(joint_limit) = {t_max:.3g} N·m, or the follower's joint may leave its range"))
    a, b = m.agents
    force = axial_force(obj, math.dist(a.start[:2], b.start[:2]))
    if not 0.0 < force - g.f_d < g.rho_f0:
        out.append(Problem("controllers.rho_f0", f"the start force F(0) = {force:.3g} N must lie inside the "
                           f"initial funnel F_d < F(0) < F_d + rho_f0 = {g.f_d:g} .. {g.f_d + g.rho_f0:g} N "
                           "(i.e. rho_f(0) > 2|e_f(0)|)"))
    follower = b if a.leader else a
    leader = a if a.leader else b
    beta = mount_angle(follower.start, leader.start)
    bearing = math.atan2(leader.start[1] - follower.start[1], leader.start[0] - follower.start[0])
    torque = joint_torque(obj, wrap(bearing - follower.start[2] - beta))
    if not abs(torque) < g.rho_tau0:
        out.append(Problem("controllers.rho_tau0", f"the follower's start torque |T(0)| = {abs(torque):.3g} N·m "
                           f"must lie inside the initial funnel rho_tau0 = {g.rho_tau0:g} N·m"))
    return out


def _detection(m: Mission) -> list[Problem]:
    g = m.controllers
    out = []
    if g.arrive_radius < MIN_ARRIVE:
        out.append(Problem("controllers.arrive_radius", f"arrive_radius = {g.arrive_radius:g} m is below "
                           f"{MIN_ARRIVE:g} m: the leader's tracking stops a few cm off its path's end, so it "
                           "would stand short of the region's centre"))
    if not g.detect_ratio < 1.0:
        out.append(Problem("controllers.detect_ratio", f"detect_ratio = {g.detect_ratio:g} must be below 1 (the "
                           "tone's share of the window energy): at 1 or more no spin is ever detected"))
    return out


def _robots(m: Mission) -> list[Problem]:
    out = []
    f_syn, amp = m.protocol.f_syn, m.controllers.spin_amplitude
    g, obj = m.controllers, m.object
    a, b = m.agents
    shortest = rod_length(obj, g.f_d + max(g.rho_f0, g.rho_f_inf))
    if a.robot.radius + b.robot.radius >= shortest:
        out.append(Problem(f"agents.{a.name}.robot.radius",
                           f"the footprints (radii {a.robot.radius:g} + {b.robot.radius:g} m) overlap: holding F "
                           f"inside the force funnel (up to F_d + {max(g.rho_f0, g.rho_f_inf):g} N) the rod may be "
                           f"as short as {shortest:.3g} m; make the robots smaller or the funnel narrower"))
    (x0, y0, t0), (x1, y1, t1) = a.start, b.start
    a01 = math.atan2(y1 - y0, x1 - x0)
    psi = (wrap(a01 - t0 - mount_angle(a.start, b.start)), wrap(a01 + math.pi - t1 - mount_angle(b.start, a.start)))
    for agent, deflection in zip(m.agents, psi, strict=True):
        if abs(deflection) > agent.robot.joint_limit:
            out.append(Problem(f"agents.{agent.name}.start",
                               f"robot {agent.name}'s joint starts deflected {abs(deflection):.3g} rad, beyond its "
                               f"joint_limit {agent.robot.joint_limit:g} rad: turn its start heading towards the "
                               "object (or away from it, mounted at the back)"))
    slope = axial_slope(obj, g.f_d)
    for me, other in ((a, b), (b, a)):
        lead = min(ACCEL, other.robot.max_accel)     # how fast the partner speeds up when it leads
        if me.robot.max_accel < lead:
            out.append(Problem(f"agents.{me.name}.robot.max_accel",
                               f"robot {me.name}'s max_accel {me.robot.max_accel:g} m/s² is below the {lead:g} m/s² "
                               f"its partner {other.name} speeds up at when it leads: following, {me.name} falls "
                               "behind and the force leaves its funnel"))
        loop = slope * 4.0 * g.k_f / g.rho_f_inf * me.robot.lag
        if loop > 1.0:
            out.append(Problem("object.stiffness",
                               f"the follower's force loop is too fast for robot {me.name}'s wheels: spring slope "
                               f"{slope:.4g} N/m × PPC gain 4 k_f/rho_f_inf = {4.0 * g.k_f / g.rho_f_inf:.4g} m/(s·N) "
                               f"× lag {me.robot.lag:g} s = {loop:.3g} > 1 (a damping ratio below 1/2: the force "
                               "oscillates and the object falls); make the object softer, k_f smaller or "
                               "rho_f_inf wider"))
    for a in m.agents:
        lim = a.robot
        if lim.joint_limit >= math.pi / 2 or lim.joint_limit <= PLAN_MARGIN:
            out.append(Problem(f"agents.{a.name}.robot.joint_limit",
                               f"joint_limit = {lim.joint_limit:g} rad must lie between {PLAN_MARGIN:g} "
                               "(the leader's steering margin) and π/2"))
        fit = spin_limit(f_syn, lim.max_turn_rate, lim.max_turn_accel)
        if amp > fit + 1e-12:
            out.append(Problem("controllers.spin_amplitude",
                               f"spin_amplitude = {amp:g} rad does not fit robot {a.name}: at f_syn = {f_syn:g} Hz "
                               f"its max_turn_rate {lim.max_turn_rate:g} rad/s and max_turn_accel "
                               f"{lim.max_turn_accel:g} rad/s² allow at most A = min(r/ω, α/ω²) = {fit:.4g} rad"))
    return out


def _starts(m: Mission) -> list[Problem]:
    (x0, y0), (x1, y1) = m.workspace.bounds
    out = []
    for a in m.agents:
        x, y, _ = a.start
        r = a.robot.radius
        if not (x0 + r <= x <= x1 - r and y0 + r <= y <= y1 - r):
            out.append(Problem(f"agents.{a.name}.start", f"robot {a.name}'s footprint (radius {r:g} m) at "
                               f"({x:g}, {y:g}) is not inside the workspace bounds"))
    return out


#: m: the smallest arrival radius: the leader's path ends within half of it from the centre, and
#: its tracking stops a few cm off a path's end (with 0.02 m a leader stood 2.1 cm from the centre,
#: with a plan in hand, until it backed off; 0.05 m ran clean).
MIN_ARRIVE = 0.05


def _regions(m: Mission) -> list[Problem]:
    """Each served region is reachable from the start configuration by the agent that serves it."""
    obj, g = m.object, m.controllers
    rod = obj.length - g.f_d / obj.stiffness
    out = []
    served = {region: a for a in m.agents for region, _ in a.services}
    for region in m.regions:
        leader = served.get(region.name)
        if leader is None:
            continue
        if region.radius < g.arrive_radius:
            out.append(Problem(f"regions.{region.name}.radius",
                               f"region {region.name}'s radius {region.radius:g} m is smaller than "
                               f"controllers.arrive_radius {g.arrive_radius:g} m: the leader counts itself arrived "
                               f"up to {g.arrive_radius:g} m from the centre, outside the region, and its provide "
                               "would be invalid; make the region larger or controllers.arrive_radius smaller"))
            continue
        follower = next(a for a in m.agents if a is not leader)
        arena = Arena.of(m.workspace.bounds, follower.robot.radius, leader.robot.radius, TRACK_MARGIN)
        steer = leader.robot.joint_limit - PLAN_MARGIN
        start = (*follower.start[:2], math.atan2(leader.start[1] - follower.start[1],
                                                  leader.start[0] - follower.start[0]))
        if steer <= 0.0 or not reachable(start, region.center, rod, rod / math.tan(steer), arena):
            out.append(Problem(f"regions.{region.name}.center",
                               f"region {region.name} cannot be served: no manoeuvre brings {leader.name} there "
                               f"with both robots (footprints {leader.robot.radius:g} and {follower.robot.radius:g} m, "
                               f"object {obj.length:g} m) inside the workspace"))
    return out
