"""Protocol figures of one run, read from its trace events: missed/false syncs and claims, gaps.

The world records each robot's declared events (`spin_end`, `sync_detected` with the true spin end
beside the estimate, `claim`, `yield`, `provide`) and how the run ended; everything here is
recomputed from those, so a stored trace gives the same figures as the live run.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from itertools import pairwise

from ltlcraft.mission.model import Mission
from ltlcraft.mission.plan import Plan
from ltlcraft.trace import Claim, Event, Provide, SpinEnd, SyncDetected, Yield
from ltlcraft.vocab import EndReason, EventKind

# A detection or a reaction more than this long after its cause does not count as one (s).
REACTION = 1.0
# A sync estimate further than this from the true spin end is a false detection (s).
SYNC_TOLERANCE = 0.5
# A run with no provide event for this long is stuck (a deadlock in a sweep; `ltlcraft run` says so)
# (s): the least horizon; `deadlock_horizon` lengthens it for missions with long legs.
DEADLOCK_AFTER = 60.0
# The average speed a leg is assumed to keep, as a share of the leader's top speed `u_max`: turns,
# via-points and the joint rule slow it (office's 12.5 m leg round its core took 72 s at 0.25 m/s,
# 0.57 of it).
LEG_SPEED_SHARE = 0.5
# How the world names the end of a run, and what a sweep calls it.
OUTCOME_OF_REASON = {EndReason.CYCLES_DONE: "completed", EndReason.DURATION: "timeout",
                     EndReason.CONTACT_LOST: "contact_lost", EndReason.CRUSHED: "crushed"}


@dataclass(frozen=True, slots=True)
class ProtocolFigures:
    """Event-level figures of one run."""

    sync_missed: int
    sync_false: int
    claims_missed: int
    claims_false: int
    recoveries: int
    provides: dict[str, int]
    leads: dict[str, int]
    max_gap: float


def _partner(agents: Sequence[str], a: str) -> str:
    return next(b for b in agents if b != a)


def _sync_figures(events: Sequence[Event]) -> tuple[int, int]:
    """(missed, false): a spin end no partner detected within REACTION s (detections of the same
    spin are matched by the recorded true spin end), and detections far from any spin end."""
    ends = [(e.t, e.agent) for e in events if isinstance(e, SpinEnd)]
    found: set[tuple[float, str]] = set()
    false = 0
    for e in events:
        if not isinstance(e, SyncDetected) or e.fallback:
            continue
        true_end, estimate = e.true_end, e.estimate
        match: list[tuple[float, str]] = []
        if (true_end is not None and estimate is not None and math.isfinite(true_end)
                and abs(estimate - true_end) <= SYNC_TOLERANCE and e.t - true_end <= REACTION):
            match = [(t, a) for t, a in ends if a != e.agent and abs(t - true_end) < 1e-6]
        if match:
            found.add(match[0])
        else:
            false += 1
    return len(ends) - len(found), false


def _claim_figures(events: Sequence[Event], agents: Sequence[str]) -> tuple[int, int]:
    """(missed, false): a claim the waiting partner did not yield to within REACTION s, or yielded
    to only because it was moved (the fallback rule), and a yield with no claim by the partner in
    the REACTION s before it (a leader's back-off from a rival is no answer to a claim: a recovery)."""
    waiting = dict.fromkeys(agents, False)
    missed = false = 0
    claims: list[tuple[float, str]] = []
    yields: list[tuple[float, str, bool]] = []
    for e in events:
        a = e.agent
        if isinstance(e, (SpinEnd, SyncDetected)):
            waiting[a] = True
        elif isinstance(e, (Claim, Yield)):
            if isinstance(e, Claim) and waiting[_partner(agents, a)]:
                claims.append((e.t, a))
            if isinstance(e, Yield) and e.cause not in ("rival", "stuck"):   # these answer no claim
                yields.append((e.t, a, e.cause == "felt"))
            waiting[a] = False
    for t, a in claims:
        b = _partner(agents, a)
        if not any(y == b and t <= ty <= t + REACTION and felt for ty, y, felt in yields):
            missed += 1
    for ty, y, _ in yields:
        if not any(a != y and ty - REACTION <= t <= ty for t, a in claims):
            false += 1
    return missed, false


def _is_recovery(e: Event) -> bool:
    """A fallback rule fired: a stalled follower re-ran the election, a waiting robot yielded
    because it was moved rather than because it felt the claim, a new leader backed off from a
    second one (cause "rival"), or a leader that found no manoeuvre handed over (cause "stuck")
    (`ltlcraft.sim.agent.Controller`)."""
    return ((isinstance(e, SyncDetected) and bool(e.fallback))
            or (isinstance(e, Yield) and e.cause in ("moved", "rival", "stuck")))


def protocol_figures(events: Sequence[Event], agents: Sequence[str], end_t: float) -> ProtocolFigures:
    """All event-level figures of a run that ended at `end_t`."""
    sync_missed, sync_false = _sync_figures(events)
    claims_missed, claims_false = _claim_figures(events, agents)
    provides = [e.t for e in events if isinstance(e, Provide)]
    marks = [0.0, *provides, end_t]
    return ProtocolFigures(
        sync_missed=sync_missed, sync_false=sync_false,
        claims_missed=claims_missed, claims_false=claims_false,
        recoveries=sum(map(_is_recovery, events)),
        provides={a: sum(e.kind is EventKind.PROVIDE and e.agent == a for e in events) for a in agents},
        leads={a: sum(e.kind is EventKind.LEAD and e.agent == a for e in events) for a in agents},
        max_gap=max(b - a for a, b in pairwise(marks)),
    )


def deadlock_horizon(mission: Mission, plans: Mapping[str, Plan]) -> float:
    """How long a run may go without a provide before a sweep calls it a deadlock (s): at least
    DEADLOCK_AFTER, and at least the longest gap a working protocol can leave. Every waypoint
    provides a service, so between two provides lie one leg (its path through its via-points,
    driven at LEG_SPEED_SHARE of u_max) and the election before it, which takes at most as long
    as a follower may legitimately stand still (`sim.agent.stall_horizon`). A fixed 60 s called
    every run of a mission with a 70 s leg a deadlock."""
    from ltlcraft.sim.agent import criterion_cap, stall_horizon

    where = {r.name: r.center for r in mission.regions}
    longest = 0.0
    for agent in mission.agents:
        plan = plans[agent.name]
        for a, b, via in plan.legs():
            path = [agent.start[:2] if a is None else where[a], *via, where[b]]
            longest = max(longest, sum(math.dist(p, q) for p, q in pairwise(path)))
    g, protocol = mission.controllers, mission.protocol
    election = stall_horizon(criterion_cap(mission.workspace.diameter, protocol), protocol, g)
    return max(DEADLOCK_AFTER, longest / (LEG_SPEED_SHARE * g.u_max) + election)
