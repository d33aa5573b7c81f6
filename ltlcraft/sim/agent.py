"""One robot's decision logic: LEAD → ALIGN → SPIN → WAIT → {LEAD, FOLLOW}, FOLLOW → WAIT.

An `Agent` sees only its `Observation` (time, own pose, own sensor readings) and the constants
agreed before start (protocol, gains, its own plan, the region map, its own mount angle). It
returns a `Command` (body speed u, turn rate r) and the events it declares. It holds no reference
to the world, the plant or the other robot: that is the paper's "no explicit communication",
made a rule of construction (DESIGN.md, information boundary).
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, NamedTuple

from ltlcraft.mission.model import Gains, Protocol
from ltlcraft.mission.plan import Plan, Waypoint
from ltlcraft.sim.follower import PPC
from ltlcraft.sim.leader import Steering
from ltlcraft.sim.racing import ClaimDetector, claim_time, criterion
from ltlcraft.sim.sync import ToneDetector, spin_heading

LEAD, ALIGN, SPIN, WAIT, FOLLOW = "lead", "align", "spin", "wait", "follow"


class Observation(NamedTuple):
    """All a robot knows of the world at time t: its own pose and its own sensor's readings."""

    t: float
    x: float
    y: float
    theta: float
    F: float        # axial force (N), positive in compression
    T: float        # own joint torque (N·m)
    lateral: float  # lateral force at own contact (N)


Event = tuple[str, dict[str, Any]]
_new = tuple.__new__   # builds a Command without the NamedTuple constructor's Python-level call


class Command(NamedTuple):
    """Body speed u (m/s), turn rate r (rad/s), and the events declared at this step."""

    u: float
    r: float
    events: tuple[Event, ...] = ()


