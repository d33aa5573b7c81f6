"""A trace turned into what the figures plot: numpy columns per field and the leadership legs.

Everything the report shows is derived here once, so the figures and the HTML page agree on
what a leg, an election and a sync error are.
"""
from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ltlcraft.errors import TraceError
from ltlcraft.sim.sync import detector_threshold as tone_threshold
from ltlcraft.trace import MODES, Trace, read_trace

NO_LEADER = -1
# The follower's detector averages blocks of this many simulation steps (sim-notes §4).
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
    `service`, spins; the partner detects the spin (`detected`, versus the true `spin_end`) and
    both race for the next leg (`criteria`, won by `winner`)."""

    index: int
    leader: str
    start: float
    end: float
    end_sample: int
    goal: str | None
    service: str | None
    arrival: float | None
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
    """A trace as columns: one entry per sample in `t`; NaN where an optional value is absent."""

    source: Path
    header: Mapping[str, Any]
    end: Mapping[str, Any]
    name: str
    agents: tuple[str, ...]
    bounds: tuple[tuple[float, float], tuple[float, float]]
    regions: tuple[RegionInfo, ...]
    modes: tuple[str, ...]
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
    events: tuple[Mapping[str, Any], ...]
    legs: tuple[Leg, ...]
    threshold: float | None

    @property
    def mission(self) -> Mapping[str, Any]:
        """The mission as recorded in the trace header."""
        return self.header["mission"]

    @property
    def plans(self) -> Mapping[str, Any]:
        """The plans recorded in the trace header (empty when absent)."""
        return self.header.get("plans") or {}

    def events_of(self, *kinds: str) -> list[Mapping[str, Any]]:
        """The events of the given kinds, in trace order."""
        return [e for e in self.events if e["event"] in kinds]


def load_run(path: str | os.PathLike[str]) -> RunData:
    """Read the trace at `path` and derive the report's data (TraceError on a missing field)."""
    p = Path(path)
    return run_data(read_trace(p), p)


def _need(obj: Any, key: str, where: str) -> Any:
    if not isinstance(obj, Mapping) or key not in obj:
        msg = f"{where}: missing field {key!r}"
        raise TraceError(msg)
    return obj[key]


def _mission_parts(header: Mapping[str, Any], src: Path) -> tuple[
        str, tuple[str, ...], tuple[tuple[float, float], tuple[float, float]], tuple[RegionInfo, ...]]:
    where = f"{src}: header"
    mission = _need(header, "mission", where)
    where += ".mission"
    agents = _need(mission, "agents", where)
    names = tuple(str(_need(a, "name", f"{where}.agents[{i}]")) for i, a in enumerate(agents))
    if not names:
        msg = f"{where}.agents: no agents"
        raise TraceError(msg)
    try:
        (x0, y0), (x1, y1) = _need(_need(mission, "workspace", where), "bounds", f"{where}.workspace")
        bounds = ((float(x0), float(y0)), (float(x1), float(y1)))
    except (TypeError, ValueError):
        msg = f"{where}.workspace.bounds: expected [[xmin, ymin], [xmax, ymax]]"
        raise TraceError(msg) from None
    offered: dict[str, list[tuple[str, tuple[str, ...]]]] = {}
    for name, agent in zip(names, agents):
        for region, services in agent.get("services") or ():
            if services:
                offered.setdefault(str(region), []).append((name, tuple(map(str, services))))
    regions = []
    for i, r in enumerate(_need(mission, "regions", where)):
        rw = f"{where}.regions[{i}]"
        rname = str(_need(r, "name", rw))
        cx, cy = _need(r, "center", rw)
        regions.append(RegionInfo(rname, (float(cx), float(cy)), float(_need(r, "radius", rw)),
                                  tuple(offered.get(rname, ()))))
    return str(mission.get("name", src.stem)), names, bounds, tuple(regions)


