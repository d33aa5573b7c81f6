"""The trace's typed model: the header, one frozen payload class per event kind, the end record,
and the one field table of a sample from which both the reader and the encoders are built.

Line 1 is the header `{"format": "ltlcraft-trace", "version": 1, "mission": ..., "plans": ...,
"seed": s, "dt": ..., "sample_rate": ..., "backend": ..., ["faults": ...]}`; then samples and
events in time order; the last line is `{"end": true, "reason": ..., "samples": n, "events": m}`.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, ClassVar

from ltlcraft.errors import SpecError, TraceError
from ltlcraft.mission.codec import mission_from_json, mission_to_json
from ltlcraft.mission.model import Mission
from ltlcraft.mission.plan import Plan, plan_from_json, plan_to_json
from ltlcraft.vocab import EndReason, EventKind

FORMAT = "ltlcraft-trace"
VERSION = 1
#: The backend name of the built-in co-simulation, whose traces record every quantity exactly.
SIMULATED = "cosim"

# ------------------------------------------------------------------------------------------------
# Samples: the one field table
# ------------------------------------------------------------------------------------------------

#: A sample is `{"t", "agents": {ID: {AGENT_LAYOUT}, ID: {...}}, "leader", RUN_LAYOUT}`, keys in
#: this order. "num": a float of this sample; "text": a name or a value fixed while the encoder's
#: template is (the mode, the constant F_d, the violation count), written as its JSON text.
AGENT_LAYOUT: tuple[tuple[str, str], ...] = (
    ("x", "num"), ("y", "num"), ("theta", "num"), ("u", "num"), ("r", "num"), ("u_cmd", "num"), ("r_cmd", "num"),
    ("mode", "text"), ("F", "num"), ("T", "num"), ("lateral", "num"))
RUN_LAYOUT: tuple[tuple[str, str], ...] = (
    ("L", "num"), ("F", "num"), ("T_f", "num"), ("phi_f", "num"), ("phi_l", "num"), ("F_d", "text"),
    ("rho_f", "num"), ("rho_tau", "num"), ("c_ml", "num"), ("violations", "text"))
#: `u`, `r` are the actual velocities the wheels produced, `u_cmd`, `r_cmd` what the agent commanded.
#: The numeric fields the reader keeps as columns: each agent's sensed values and pose, the true
#: run-level values (`violations`, a running count of PPC steps with |ξ| ≥ 1, is not a column).
AGENT_FIELDS = tuple(name for name, _ in AGENT_LAYOUT if name != "mode")
RUN_FIELDS = tuple(name for name, _ in RUN_LAYOUT if name != "violations")


def recordable(agents: set[str]) -> frozenset[str]:
    """Every name a header's `unrecorded` may list for a mission with these agents."""
    per_agent = {f"{a}.{f}" for a in agents for f in AGENT_FIELDS}
    return frozenset({*RUN_FIELDS, *per_agent, "leader", "mode", "events", "start"})


