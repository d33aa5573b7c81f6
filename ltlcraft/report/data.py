"""A trace turned into what the figures plot: numpy columns per field and the leadership legs.

Everything the report shows is derived here once, from the typed `Trace` of `read_trace` (the
reader the verifier and sweeps use too), so the figures and the HTML page agree on what a leg,
an election and a sync error are.
"""
from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ltlcraft.errors import TraceError
from ltlcraft.mission.model import Mission
from ltlcraft.mission.plan import Plan
from ltlcraft.sim.sync import detector_threshold as tone_threshold
from ltlcraft.trace import (
    MODES,
    Arrive,
    Event,
    Lead,
    Provide,
    Race,
    SpinEnd,
    SpinStart,
    SyncDetected,
    Trace,
    TraceEnd,
    TraceHeader,
    read_trace,
)
from ltlcraft.vocab import EventKind, Mode

NO_LEADER = -1


@dataclass(frozen=True, slots=True)
class RegionInfo:
    """A region of the mission and, per agent, the services it can provide there."""

    name: str
    center: tuple[float, float]
    radius: float
    services: tuple[tuple[str, tuple[str, ...]], ...]


@dataclass(frozen=True, slots=True)
class Criterion:
    """One agent's racing criterion at an election: C_i = W1 distance + W2 N_i (s)."""

    value: float
    n: int | None
    distance: float | None


@dataclass(frozen=True, slots=True)
class Leg:
    """One leadership leg: `leader` drives from `start` to its `goal` region, arrives, provides
    `service`, spins from `spin_start`; the partner detects the spin (`detected`, versus the true
    `spin_end`) and both race for the next leg (`criteria`, won by `winner`)."""

    index: int
    leader: str
    start: float
    end: float
    end_sample: int
    goal: str | None
    service: str | None
    arrival: float | None
    spin_start: float | None
    spin_end: float | None
    detected: float | None
    criteria: Mapping[str, Criterion]
    winner: str | None

    @property
    def sync_error(self) -> float | None:
        """Detected minus true spin end (s), when both are known."""
        if self.detected is None or self.spin_end is None:
            return None
        return self.detected - self.spin_end


@dataclass(frozen=True, slots=True, eq=False)
class RunData:
    """A trace as the figures use it: one entry per sample in `t`, per-agent columns by name."""

    trace: Trace
    name: str
    agents: tuple[str, ...]
    bounds: tuple[tuple[float, float], tuple[float, float]]
    regions: tuple[RegionInfo, ...]
    modes: tuple[Mode, ...]
    t: np.ndarray
    x: Mapping[str, np.ndarray]
    y: Mapping[str, np.ndarray]
    theta: Mapping[str, np.ndarray]
    mode: Mapping[str, np.ndarray]
    lateral: Mapping[str, np.ndarray]
    leader: np.ndarray
    F: np.ndarray
    T_f: np.ndarray
    F_d: np.ndarray
    rho_f: np.ndarray
    rho_tau: np.ndarray
    c_ml: np.ndarray
    legs: tuple[Leg, ...]
    threshold: float

    @property
    def source(self) -> Path:
        """The trace file."""
        return self.trace.path

    @property
    def header(self) -> TraceHeader:
        """The trace's header."""
        return self.trace.header

    @property
    def end(self) -> TraceEnd:
        """The trace's end record."""
        return self.trace.end

    @property
    def events(self) -> tuple[Event, ...]:
        """The trace's events, in order."""
        return self.trace.events

    @property
    def mission(self) -> Mission:
        """The mission recorded in the trace header."""
        return self.trace.header.mission

    @property
    def plans(self) -> Mapping[str, Plan]:
        """The plans recorded in the trace header (empty when absent)."""
        return self.trace.header.plans

    def events_of(self, *kinds: EventKind) -> list[Event]:
        """The events of the given kinds, in trace order."""
        return self.trace.events_of(*kinds)


def load_run(path: str | os.PathLike[str]) -> RunData:
    """Read the trace at `path` and derive the report's data."""
    return run_data(read_trace(path))


def _regions(mission: Mission) -> tuple[RegionInfo, ...]:
    """Each region with the services every agent offers there."""
    offered: dict[str, list[tuple[str, tuple[str, ...]]]] = {}
    for agent in mission.agents:
        for region, services in agent.services:
            if services:
                offered.setdefault(region, []).append((agent.name, services))
    return tuple(RegionInfo(r.name, r.center, r.radius, tuple(offered.get(r.name, ()))) for r in mission.regions)


def detector_threshold(header: TraceHeader) -> float:
    """The detector's C_ML threshold N a_min²/8 (sim-notes §4), N = T_syn · f_s, from the header."""
    m = header.mission
    return tone_threshold(m.protocol.t_syn, header.dt, m.controllers.detect_a_min)