def _bad_sample(samples: Sequence[Mapping[str, Any]], check: Callable[[Mapping[str, Any]], Any],
                field: str, src: Path) -> TraceError:
    """The error naming the first sample for which `check` fails (a missing or non-numeric field)."""
    for i, s in enumerate(samples):
        try:
            check(s)
        except (KeyError, TypeError, ValueError):
            return TraceError(f"{src}: sample {i + 1} (t={s.get('t')}): missing or non-numeric field {field!r}")
    return TraceError(f"{src}: field {field!r} is not numeric in every sample")


def _column(samples: Sequence[Mapping[str, Any]], get: Callable[[Mapping[str, Any]], Any],
            field: str, src: Path) -> np.ndarray:
    """One float column; None becomes NaN; a missing key or a non-number is a TraceError."""
    try:
        return np.array([get(s) for s in samples], dtype=float)
    except (KeyError, TypeError, ValueError):
        raise _bad_sample(samples, lambda s: get(s) is None or float(get(s)), field, src) from None


def _codes(values: Sequence[Any], vocab: list[str]) -> np.ndarray:
    """Integer codes of string values, growing `vocab` with values seen for the first time."""
    index = {v: i for i, v in enumerate(vocab)}
    out = np.empty(len(values), dtype=np.int16)
    for k, v in enumerate(values):
        if v is None:
            out[k] = NO_LEADER
            continue
        code = index.get(v)
        if code is None:
            code = index[v] = len(vocab)
            vocab.append(v)
        out[k] = code
    return out


def _agent_field(samples: Sequence[Mapping[str, Any]], agent: str, key: str, src: Path) -> list[Any]:
    try:
        return [s["agents"][agent][key] for s in samples]
    except (KeyError, TypeError):
        raise _bad_sample(samples, lambda s: s["agents"][agent][key], f"agents.{agent}.{key}", src) from None


def detector_threshold(header: Mapping[str, Any]) -> float | None:
    """The detector's C_ML threshold N a_min²/8 (sim-notes §4), N = T_syn · f_s, from the header."""
    mission = header.get("mission") or {}
    t_syn = (mission.get("protocol") or {}).get("t_syn")
    a_min = (mission.get("controllers") or {}).get("detect_a_min")
    dt = header.get("dt")
    if not all(isinstance(v, (int, float)) and v > 0 for v in (t_syn, a_min, dt)):
        return None
    return tone_threshold(t_syn, dt, a_min)


def run_data(trace: Trace, src: Path) -> RunData:
    """Columns, legs and the detector threshold of `trace` (read from `src`)."""
    name, agents, bounds, regions = _mission_parts(trace.header, src)
    samples = trace.samples
    if not samples:
        msg = f"{src}: trace holds no samples"
        raise TraceError(msg)
    modes = list(MODES)
    cols = {key: {a: _column(samples, lambda s, a=a, key=key: s["agents"][a][key], f"agents.{a}.{key}", src)
                  for a in agents}
            for key in ("x", "y", "theta")}
    mode = {a: _codes(_agent_field(samples, a, "mode", src), modes) for a in agents}
    lateral = {a: _column(samples, lambda s, a=a: s["agents"][a].get("lateral"), f"agents.{a}.lateral", src)
               for a in agents}
    leaders = list(agents)
    leader = _codes([_need(s, "leader", f"{src}: sample {i + 1}") for i, s in enumerate(samples)], leaders)
    if len(leaders) > len(agents):
        msg = f"{src}: samples name leader {leaders[len(agents)]!r}, not an agent of the mission"
        raise TraceError(msg)
    run = {key: _column(samples, lambda s, key=key: s.get(key), key, src)
           for key in ("F", "T_f", "F_d", "rho_f", "rho_tau", "c_ml")}
    t = _column(samples, lambda s: s["t"], "t", src)
    for i, e in enumerate(trace.events):
        _need(e, "agent", f"{src}: event {i + 1} ({e.get('event')})")
    flagged = [a.get("name") for a in trace.header["mission"]["agents"] if a.get("leader")]
    first = agents[int(leader[0])] if leader[0] != NO_LEADER else (flagged or agents)[0]
    legs = extract_legs(trace.events, t, str(first))
    return RunData(
        source=src, header=trace.header, end=trace.end, name=name, agents=agents, bounds=bounds,
        regions=regions, modes=tuple(modes), t=t, x=cols["x"], y=cols["y"], theta=cols["theta"],
        mode=mode, lateral=lateral, leader=leader, **run, events=trace.events, legs=legs,
        threshold=detector_threshold(trace.header))


