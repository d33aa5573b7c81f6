"""A physically valid trace made without the simulator: two unicycles carrying the rod within the
robot limits, written through the real `TraceWriter`/`SampleEncoder`, for the verifier's tests.

The pair shuttles along a line, four legs (A, G, A, G), each leg: `lead` (the leader drives; the
first leg weaves), `align` (still), `spin` (θ = A_s(1 − cos ωτ), whole cycles), then the partner
detects the sync, both wait, and the partner claims. One robot drives; the other is towed as a
trailer whose heading stays on the rod (its speed u_D (h_D·e), its turn rate u_D (h_D·n)/L), so
the rod length is constant and both joints stay small. Each region is placed where its provider
ends its leg, so the word is certified. Today's simulator breaks the limits (issue 12); this does
not, and so it is the verifier's reference for "passes".
"""
from __future__ import annotations

import math
from pathlib import Path

from ltlcraft.mission.model import Agent, Mission, ObjectParams, Region, Workspace
from ltlcraft.mission.product import synthesize
from ltlcraft.mission.validate import check
from ltlcraft.sim.physics import axial_force, joint_torque, mount_angle, wrap
from ltlcraft.trace import AGENT_FIELDS, SampleEncoder, TraceHeader, TraceWriter

H = 0.002            # integration step (s)
RATE = 100.0         # sample rate (Hz)
EVERY = round(1.0 / (RATE * H))
L_ROD = 0.97         # rod length held (m): 3 cm compression
ACCEL, VMAX = 0.5, 0.25
SPIN_A, SPIN_F, SPIN_T = 0.25, 1.0, 3.0
F_D, RHO_F, RHO_TAU = 5.0, 3.0, 0.2
START = ((2.5, 1.5, 0.0), (2.5 - L_ROD, 1.5, 0.0))      # A in front facing away from G; G facing A
TOW_GAIN, ALIGN_GAIN, ALIGN_RAMP = 2.0, 2.0, 0.3   # 1/s, 1/s, s
LEGS = (("A", 1.2, 0.35), ("G", -1.0, 0.0), ("A", 1.0, 0.0), ("G", -1.0, 0.0))  # driver, distance, weave


def _speed(tau: float, distance: float) -> tuple[float, float]:
    """(u, duration) of a trapezoid profile covering |distance| (signed like it)."""
    ramp = VMAX / ACCEL
    duration = 2 * ramp + (abs(distance) - VMAX * ramp) / VMAX
    u = VMAX * min(1.0, tau / ramp, max(0.0, duration - tau) / ramp)
    return math.copysign(u, distance), duration


class _Pair:
    """Both poses; one driver at a time, the other towed: it rolls as the rigid rod makes it and
    turns with the rod plus a feedback that brings its heading onto the rod (as the follower's
    torque funnel does)."""

    def __init__(self) -> None:
        self.pose = [list(START[0]), list(START[1])]
        self.vel = [(0.0, 0.0), (0.0, 0.0)]
        self.beta = (mount_angle(START[0], START[1]), mount_angle(START[1], START[0]))

    def psi(self, i: int) -> float:
        """Robot i's joint deflection ψ_i = wrap(atan2(p_j − p_i) − θ_i − β_i)."""
        (x, y, th), (px, py, _) = self.pose[i], self.pose[1 - i]
        return wrap(math.atan2(py - y, px - x) - th - self.beta[i])

    def step(self, driver: int, u: float, r: float) -> None:
        towed = 1 - driver
        (xd, yd, thd), (xp, yp, thp) = self.pose[driver], self.pose[towed]
        length = math.hypot(xd - xp, yd - yp)
        ex, ey = (xd - xp) / length, (yd - yp) / length
        hd, hp = (math.cos(thd), math.sin(thd)), (math.cos(thp), math.sin(thp))
        up = u * (hd[0] * ex + hd[1] * ey) / (hp[0] * ex + hp[1] * ey)     # the rod neither stretches
        rate = (u * (hd[1] * ex - hd[0] * ey) - up * (hp[1] * ex - hp[0] * ey)) / length   # nor bends
        self.vel[driver] = (u, r)
        self.vel[towed] = (up, rate + TOW_GAIN * self.psi(towed))
        for i in (0, 1):
            x, y, th = self.pose[i]
            ui, ri = self.vel[i]
            if abs(ri) < 1e-9:
                self.pose[i] = [x + ui * H * math.cos(th), y + ui * H * math.sin(th), th + ri * H]
            else:
                th2 = th + ri * H
                self.pose[i] = [x + ui / ri * (math.sin(th2) - math.sin(th)), y - ui / ri * (math.cos(th2) - math.cos(th)), th2]