def run_data(trace: Trace) -> RunData:
    """Columns, legs and the detector threshold of `trace`."""
    c, mission = trace.columns, trace.header.mission
    if (c.leader == NO_LEADER).any():
        i = int(np.flatnonzero(c.leader == NO_LEADER)[0])
        msg = f"{trace.path}: sample {i + 1} (t={c.t[i]:g}) names a leader that is not an agent of the mission"
        raise TraceError(msg)
    agents = c.agents
    per = {key: {a: c.of(key, a) for a in agents} for key in ("x", "y", "theta", "lateral")}
    legs = extract_legs(trace.events, c.t, agents[int(c.leader[0])])
    return RunData(
        trace=trace, name=mission.name, agents=agents, bounds=mission.workspace.bounds,
        regions=_regions(mission), modes=MODES, t=c.t, x=per["x"], y=per["y"], theta=per["theta"],
        mode={a: c.mode[:, i] for i, a in enumerate(agents)}, lateral=per["lateral"], leader=c.leader,
        F=c.value("F"), T_f=c.value("T_f"), F_d=c.value("F_d"), rho_f=c.value("rho_f"),
        rho_tau=c.value("rho_tau"), c_ml=c.value("c_ml"), legs=legs, threshold=detector_threshold(trace.header))


def _criterion(e: Event) -> Criterion | None:
    if not isinstance(e, Race) or e.criterion is None:
        return None
    return Criterion(e.criterion, e.n_led, e.distance)


def extract_legs(events: Sequence[Event], t: np.ndarray, first_leader: str) -> tuple[Leg, ...]:
    """Cut the run into legs at `lead` events (an initial leg led by `first_leader` from the first
    sample when no `lead` event precedes the first arrival) and attach each leg's arrival, service,
    sync and election."""
    leads = [(e.t, e.agent, e.region) for e in events if isinstance(e, Lead)]
    first_arrival = next((e.t for e in events if isinstance(e, Arrive)), math.inf)
    t0, t_end = float(t[0]), float(t[-1])
    if not leads or leads[0][0] > first_arrival:
        leads.insert(0, (t0, first_leader, None))
    legs = []
    for k, (start, leader, heading) in enumerate(leads):
        stop = leads[k + 1][0] if k + 1 < len(leads) else math.inf
        window = [e for e in events if start <= e.t <= stop]
        arrive = next((e for e in window if isinstance(e, Arrive) and e.agent == leader), None)
        arrival = None if arrive is None else arrive.t
        after = [e for e in window if arrival is not None and e.t >= arrival]
        provide = next((e for e in after if isinstance(e, Provide) and e.agent == leader), None)
        spin_start = next((e for e in after if isinstance(e, SpinStart)), None)
        spin_end = next((e for e in after if isinstance(e, SpinEnd)), None)
        detect = next((e for e in after if isinstance(e, SyncDetected)), None)
        true_end = None if spin_end is None else spin_end.t
        if detect is not None and detect.true_end is not None:
            true_end = detect.true_end
        criteria: dict[str, Criterion] = {}
        for e in after:
            c = _criterion(e)
            if c is not None:
                criteria[e.agent] = c
        claim = next((e for e in after if e.kind is EventKind.CLAIM), None)
        winner = (claim.agent if claim is not None
                  else leads[k + 1][1] if k + 1 < len(leads) else None)
        end = arrival if arrival is not None else min(stop, t_end)
        goal = heading if arrive is None or arrive.region is None else arrive.region
        legs.append(Leg(
            index=k + 1, leader=leader, start=start, end=end,
            end_sample=max(0, int(np.searchsorted(t, end, side="right")) - 1),
            goal=goal, service=None if provide is None else provide.service,
            arrival=arrival, spin_start=None if spin_start is None else spin_start.t, spin_end=true_end,
            detected=None if detect is None else detect.estimate,
            criteria=criteria, winner=winner))
    return tuple(legs)


def leg_at(run: RunData, time: float) -> Leg:
    """The leg in progress at `time` (the last one that started by then)."""
    current = run.legs[0]
    for leg in run.legs:
        if leg.start <= time:
            current = leg
    return current


def goal_of(run: RunData, leg: Leg) -> str | None:
    """The region the leader of `leg` heads to: where it arrived or was heading, else the next
    waypoint of its plan."""
    if leg.goal is not None:
        return leg.goal
    plan = run.plans.get(leg.leader)
    if plan is None:
        return None
    done = sum(1 for e in run.events if isinstance(e, Provide) and e.agent == leg.leader and e.t <= leg.start)
    if done < len(plan.prefix):
        return plan.prefix[done].region
    return plan.suffix[(done - len(plan.prefix)) % len(plan.suffix)].region


def funnel_violations(run: RunData) -> tuple[np.ndarray, np.ndarray]:
    """Sample indices where some agent follows and the true F leaves (F_d, F_d + ρ_f), and where
    it follows and |T_f| reaches ρ_τ: the verifier's `contact.funnel_*` rule, so the run's line,
    the report and `ltlcraft verify` count the same samples (a test holds them together)."""
    following = (run.trace.columns.mode == MODES.index(Mode.FOLLOW)).any(axis=1)
    with np.errstate(invalid="ignore"):
        f_bad = ~((run.F - run.F_d > 0) & (run.F - run.F_d < run.rho_f))
        t_bad = ~(np.abs(run.T_f) < run.rho_tau)
    return np.flatnonzero(f_bad & following), np.flatnonzero(t_bad & following)


def violation_count(run: RunData) -> int:
    """Samples outside a funnel (force and torque counted apart, as the verifier's two checks)."""
    f_bad, t_bad = funnel_violations(run)
    return len(f_bad) + len(t_bad)


def decimate(n: int, limit: int) -> np.ndarray:
    """At most `limit` evenly spaced indices of range(n), always keeping the last one."""
    if n <= limit:
        return np.arange(n)
    return np.unique(np.linspace(0, n - 1, limit).round().astype(int))