class Agent:
    """The controller of one robot; `step(obs)` once per sensor sample (dt).

    Following, a robot drives its effective frame θ + β (β its own mount angle, 0 when the rod
    leaves its front, π when it leaves its back), so the front robot reverses its body frame when
    it becomes the follower after a swap (sim-notes §8.2); leading, it steers its body frame.
    """

    def __init__(self, name: str, plan: Plan, centers: Mapping[str, tuple[float, float]], beta: float,
                 leader: bool, protocol: Protocol, gains: Gains, dt: float) -> None:
        if not plan.suffix:
            msg = f"agent {name}: plan has an empty suffix"
            raise ValueError(msg)
        self.name = name
        self._prefix, self._suffix = plan.prefix, plan.suffix
        self._centers = dict(centers)
        self._dir = math.cos(beta)               # body speed = cos β · speed towards the partner
        self._proto, self._g, self._dt = protocol, gains, dt
        self._steer = Steering.from_gains(gains)
        self.ppc = PPC(gains, dt)
        self.tone = ToneDetector(protocol.f_syn, protocol.t_syn, dt, gains.detect_a_min,
                                 gains.detect_ratio, gains.detect_confirm)
        self._claim = ClaimDetector(dt, (gains.claim_force, gains.claim_torque, gains.claim_lateral),
                                    gains.claim_hold)
        self._a = 1.0 - math.exp(-dt / gains.filter_tau)
        self.index = 0                           # waypoints provided so far
        self.n_led = 1 if leader else 0          # consecutive leaderships; the initial lead counts
        self.led_last = leader
        self.mode = LEAD if leader else FOLLOW
        self._act = self._first
        self._goal = (math.nan, math.nan)         # centre of the region being led to
        self._tq = 0.0                           # low-passed own torque (ALIGN)
        self._hold_until = math.inf
        self._spin_t0 = 0.0
        self._spin_th0 = 0.0
        self._t_claim = math.inf
        self._race: dict[str, Any] = {}           # C_i, N_i, distance, claim time of the last sync

    # -- plan ---------------------------------------------------------------------------------
    def waypoint(self, i: int | None = None) -> Waypoint:
        """The i-th waypoint of the plan's infinite word (default: the next one to serve)."""
        i = self.index if i is None else i
        n = len(self._prefix)
        return self._prefix[i] if i < n else self._suffix[(i - n) % len(self._suffix)]

    def cycles_done(self) -> int:
        """Complete suffix cycles provided so far."""
        return max(0, self.index - len(self._prefix)) // len(self._suffix)

    # -- the step -----------------------------------------------------------------------------
    def step(self, obs: Observation) -> Command:
        """Map one observation to a command; mode switches take effect from the next step."""
        return self._act(obs)

    def _enter(self, mode: str) -> None:
        self.mode = mode
        self._act = {LEAD: self._lead, ALIGN: self._align, SPIN: self._spin, WAIT: self._wait,
                     FOLLOW: self._follow}[mode]

    def _first(self, obs: Observation) -> Command:
        """The first step: the initial leader announces its leg; the follower opens its funnels cold."""
        if self.mode == LEAD:
            self._enter(LEAD)
            return self._lead(obs, (self._lead_event(),))
        g = self._g
        self.ppc.start(obs.F, obs.T, g.rho_f0, g.rho_tau0)
        self._enter(FOLLOW)
        return self._follow(obs)

    def _ppc(self, obs: Observation, events: tuple[Event, ...] = ()) -> Command:
        u, r = self.ppc.command(obs.F, obs.T)
        return _new(Command, (self._dir * u, r, events))

    def _follow(self, obs: Observation) -> Command:
        t_hat = self.tone.push(obs.t, obs.lateral)
        if t_hat is None:
            return self._ppc(obs)
        return self._ppc(obs, (("sync_detected", {"estimate": t_hat, **self._enter_wait(obs, t_hat)}),))

    def _lead(self, obs: Observation, events: tuple[Event, ...] = ()) -> Command:
        gx, gy = self._goal
        cmd = self._steer.command(obs.x, obs.y, obs.theta, gx, gy)
        if cmd is not None:
            return _new(Command, (cmd[0], cmd[1], events))
        wp = self.waypoint()
        self.index += 1
        self._enter(ALIGN)
        self._tq = obs.T
        self._hold_until = math.inf
        done: list[Event] = [("arrive", {"region": wp.region})]
        if wp.service is not None:
            done.append(("provide", {"region": wp.region, "service": wp.service}))
        return Command(0.0, 0.0, events + tuple(done))

    def _align(self, obs: Observation) -> Command:
        """Turn in place until the own joint is relaxed, then hold still (keeps this out of the wait)."""
        g = self._g
        tq = self._tq = self._tq + self._a * (obs.T - self._tq)
        if self._hold_until == math.inf:
            if abs(tq) >= g.align_torque:
                return Command(0.0, g.align_gain * tq)
            self._hold_until = obs.t + g.align_hold
        if obs.t < self._hold_until - 1e-9:
            return Command(0.0, 0.0)
        self._enter(SPIN)
        self._spin_t0, self._spin_th0 = obs.t, obs.theta
        return self._spin(obs, (("spin_start", {}),))

    def _spin(self, obs: Observation, events: tuple[Event, ...] = ()) -> Command:
        """θ follows θ0 + A sin(2πF_syn τ) exactly at the samples (dead-beat turn rate)."""
        p, dt = self._proto, self._dt
        tau = obs.t - self._spin_t0
        if tau < p.t_syn - 1e-9:
            target = spin_heading(self._spin_th0, self._g.spin_amplitude, p.f_syn, tau + dt)
            return Command(0.0, (target - obs.theta) / dt, events)
        sync = self._enter_wait(obs, obs.t)
        self.ppc.warm_start(obs.F, obs.T)
        return self._ppc(obs, events + (("spin_end", sync),))

    def _enter_wait(self, obs: Observation, t_sync: float) -> dict[str, Any]:
        """Compute C_i from own data at the own sync instant and schedule the claim."""
        p, g = self._proto, self._g
        gx, gy = self._centers[self.waypoint().region]
        d = math.hypot(gx - obs.x, gy - obs.y)
        c = criterion(p.w1, p.w2, d, self.n_led)
        self._t_claim = claim_time(t_sync, c, g.claim_c0, g.claim_slot, self.led_last)
        self._claim.reset(t_sync + g.claim_arm)
        self._enter(WAIT)
        self._race = {"criterion": c, "n_led": self.n_led, "distance": d, "claim_at": self._t_claim}
        return self._race

    def _wait(self, obs: Observation) -> Command:
        if self._claim.push(obs.t, obs.F, obs.T, obs.lateral):
            self.n_led = 0
            self.led_last = False
            self._enter(FOLLOW)
            self.tone.reset()
            return self._ppc(obs, (("yield", {}),))
        if obs.t < self._t_claim - 1e-9:
            return self._ppc(obs)
        claim = ("claim", self._race)
        self.n_led += 1
        self.led_last = True
        self._enter(LEAD)
        return self._lead(obs, (claim, self._lead_event()))

    def _lead_event(self) -> Event:
        """Announce a leg towards the next waypoint (and aim the steering at it)."""
        region = self.waypoint().region
        self._goal = self._centers[region]
        return ("lead", {"region": region})