def _number(e: Mapping[str, Any], *keys: str) -> float | None:
    for k in keys:
        v = e.get(k)
        if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v):
            return float(v)
    return None


def _criterion(e: Mapping[str, Any]) -> Criterion | None:
    value = _number(e, "criterion", "C")
    if value is None:
        return None
    n = _number(e, "n_led", "N", "n")
    return Criterion(value, None if n is None else int(n), _number(e, "distance", "d"))


def extract_legs(events: Sequence[Mapping[str, Any]], t: np.ndarray, first_leader: str) -> tuple[Leg, ...]:
    """Cut the run into legs at `lead` events (an initial leg led by `first_leader` from the first
    sample when no `lead` event precedes the first arrival) and attach each leg's arrival, service,
    sync and election."""
    leads = [(float(e["t"]), str(e["agent"]), e.get("region")) for e in events if e["event"] == "lead"]
    first_arrival = next((float(e["t"]) for e in events if e["event"] == "arrive"), math.inf)
    t0, t_end = float(t[0]), float(t[-1])
    if not leads or leads[0][0] > first_arrival:
        leads.insert(0, (t0, first_leader, None))
    legs = []
    for k, (start, leader, heading) in enumerate(leads):
        stop = leads[k + 1][0] if k + 1 < len(leads) else math.inf
        window = [e for e in events if start <= e["t"] <= stop]
        arrive = next((e for e in window if e["event"] == "arrive" and e["agent"] == leader), None)
        arrival = None if arrive is None else float(arrive["t"])
        after = [e for e in window if arrival is not None and e["t"] >= arrival]
        provide = next((e for e in after if e["event"] == "provide" and e["agent"] == leader), None)
        spin_end = next((e for e in after if e["event"] == "spin_end"), None)
        detect = next((e for e in after if e["event"] == "sync_detected"), None)
        true_end = None if spin_end is None else float(spin_end["t"])
        recorded = None if detect is None else _number(detect, "true_end", "true", "true_spin_end", "spin_end")
        true_end = recorded if recorded is not None else true_end
        criteria: dict[str, Criterion] = {}
        for e in after:
            c = _criterion(e)
            if c is not None:
                criteria[str(e["agent"])] = c
        claim = next((e for e in after if e["event"] == "claim"), None)
        winner = (str(claim["agent"]) if claim is not None
                  else leads[k + 1][1] if k + 1 < len(leads) else None)
        end = arrival if arrival is not None else min(stop, t_end)
        goal = heading if arrive is None or arrive.get("region") is None else arrive["region"]
        legs.append(Leg(
            index=k + 1, leader=leader, start=start, end=end,
            end_sample=max(0, int(np.searchsorted(t, end, side="right")) - 1),
            goal=None if goal is None else str(goal),
            service=None if provide is None else provide.get("service"),
            arrival=arrival, spin_end=true_end,
            detected=None if detect is None else _number(detect, "estimate", "t_sync", "t"),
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
    if not plan:
        return None
    done = sum(1 for e in run.events if e["event"] == "provide" and e["agent"] == leg.leader and e["t"] <= leg.start)
    prefix, suffix = list(plan.get("prefix") or ()), list(plan.get("suffix") or ())
    if done < len(prefix):
        return prefix[done].get("region")
    if suffix:
        return suffix[(done - len(prefix)) % len(suffix)].get("region")
    return None


def decimate(n: int, limit: int) -> np.ndarray:
    """At most `limit` evenly spaced indices of range(n), always keeping the last one."""
    if n <= limit:
        return np.arange(n)
    return np.unique(np.linspace(0, n - 1, limit).round().astype(int))