# ------------------------------------------------------------------------------------------------
# Header
# ------------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class TraceHeader:
    """What a trace was recorded for: the mission, each agent's plan (certified afresh when read),
    the noise seed, the simulation step and sample rate, the backend, and the injected faults
    (each as `ltlcraft.sim.faults.describe` writes it).

    A trace built from a robot log (`ltlcraft.ros.log`) also says what its source does not record
    (`unrecorded`: column names, "AGENT.FIELD", "leader", "mode", "events", "start" (the mission's
    start at t = 0 and the start poses); the checks needing
    them are not checked) and how far (m) a recorded position may be off (`position_tolerance`);
    a simulated trace records everything exactly, and writes neither."""

    mission: Mission
    plans: Mapping[str, Plan]
    seed: int
    dt: float
    sample_rate: float
    backend: str = ""
    faults: tuple[Mapping[str, Any], ...] = ()
    unrecorded: frozenset[str] = frozenset()
    position_tolerance: float = 0.0

    def to_json(self) -> dict[str, Any]:
        """The header record without `format`/`version` (the writer puts those first)."""
        head: dict[str, Any] = {
            "mission": mission_to_json(self.mission),
            "plans": {name: plan_to_json(p) for name, p in self.plans.items()},
            "seed": self.seed, "dt": self.dt, "sample_rate": self.sample_rate, "backend": self.backend}
        if self.faults:
            head["faults"] = [dict(f) for f in self.faults]
        if self.unrecorded:
            head["unrecorded"] = sorted(self.unrecorded)
        if self.position_tolerance:
            head["position_tolerance"] = self.position_tolerance
        return head

    @classmethod
    def from_json(cls, rec: Mapping[str, Any]) -> TraceHeader:
        """The header of a header record; TraceError names the field that is wrong."""
        if "mission" not in rec:
            raise TraceError("header has no 'mission'")
        try:
            mission = mission_from_json(rec["mission"], "header mission")
        except SpecError as err:
            raise TraceError(str(err)) from None
        plans = rec.get("plans", {})
        if not isinstance(plans, dict):
            raise TraceError("header 'plans' is not an object")
        names = {a.name for a in mission.agents}
        out: dict[str, Plan] = {}
        for name, data in plans.items():
            if name not in names:
                raise TraceError(f"header plans.{name}: no such agent in the mission")
            try:
                out[name] = plan_from_json(data, name, mission=mission)
            except SpecError as err:
                raise TraceError(f"header plans.{name}: {err}") from None
        seed, dt, rate = rec.get("seed"), rec.get("dt"), rec.get("sample_rate")
        if type(seed) is not int:
            raise TraceError(f"header seed: expected an integer, got {seed!r}")
        for key, value in (("dt", dt), ("sample_rate", rate)):
            if not isinstance(value, (int, float)) or isinstance(value, bool) or not value > 0:
                raise TraceError(f"header {key}: expected a positive number, got {value!r}")
        backend = rec.get("backend", "")
        faults = rec.get("faults", [])
        if not isinstance(backend, str) or not (isinstance(faults, list) and all(isinstance(f, dict) for f in faults)):
            raise TraceError("header 'backend' must be a string and 'faults' a list of objects")
        unrecorded, tol = rec.get("unrecorded", []), rec.get("position_tolerance", 0.0)
        if backend == SIMULATED and ("unrecorded" in rec or "position_tolerance" in rec):
            raise TraceError(f"header of a co-simulation trace (backend {SIMULATED!r}) has "
                             f"{' and '.join(k for k in ('unrecorded', 'position_tolerance') if k in rec)}: "
                             "a simulated trace records everything exactly and writes neither")
        if not (isinstance(unrecorded, list) and all(isinstance(x, str) for x in unrecorded)):
            raise TraceError("header 'unrecorded' must be a list of names")
        unknown = sorted(set(unrecorded) - recordable(names))
        if unknown:
            raise TraceError(f"header unrecorded: {', '.join(map(repr, unknown))} is no recorded quantity "
                             "(a run-level field, AGENT.FIELD, leader, mode, events or start)")
        if not isinstance(tol, (int, float)) or isinstance(tol, bool) or not 0 <= tol < float("inf"):
            raise TraceError(f"header position_tolerance: expected a number >= 0, got {tol!r}")
        return cls(mission, out, seed, float(dt), float(rate), backend, tuple(faults),  # type: ignore[arg-type]
                   frozenset(unrecorded), float(tol))


# ------------------------------------------------------------------------------------------------
# Events: one frozen payload class per kind
# ------------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Event:
    """An event at time `t` declared by (or, for `contact_lost`, about) `agent`."""

    kind: ClassVar[EventKind]
    t: float
    agent: str


@dataclass(frozen=True, slots=True)
class Lead(Event):
    """The agent starts a leg towards `region`."""

    kind: ClassVar[EventKind] = EventKind.LEAD
    region: str | None = None


@dataclass(frozen=True, slots=True)
class Arrive(Event):
    """The leader reached its waypoint `region`."""

    kind: ClassVar[EventKind] = EventKind.ARRIVE
    region: str | None = None


@dataclass(frozen=True, slots=True)
class Provide(Event):
    """The leader provided `service` at `region`: one letter of its word."""

    kind: ClassVar[EventKind] = EventKind.PROVIDE
    region: str = ""
    service: str = ""


@dataclass(frozen=True, slots=True)
class SpinStart(Event):
    """The leader starts spinning the object (the sync tone)."""

    kind: ClassVar[EventKind] = EventKind.SPIN_START