def _mission(regions: list[Region], bounds: tuple[tuple[float, float], tuple[float, float]]) -> Mission:
    a = Agent("A", START[0], True, (("R1", ("a1",)), ("R3", ("a1",))), "GF a1")
    g = Agent("G", START[1], False, (("R2", ("g2",)), ("R4", ("g2",))), "GF g2")
    mission = Mission("shuttle", Workspace(bounds), tuple(regions), ObjectParams(), (a, g))
    check(mission)
    return mission


def physical_trace(path: Path) -> Path:
    """Write the valid shuttle trace to `path` (.jsonl or .jsonl.gz) and return it."""
    pair = _Pair()
    names = ("A", "G")
    samples: list[tuple[float, tuple[float, ...], int, str, str]] = []
    events: list[tuple[float, str, str, dict]] = []
    modes = ["lead", "follow"]
    leader, k = 0, 0
    regions: list[Region] = []

    def record(t: float) -> None:
        psi = [pair.psi(0), pair.psi(1)]
        length = math.dist(pair.pose[0][:2], pair.pose[1][:2])
        force = axial_force(ObjectParams(), length)
        torques = [joint_torque(ObjectParams(), p) for p in psi]
        lateral = sum(torques) / length
        per = []
        for i in (0, 1):
            x, y, th = pair.pose[i]
            per += [x, y, wrap(th), *pair.vel[i], *pair.vel[i], force, torques[i], lateral]  # commanded = actual
        f = 1 - leader
        run = [length, force, torques[f], psi[f], -psi[leader], RHO_F, RHO_TAU, 0.0]
        samples.append((t, (t, *per, *run), leader, modes[0], modes[1]))

    def advance(seconds: float, driver: int, command) -> None:  # command(τ) -> (u, r)
        nonlocal k
        for j in range(round(seconds / H)):
            t = k * H
            u, r = command(j * H)
            pair.vel[driver] = (u, r)
            if k % EVERY == 0:
                record(t)
            pair.step(driver, u, r)
            k += 1

    omega = 2 * math.pi * SPIN_F
    for n, (who, distance, weave) in enumerate(LEGS):
        i = names.index(who)
        other = 1 - i
        _, duration = _speed(0.0, distance)
        events.append((k * H, "lead", who, {"region": f"R{n + 1}"}))
        modes[i], modes[other] = "lead", "follow"
        leader = i

        def drive(tau: float, distance=distance, weave=weave, duration=duration) -> tuple[float, float]:
            u, _ = _speed(tau, distance)
            return u, weave * math.sin(2 * math.pi * tau / duration) * abs(u) / VMAX

        advance(duration, i, drive)
        x, y, _ = pair.pose[i]
        regions.append(Region(f"R{n + 1}", (round(x, 6), round(y, 6)), 0.15))
        t = k * H
        events += [(t, "arrive", who, {"region": f"R{n + 1}"}),
                   (t, "provide", who, {"region": f"R{n + 1}", "service": "a1" if who == "A" else "g2"})]
        modes[i] = "align"   # turn in place until the own joint is straight (r = g ψ, ramped in)
        advance(2.0, i, lambda tau, i=i: (0.0, ALIGN_GAIN * pair.psi(i) * min(1.0, tau / ALIGN_RAMP)))
        modes[i] = "spin"
        events.append((k * H, "spin_start", who, {}))
        advance(SPIN_T, i, lambda tau: (0.0, SPIN_A * omega * math.sin(omega * tau)))
        events.append((k * H, "spin_end", who, {}))
        modes[i] = "wait"
        advance(0.2, i, lambda tau: (0.0, 0.0))
        events.append((k * H, "sync_detected", names[other], {}))
        modes[other] = "wait"
        advance(1.3, i, lambda tau: (0.0, 0.0))
        events += [(k * H, "claim", names[other], {}), (k * H, "yield", who, {})]
    record(k * H)

    width = len(AGENT_FIELDS)   # each agent's numbers follow t: x, y, ... in the field table's order
    xs = [s[1][j] for s in samples for j in (1, 1 + width)]
    ys = [s[1][j] for s in samples for j in (2, 2 + width)]
    bounds = ((math.floor(min(xs)) - 1.0, math.floor(min(ys)) - 1.0), (math.ceil(max(xs)) + 1.0, math.ceil(max(ys)) + 1.0))
    mission = _mission(regions, bounds)
    header = TraceHeader(mission, synthesize(mission), 0, H, RATE, "synthetic")
    with TraceWriter(path, header) as w:
        out = SampleEncoder(w, names, F_D)
        queue = sorted(events, key=lambda e: e[0])
        for t, values, lead, m0, m1 in samples:
            while queue and queue[0][0] <= t + 1e-12:
                et, kind, agent, data = queue.pop(0)
                out.event(et, kind, agent, data)
            out.sample(values, lead, m0, m1, 0)
        for et, kind, agent, data in queue:
            out.event(et, kind, agent, data)
        out.flush()
        w.close("cycles_done")
    return path