@dataclass(frozen=True, slots=True)
class Race(Event):
    """An event that carries the agent's racing criterion C = W1 distance + W2 n_led and the time
    at which it will claim the lead."""

    criterion: float | None = None
    n_led: int | None = None
    distance: float | None = None
    claim_at: float | None = None


@dataclass(frozen=True, slots=True)
class SpinEnd(Race):
    """The leader's spin ended; it enters the race."""

    kind: ClassVar[EventKind] = EventKind.SPIN_END


@dataclass(frozen=True, slots=True)
class SyncDetected(Race):
    """The follower detected the spin's end at `estimate` (the world records the `true_end`);
    `fallback` says why when no spin was heard (a stalled follower re-runs the election)."""

    kind: ClassVar[EventKind] = EventKind.SYNC_DETECTED
    estimate: float | None = None
    fallback: str | None = None
    true_end: float | None = None


@dataclass(frozen=True, slots=True)
class Claim(Race):
    """The agent's wait ended first: it claims the lead."""

    kind: ClassVar[EventKind] = EventKind.CLAIM


@dataclass(frozen=True, slots=True)
class Yield(Event):
    """The agent gives the lead to its partner, having felt the claim ("felt"), been pulled ("moved"),
    seen a second leader just after its own claim ("rival") or found no manoeuvre as a leader ("stuck")."""

    kind: ClassVar[EventKind] = EventKind.YIELD
    cause: str = "felt"


@dataclass(frozen=True, slots=True)
class ContactLost(Event):
    """The object fell or was crushed (`reason`), at rod length L and force F."""

    kind: ClassVar[EventKind] = EventKind.CONTACT_LOST
    reason: str = ""
    L: float | None = None
    F: float | None = None


EVENT_TYPES: dict[EventKind, type[Event]] = {cls.kind: cls for cls in (
    Lead, Arrive, Provide, SpinStart, SpinEnd, SyncDetected, Claim, Yield, ContactLost)}


def _payload(cls: type[Event]) -> tuple[tuple[str, tuple[type, ...]], ...]:
    """Each payload field of an event class with the JSON types it accepts, from its annotation
    (float, int or str, optional)."""
    out = []
    for f in fields(cls)[2:]:
        hint = str(f.type)
        out.append((f.name, (int, float) if "float" in hint else (int,) if "int" in hint else (str,)))
    return tuple(out)


_PAYLOADS = {cls: _payload(cls) for cls in EVENT_TYPES.values()}   # once per class, not per event read


def event_from_json(rec: Mapping[str, Any]) -> Event:
    """The typed event of an event record (extra fields are ignored); ValueError says what is wrong."""
    kind = EventKind(rec["event"])
    cls = EVENT_TYPES[kind]
    try:
        t = float(rec["t"])
    except (TypeError, OverflowError):
        raise ValueError(f"time 't' = {rec['t']!r:.40} is not a number of float range") from None
    values: dict[str, Any] = {"t": t, "agent": rec.get("agent")}
    for name, types in _PAYLOADS[cls]:
        value = rec.get(name)
        if value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, types):
            raise ValueError(f"field {name!r} is {value!r}")
        values[name] = value
    if kind is EventKind.PROVIDE and not ("region" in values and "service" in values):
        raise ValueError("lacks a 'region' or 'service' string")
    return cls(**values)


def event_record(event: Event) -> dict[str, Any]:
    """The event record of a typed event, as a trace holds it (the inverse of `event_from_json`)."""
    return {"t": event.t, "event": str(event.kind), "agent": event.agent, **event_data(event)}


def event_data(event: Event) -> dict[str, Any]:
    """An event's payload fields that are set (None is omitted), for display."""
    return {f.name: v for f in fields(event)[2:] if (v := getattr(event, f.name)) is not None}


# ------------------------------------------------------------------------------------------------
# End record
# ------------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class TraceEnd:
    """The end record: how the run ended and how many samples and events the file holds."""

    reason: EndReason
    samples: int
    events: int

    def to_json(self) -> dict[str, Any]:
        """The end record."""
        return {"end": True, "reason": str(self.reason), "samples": self.samples, "events": self.events}

