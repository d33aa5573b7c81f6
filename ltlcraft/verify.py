"""Replay a trace against its mission and certify what each robot provided.

Everything is re-derived from the samples and events (the simulator's own flags are never
trusted): behaviour validity of every `provide`, the contact invariants, the protocol (one
leader, leadership changes only after a sync, fairness), and per agent an LTL verdict on the
finite word of provided services: `violated` (a bad prefix), `certified` (a prefix of a lasso
that satisfies the goal, with enough loop copies seen) or `inconclusive`.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
from collections.abc import Collection, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ltlcraft.checks import Check, Samples, over_samples
from ltlcraft.errors import SpecError, TraceError
from ltlcraft.logic.lasso import holds
from ltlcraft.logic.words import LassoWord, infer_lasso, letters
from ltlcraft.mission.codec import mission_to_json
from ltlcraft.mission.model import Agent, Mission, Tolerances
from ltlcraft.mission.plan import Plan
from ltlcraft.sim.fairness import fairness_bound as n_star
from ltlcraft.sim.follower import WARM_SHARE
from ltlcraft.sim.physics import CRUSH_SHARE
from ltlcraft.sim.rod import RodState, torque
from ltlcraft.trace import MODES, Columns, Event, Provide, Trace, read_trace
from ltlcraft.trace.read import sample_line
from ltlcraft.verify_physics import BLOCK, ROUNDING, derive, kinematics_checks, of_role, physical_checks
from ltlcraft.vocab import CheckName, EventKind, Mode, Verdict

__all__ = ["AgentVerdict", "Check", "VerifyResult", "contact_checks", "fairness_bound", "ltl_verdict",
           "protocol_checks", "require_same_mission", "validity_check", "verify_trace"]

SYNC_EVENTS = (EventKind.SYNC_DETECTED, EventKind.SPIN_END)
# The only ways into `wait` (sim/agent.py `_enter_wait`), each marked by the agent's own event:
# a follower that detected the sync (or stalled), a leader whose spin ended. Out of `follow` a
# robot leaves its funnel, so a `wait` no event explains would hide the follower's funnel.
INTO_WAIT = {Mode.FOLLOW: EventKind.SYNC_DETECTED, Mode.SPIN: EventKind.SPIN_END}
# Mission fields a spec may legitimately differ in from the trace: where it was read from, run
# settings that `ltlcraft run` options (--cycles, --duration, --seed) override, and the verifier's
# tolerances (the spec's, when given, are the ones applied).
NOT_COMPARED = ("source", "simulation", "verify")
# Rounding slack (m) on "the provider is inside the region": the trace rounds to 1e-6.
POSITION_TOL = 1e-5

Lasso = LassoWord[str]  # a lasso of provided services

# What each check reads beyond the mission: run-level fields (trace.RUN_FIELDS), "AGENT.FIELD" for
# per-agent ones, "leader"/"mode" (who leads, each agent's mode) and "events". A source that does
# not record some of it (a robot log: no controller internals, maybe no wrench or no lead events)
# lists it in its header's `unrecorded`; a check needing it is then `not checked` (ok None).
# Validity needs "events", "AGENT.x", "AGENT.y" and "leader" (see `validity_check`).
NEEDS: dict[CheckName, tuple[str, ...]] = {
    CheckName.CONTACT_FORCE: ("F",),
    CheckName.CONTACT_PHI_F: ("phi_f",),
    CheckName.CONTACT_FUNNEL_FORCE: ("F", "F_d", "rho_f", "mode"),
    CheckName.CONTACT_FUNNEL_TORQUE: ("T_f", "rho_tau", "mode"),
    CheckName.CONTACT_KEPT: ("events",),
    CheckName.PROTOCOL_ONE_LEADER: ("leader", "mode"),
    CheckName.PROTOCOL_FIRST_LEADER: ("leader",),
    CheckName.PROTOCOL_SYNC_BEFORE_CHANGE: ("leader", "events"),
    CheckName.PROTOCOL_FAIRNESS: ("leader", "events"),
    CheckName.PROTOCOL_MODES: ("mode", "events"),
    CheckName.PROTOCOL_LEADS: ("leader", "events"),
    CheckName.KINEMATICS_VELOCITY: ("AGENT.u", "AGENT.r"),
    CheckName.TIME_START: ("start",),
}


@dataclass(frozen=True, slots=True)
class AgentVerdict:
    """The LTL verdict of one agent: its provided word, the lasso it was judged on, and why."""

    agent: str
    goal: str
    word: tuple[str, ...]
    verdict: Verdict
    reason: str
    lasso: Lasso | None = None
    lasso_source: str = ""
    cycles: int = 0


@dataclass(frozen=True, slots=True)
class VerifyResult:
    """Everything `verify_trace` found; `exit_code(strict)` is the CLI's verdict."""

    trace: str
    mission: str
    samples: int
    events: int
    span: tuple[float, float]
    end_reason: str
    min_cycles: int
    infer: bool
    agents: tuple[AgentVerdict, ...]
    checks: tuple[Check, ...]
    tolerances: Tolerances = dataclasses.field(default_factory=Tolerances)
    # What the trace's header says its source does not record, and how far a recorded position
    # may be off (m): trusted from the header (a simulated trace may state neither), so shown.
    unrecorded: tuple[str, ...] = ()
    position_tolerance: float = 0.0

    @property
    def violated(self) -> bool:
        """Some agent's word is a bad prefix, or some check fails (one not checked does not)."""
        return any(a.verdict is Verdict.VIOLATED for a in self.agents) or any(c.ok is False for c in self.checks)

    @property
    def certified(self) -> bool:
        """Every agent is certified and every check holds (one not checked does not hold)."""
        return self.certified_allowing(())

    def certified_allowing(self, unchecked: Collection[str]) -> bool:
        """`certified`, except that the checks named in `unchecked` (or under a prefix there,
        `contact` for `contact.*`) may be not checked."""
        return all(a.verdict is Verdict.CERTIFIED for a in self.agents) and all(
            c.ok or (c.ok is None and allowed(c.name, unchecked)) for c in self.checks)

    def exit_code(self, strict: bool = False, unchecked: Collection[str] = ()) -> int:
        """0 when nothing is violated (strict: when everything is certified, the checks named in
        `unchecked` may be not checked), else 1."""
        return 0 if (self.certified_allowing(unchecked) if strict else not self.violated) else 1

    def to_json(self) -> dict[str, Any]:
        """The whole result as JSON-ready data (lassos as {"prefix", "loop"})."""
        out = dataclasses.asdict(self)
        out["span"] = list(self.span)
        for a, verdict in zip(out["agents"], self.agents, strict=True):
            a["word"] = list(a["word"])
            if verdict.lasso is not None:
                a["lasso"] = {"prefix": list(verdict.lasso.prefix), "loop": list(verdict.lasso.loop)}
        out["violated"] = self.violated
        out["certified"] = self.certified
        return out


def allowed(name: str, unchecked: Collection[str]) -> bool:
    """Is check `name` one of `unchecked`, or under one of them (`contact` covers `contact.kept`)?"""
    return any(name == u or name.startswith(u + ".") for u in unchecked)


def _not_checked(check: Check, unrecorded: frozenset[str]) -> Check:
    """`check`, or `not checked` when it needs data the source does not record (see NEEDS)."""
    needs = (n.replace("AGENT", check.agent or "") for n in NEEDS.get(check.name, ()))
    missing = [n for n in needs if n in unrecorded]
    if not missing:
        return check
    return Check(check.name, check.agent, None, detail=f"not recorded: {', '.join(missing)}")


# ------------------------------------------------------------------------------------------------
# The mission given against the one recorded in the header
# ------------------------------------------------------------------------------------------------

def _plain(mission: Mission) -> dict[str, Any]:
    """The mission as plain JSON data (tuples as lists), minus the fields not compared."""
    data = json.loads(json.dumps(mission_to_json(mission)))
    return {k: v for k, v in data.items() if k not in NOT_COMPARED}


def _named(items: list[Any]) -> dict[str, Any] | None:
    """A list of {"name": ...} objects keyed by name (None if it is not one)."""
    if items and all(isinstance(x, dict) and isinstance(x.get("name"), str) for x in items):
        keyed = {x["name"]: x for x in items}
        if len(keyed) == len(items):
            return keyed
    return None


def _differences(trace: Any, spec: Any, path: str) -> Iterator[str]:
    """Where two plain missions differ, as 'path differs: trace X, spec Y' lines."""
    if isinstance(trace, list) and isinstance(spec, list):
        a, b = _named(trace), _named(spec)
        if a is not None and b is not None:
            trace, spec = a, b
    if isinstance(trace, dict) and isinstance(spec, dict):
        for key in [*trace, *(k for k in spec if k not in trace)]:
            sub = f"{path}.{key}" if path else key
            if key not in spec:
                yield f"{sub} is in the trace but not in the spec"
            elif key not in trace:
                yield f"{sub} is in the spec but not in the trace"
            else:
                yield from _differences(trace[key], spec[key], sub)
    elif trace != spec:
        yield f"{path} differs: trace {json.dumps(trace)}, spec {json.dumps(spec)}"


def require_same_mission(recorded: Mission, spec: Mission, trace: str) -> None:
    """Raise SpecError naming the first fields where the spec differs from the trace's mission
    (nothing to compare when they are one object: a run verified from the writer's memory)."""
    if recorded is spec:
        return
    diffs = list(_differences(_plain(recorded), _plain(spec), ""))
    if diffs:
        more = f" (and {len(diffs) - 3} more)" if len(diffs) > 3 else ""
        where = spec.source or "the spec"
        raise SpecError(f"{where} does not match the mission of {trace}: {'; '.join(diffs[:3])}{more}")


def _plan_check(plan: Plan, agent: Agent) -> Check:
    """The recorded plan must only use services offered where it provides them, and certify
    (the reader certified it afresh against the mission)."""
    labelling = agent.labelling
    for w in (*plan.prefix, *plan.suffix):
        if w.service is not None and w.service not in labelling.get(w.region, ()):
            offered = ", ".join(labelling.get(w.region, ())) or "nothing"
            return Check(CheckName.PLAN, agent.name, False, 1, detail=f"the plan provides {w.service!r} at "
                         f"{w.region}, which offers {offered}")
    if not plan.certified:
        return Check(CheckName.PLAN, agent.name, False, 1, detail="the plan does not certify against the mission")
    return Check(CheckName.PLAN, agent.name, True, detail="services offered; certified")


# ------------------------------------------------------------------------------------------------
# Numeric checks over the samples (vectorised)
# ------------------------------------------------------------------------------------------------

def contact_checks(mission: Mission, c: Columns, events: Sequence[Event], derived: RodState | None = None,
                   tolerances: Tolerances | None = None) -> list[Check]:
    """F in (0, CRUSH_SHARE·F̄) (the simulator calls a larger F crushed), recorded and from the poses
    (the rod's L; within `tolerances.force` of 0), and
    |φ_f| < π/2, recorded and from the poses, on every sample; the follower's funnel
    (`funnel_checks`); no contact_lost event. (`geometry.recorded` holds the recorded values to the poses'.)"""
    g = derive(mission, c) if derived is None else derived
    tol = mission.verify if tolerances is None else tolerances
    t, crush = c.t, CRUSH_SHARE * mission.object.max_force   # the simulator stops a run as crushed there
    force, phi = c.value("F"), c.value("phi_f")
    lost = [e for e in events if e.kind is EventKind.CONTACT_LOST]

    def phi_pose(lo: int, hi: int) -> np.ndarray:
        return of_role(g.psi[lo:hi], c.leader[lo:hi], follower=True)

    def at(i: int) -> str:
        return f"at t = {t[i]:.3f} s"

    bad_force, bad_phi = Samples(), Samples()
    for lo in range(0, len(t), BLOCK):   # (a block at a time: see verify_physics.BLOCK)
        hi = min(lo + BLOCK, len(t))
        f, f_pose = force[lo:hi], g.force[lo:hi]
        bad_force.add(lo, ~((f > 0) & (f < crush) & (f_pose > -tol.force) & (f_pose < crush)))
        bad_phi.add(lo, ~((np.abs(phi[lo:hi]) < math.pi / 2) & (np.abs(phi_pose(lo, hi)) < math.pi / 2)))
    limit = f"outside (0, {crush:.6g}): crushed from {CRUSH_SHARE:g} F̄"

    def force_text(i: int) -> str:
        return (f"F = {force[i]:.4g} N {at(i)}, {limit}" if not 0 < force[i] < crush else
                f"F = {g.force[i]:.4g} N from the poses (L = {g.length[i]:.6g} m) {at(i)}, {limit}")

    def phi_text(i: int) -> str:
        value, source = (phi[i], "") if not abs(phi[i]) < math.pi / 2 else (phi_pose(i, i + 1)[0], " from the poses")
        return f"|phi_f| = {abs(value):.4g} rad{source} {at(i)}, not below pi/2"

    return [
        dataclasses.replace(bad_force.check(CheckName.CONTACT_FORCE, t, force_text), tolerance=tol.force, unit="N"),
        bad_phi.check(CheckName.CONTACT_PHI_F, t, phi_text),
        *funnel_checks(mission, c),
        Check(CheckName.CONTACT_KEPT, None, not lost, len(lost),
              lost[0].t if lost else None, lost[-1].t if lost else None,
              f"contact_lost event at t = {lost[0].t:.3f} s ({getattr(lost[0], 'reason', '') or 'no reason'})"
              if lost else ""),
    ]


def widest_funnels(mission: Mission) -> tuple[float, float]:
    """The widest (ρ_f, ρ_τ) a follower's funnels can have, from the mission: each decays towards
    ρ∞ from a (re)start at ρ0 or, when an ex-leader joins, at the sensed error over WARM_SHARE
    (`ltlcraft.sim.follower`), an error below F̄ − f_d and T(φ̄) plus six sensor-noise σ. (A
    narrower width only makes the funnel check stricter.)"""
    g, obj, noise = mission.controllers, mission.object, mission.simulation.noise
    joint = max(a.robot.joint_limit for a in mission.agents)
    force_top = max(g.rho_f0, (obj.max_force - g.f_d + 6 * noise.force) / WARM_SHARE)
    torque_top = max(g.rho_tau0, (float(torque(obj, joint)) + 6 * noise.torque) / WARM_SHARE)
    return force_top, torque_top


def funnel_checks(mission: Mission, c: Columns) -> list[Check]:
    """The follower's funnel 0 < F − f_d < ρ_f and |T_f| < ρ_τ on every sample where some agent is
    in mode `follow` (the modes are held to the protocol by `protocol.modes`), with f_d the
    mission's (the recorded F_d must be it on every sample) and the recorded widths no wider
    than the mission admits (`widest_funnels`); how each width decays below that is trusted."""
    t, f_d = c.t, mission.controllers.f_d
    f_hi, tau_hi = widest_funnels(mission)
    force, f_rec, rho_f = c.value("F"), c.value("F_d"), c.value("rho_f")
    torque_f, rho_tau = c.value("T_f"), c.value("rho_tau")
    follow = MODES.index(Mode.FOLLOW)
    bad_force, bad_torque = Samples(), Samples()
    for lo in range(0, len(t), BLOCK):   # (a block at a time: see verify_physics.BLOCK)
        hi = min(lo + BLOCK, len(t))
        follower = (c.mode[lo:hi] == follow).any(axis=1)
        err = force[lo:hi] - f_d
        bad_fd = ~(np.abs(f_rec[lo:hi] - f_d) <= ROUNDING)
        rho = rho_f[lo:hi]
        outside_f = ~(rho <= f_hi + ROUNDING) | ~((err > 0) & (err < rho))
        bad_force.add(lo, bad_fd | (follower & outside_f))
        bad_rho_tau = ~(rho_tau[lo:hi] <= tau_hi + ROUNDING)
        bad_torque.add(lo, follower & (bad_rho_tau | ~(np.abs(torque_f[lo:hi]) < rho_tau[lo:hi])))

    def force_text(i: int) -> str:
        err = force[i] - f_d
        if not abs(f_rec[i] - f_d) <= ROUNDING:
            return f"recorded F_d = {f_rec[i]:.6g} N at t = {t[i]:.3f} s, the mission's f_d is {f_d:g} N"
        if not rho_f[i] <= f_hi + ROUNDING:
            return (f"recorded rho_f = {rho_f[i]:.6g} N at t = {t[i]:.3f} s, wider than the {f_hi:.4g} N "
                    "the mission's controllers admit")
        return f"F - f_d = {err:.4g} N at t = {t[i]:.3f} s, outside (0, rho_f = {rho_f[i]:.4g})"

    def torque_text(i: int) -> str:
        if not rho_tau[i] <= tau_hi + ROUNDING:
            return (f"recorded rho_tau = {rho_tau[i]:.6g} N·m at t = {t[i]:.3f} s, wider than the {tau_hi:.4g} N·m "
                    "the mission's controllers admit")
        return f"|T_f| = {abs(torque_f[i]):.4g} N·m at t = {t[i]:.3f} s, not below rho_tau = {rho_tau[i]:.4g}"

    return [bad_force.check(CheckName.CONTACT_FUNNEL_FORCE, t, force_text),
            bad_torque.check(CheckName.CONTACT_FUNNEL_TORQUE, t, torque_text)]


def fairness_bound(mission: Mission) -> int | None:
    """⌊W1·D/W2⌋ + 1, the most consecutive leaderships of one agent (sim-notes §5); None if W2 = 0."""
    p = mission.protocol
    return n_star(p.w1, p.w2, mission.workspace.diameter)


def protocol_checks(mission: Mission, c: Columns, events: Sequence[Event], slack: float = 0.0) -> list[Check]:
    """One leader at every sample, the mission's first leader first, leadership changes only after a
    sync, and no run of consecutive `lead` legs of one agent beyond the fairness bound."""
    t, leader, names = c.t, c.leader, c.agents
    leading = np.zeros_like(c.mode, dtype=bool)   # (in the modes' memory order: a mixed one is 5x slower)
    for code in (MODES.index(m) for m in MODES if m.leading):
        leading |= c.mode == code
    # Column by column (a reduction along the short agent axis is a slow loop per row): how many
    # agents lead, and whether the named leader is one of them.
    n_leading = np.zeros(len(t), dtype=np.int64)
    at_leader = np.zeros(len(t), dtype=bool)
    for a in range(len(names)):
        n_leading += leading[:, a]
        at_leader |= leading[:, a] & (leader == a)
    bad = (leader < 0) | (n_leading > 1) | ((n_leading == 1) & ~at_leader)

    def one_leader(i: int) -> str:
        if leader[i] < 0:
            return f"the sample at t = {t[i]:.3f} s names no agent of the mission as leader"
        modes = ", ".join(f"{names[a]} in {MODES[c.mode[i, a]]}" for a in np.flatnonzero(leading[i]))
        return f"at t = {t[i]:.3f} s the sample names leader {names[leader[i]]} but {modes}"

    checks = [over_samples(CheckName.PROTOCOL_ONE_LEADER, t, bad, one_leader)]

    first = next((a.name for a in mission.agents if a.leader), None)
    if first is None or (leader[0] >= 0 and names[leader[0]] == first):
        checks.append(Check(CheckName.PROTOCOL_FIRST_LEADER, None, True))
    else:
        checks.append(Check(CheckName.PROTOCOL_FIRST_LEADER, None, False, 1, float(t[0]), float(t[0]),
                            f"the first sample's leader is not {first}, who leads first in the mission"))

    changes = np.flatnonzero(leader[1:] != leader[:-1]) + 1
    tc = t[changes]
    # A sync before the first sample is not one the samples can place before a change.
    syncs = np.sort(np.array([e.t for e in events if e.kind in SYNC_EVENTS and e.t >= t[0]], dtype=float))
    since = np.concatenate(([-math.inf], tc[:-1]))
    unsynced = np.searchsorted(syncs, tc, "right") - np.searchsorted(syncs, since, "right") == 0

    def change(j: int) -> str:
        i = changes[j]
        who_from = names[leader[i - 1]] if leader[i - 1] >= 0 else "?"
        who_to = names[leader[i]] if leader[i] >= 0 else "?"
        return f"leadership passes {who_from} -> {who_to} at t = {tc[j]:.3f} s with no sync since " + (
            "the start" if j == 0 else f"the previous change at t = {tc[j - 1]:.3f} s")

    checks.append(over_samples(CheckName.PROTOCOL_SYNC_BEFORE_CHANGE, tc, unsynced, change))

    bound = fairness_bound(mission)
    leads = [e for e in events if e.kind is EventKind.LEAD]
    runs: list[int] = []  # runs[k]: how many legs in a row leads[k]'s agent has led with it
    for k, e in enumerate(leads):
        runs.append(runs[-1] + 1 if k and e.agent == leads[k - 1].agent else 1)
    lead_t = np.array([e.t for e in leads], dtype=float)
    over = np.array(runs, dtype=np.int64) > (bound if bound is not None else math.inf)
    checks.append(over_samples(
        CheckName.PROTOCOL_FAIRNESS, lead_t, over,
        lambda k: f"{leads[k].agent} starts its leg {runs[k]} in a row at t = {lead_t[k]:.3f} s; "
        f"the bound floor(W1*D/W2) + 1 is {bound}"))
    checks.append(mode_check(mission, c, events, slack))
    return checks


def event_times(events: Sequence[Event], kinds: Sequence[EventKind]) -> dict[tuple[str, EventKind], np.ndarray]:
    """The times of each agent's events of each kind, in time order (as the trace holds them)."""
    out: dict[tuple[str, EventKind], list[float]] = {}
    for e in events:
        if e.kind in kinds:
            out.setdefault((e.agent, e.kind), []).append(e.t)
    return {key: np.array(times, dtype=float) for key, times in out.items()}


def between(times: np.ndarray, lo: float, hi: float, slack: float = 0.0) -> bool:
    """Does some time of the sorted `times` lie in [lo − slack, hi + slack]?"""
    return bool(np.searchsorted(times, hi + slack, "right") > np.searchsorted(times, lo - slack, "left"))


def lead_check(mission: Mission, c: Columns, events: Sequence[Event], period: float, slack: float = 0.0) -> Check:
    """`protocol.leads`: the lead events agree with the samples' leader field: every change of
    leader has the new leader's lead event between the two samples, every lead event names the
    leader of the first sample at or after it (and lies within one `period` of the samples), and
    lead and arrive events name regions of the mission. `slack`: how far a sample time may be off
    (the `time` tolerance's share of the period), so an event and a sample may swap by that much."""
    t, leader, names = c.t, c.leader, c.agents
    regions = {r.name for r in mission.regions}
    problems: list[tuple[float, str]] = []
    leads = event_times(events, (EventKind.LEAD,))
    for i in np.flatnonzero(leader[1:] != leader[:-1]) + 1:
        new = names[leader[i]] if 0 <= leader[i] < len(names) else None
        if new is not None and not between(leads.get((new, EventKind.LEAD), np.empty(0)), t[i - 1], t[i], slack):
            problems.append((float(t[i]), f"the leader becomes {new} at t = {t[i]:.3f} s without its lead event"))
    for e in events:
        if e.kind not in (EventKind.LEAD, EventKind.ARRIVE):
            continue
        region = getattr(e, "region", None)
        if region is not None and region not in regions:
            problems.append((e.t, f"{e.kind} event of {e.agent} at t = {e.t:.3f} s names region {region!r}, "
                             "not one of the mission's"))
        if e.kind is EventKind.LEAD:
            # the first sample at or after the event, or (a sample time may be off by `slack`) the
            # first at or after e.t − slack: one of them must name the event's agent
            at = sorted({min(int(np.searchsorted(t, e.t - s, "left")), len(t) - 1) for s in (0.0, slack)})
            named = [names[leader[j]] if 0 <= leader[j] < len(names) else None for j in at]
            if not t[0] - period <= e.t <= t[-1] + period:
                problems.append((e.t, f"lead event of {e.agent} at t = {e.t:.3f} s outside the samples"))
            elif e.agent not in named:
                problems.append((e.t, f"lead event of {e.agent} at t = {e.t:.3f} s, but the next sample names "
                                 f"{named[-1] or 'no agent'} leader"))
    if not problems:
        return Check(CheckName.PROTOCOL_LEADS, None, True)
    problems.sort()
    return Check(CheckName.PROTOCOL_LEADS, None, False, len(problems), problems[0][0], problems[-1][0],
                 problems[0][1])


def mode_check(mission: Mission, c: Columns, events: Sequence[Event], slack: float = 0.0) -> Check:
    """`protocol.modes`: the first sample has the mission's first leader in `lead` and the other
    in `follow` (as every run starts), an agent enters `wait` only from `follow` or `spin` with
    its own marking event (`INTO_WAIT`) and `lead` only with its own `lead` event, between the
    two samples (widened by `slack`, as in `lead_check`); the first offence is given."""
    t, names = c.t, c.agents
    wait = MODES.index(Mode.WAIT)
    first = next((a.name for a in mission.agents if a.leader), None)
    problems: list[tuple[float, str]] = []
    if first is not None:
        start = [MODES[m] if 0 <= m < len(MODES) else "?" for m in c.mode[0]]
        want = [Mode.LEAD if name == first else Mode.FOLLOW for name in names]
        if start != want:
            problems.append((float(t[0]), "the first sample has " + ", ".join(
                f"{n} in {m}" for n, m in zip(names, start, strict=True)) + " (a run starts with " + ", ".join(
                f"{n} in {m}" for n, m in zip(names, want, strict=True)) + ")"))
    marks = event_times(events, (*INTO_WAIT.values(), EventKind.LEAD))
    lead = MODES.index(Mode.LEAD)
    for col, name in enumerate(names):
        mode = c.mode[:, col]
        into = np.flatnonzero(((mode[1:] == wait) | (mode[1:] == lead)) & (mode[1:] != mode[:-1])) + 1
        for i in into:
            before = MODES[mode[i - 1]] if 0 <= mode[i - 1] < len(MODES) else None
            after = MODES[mode[i]]
            kind = EventKind.LEAD if after is Mode.LEAD else INTO_WAIT.get(before) if before is not None else None
            at = marks.get((name, kind), np.empty(0)) if kind is not None else np.empty(0)
            if not between(at, t[i - 1], t[i], slack):
                why = f"without its {kind} event" if kind is not None else "(only follow or spin lead to wait)"
                problems.append((float(t[i]), f"{name} goes from {before or '?'} to {after} at t = {t[i]:.3f} s {why}"))
    if not problems:
        return Check(CheckName.PROTOCOL_MODES, None, True)
    problems.sort()
    return Check(CheckName.PROTOCOL_MODES, None, False, len(problems), problems[0][0], problems[-1][0],
                 problems[0][1])


# ------------------------------------------------------------------------------------------------
# Per agent: validity of each provide, and the LTL verdict on the word
# ------------------------------------------------------------------------------------------------

def _outside(c: Columns, col: int, t: float, center: tuple[float, float], radius: float,
             speed: float, tol: float = 0.0) -> str | None:
    """Why agent `col` cannot have been inside the disc at time t, or None if it can: the samples
    just before and after t must each lie within the radius plus what the agent can drive
    (at `speed`) between that sample and t, plus `tol` (how far a recorded position may be off)."""
    i = int(np.searchsorted(c.t, t, "right"))
    for k in (i - 1, i):
        if 0 <= k < len(c):
            x, y = float(c.per_agent("x")[k, col]), float(c.per_agent("y")[k, col])
            d = math.hypot(x - center[0], y - center[1])
            slack = speed * abs(t - float(c.t[k]))
            if not d <= radius + slack + tol + POSITION_TOL:
                return (f"at t = {c.t[k]:.3f} s it is at ({x:.3f}, {y:.3f}), {d:.3f} m from the centre: "
                        f"outside the radius {radius:g}" + (f" + {slack:.4f} m it can drive by then" if slack else "")
                        + (f" + {tol:.4f} m position tolerance" if tol else ""))
    return None


def _provide_problems(mission: Mission, agent: Agent, c: Columns, e: Provide, leadership: bool,
                      tol: float, period: float) -> list[str]:
    """What is wrong with one `provide` event of `agent` (nothing: a valid step of its behaviour);
    without `leadership` (not recorded) whether it leads is not judged. Beyond the samples by more
    than one sample `period` (the gap the drive allowance covers between two samples) nothing can
    be judged: the event is invalid."""
    region, service, t = e.region, e.service, e.t
    if region not in {r.name for r in mission.regions}:
        return [f"the mission has no region {region!r}"]
    t0, t1 = float(c.t[0]), float(c.t[-1])
    if not t0 - period <= t <= t1 + period:   # (NaN too)
        return [f"t = {t:.3f} s lies outside the samples (t = {t0:.3f}–{t1:.3f} s, one period {period:g} s "
                f"either side): whether {agent.name} was in {region} and led cannot be judged"]
    problems = []
    offered = agent.labelling.get(region, ())
    if service not in offered:
        problems.append(f"not offered there ({agent.name} is offered {', '.join(offered) or 'nothing'} at {region})")
    col = c.agents.index(agent.name)
    reg = mission.region(region)
    why = _outside(c, col, t, reg.center, reg.radius, agent.robot.max_speed, tol)   # its wheels' bound, not a gain
    if why is not None:
        problems.append(f"{agent.name} is not in {region}: {why}")
    at = max(int(np.searchsorted(c.t, t, "right")) - 1, 0)
    if leadership and c.leader[at] != col:
        problems.append(f"{agent.name} is not the leader")
    return problems


def validity_check(mission: Mission, agent: Agent, c: Columns, provides: Sequence[Provide],
                   unrecorded: frozenset[str] = frozenset(), position_tol: float = 0.0, period: float = 0.0) -> Check:
    """Each `provide` lies within the samples' span, up to one sample `period` either side
    (beyond it, nothing can be judged), names a
    service the agent's labelling offers at that region, the agent lies
    in the region then (judged from the samples around it, see `_outside`, within `position_tol`),
    and it is the leader at the last sample at or before it. Counts the invalid events; details
    the first. Not checked without events or the agent's position (`unrecorded`); without
    leadership, failed on the other conditions and otherwise not checked."""
    missing = [n for n in ("events", f"{agent.name}.x", f"{agent.name}.y") if n in unrecorded]
    if missing:
        return Check(CheckName.VALIDITY, agent.name, None, detail=f"not recorded: {', '.join(missing)}")
    leadership = "leader" not in unrecorded
    bad = [(e, why) for e in provides if (why := _provide_problems(mission, agent, c, e, leadership, position_tol,
                                                                         period))]
    if not bad and not leadership:
        return Check(CheckName.VALIDITY, agent.name, None, detail=f"{len(provides)} provide events offered "
                     "and inside their regions; not recorded: leader")
    if not bad:
        widened = f" (regions widened by the header's position_tolerance {position_tol:g} m)" if position_tol else ""
        return Check(CheckName.VALIDITY, agent.name, True, detail=f"{len(provides)} provide events valid{widened}")
    (e, why), last = bad[0], bad[-1][0]
    detail = f"provide {e.service!r} at {e.region} (t = {e.t:.3f} s): {'; '.join(why)}"
    return Check(CheckName.VALIDITY, agent.name, False, len(bad), e.t, last.t, detail)


def _copies(n: int) -> str:
    return f"{n} full cop{'y' if n == 1 else 'ies'}"


def _plan_lasso(plan: Plan) -> Lasso | None:
    """The plan's word: services of its prefix and suffix waypoints (None if the loop provides none)."""
    u = tuple(w.service for w in plan.prefix if w.service is not None)
    v = tuple(w.service for w in plan.suffix if w.service is not None)
    return LassoWord(u, v) if v else None


def ltl_verdict(agent: Agent, word: Sequence[str], times: Sequence[float], lasso: Lasso | None,
                source: str, missing: str, min_cycles: int) -> AgentVerdict:
    """Judge `word` against the agent's goal: violated if a bad prefix, certified if it is a prefix
    of `lasso` with ≥ min_cycles loop copies and the lasso satisfies the goal, else inconclusive
    (`missing` says why there is no lasso when it is None).

    A prefix of a word that satisfies the goal is no bad prefix: when `word` is a prefix of
    `lasso`, every letter of both lies in the agent's alphabet and the lasso satisfies the goal,
    the online monitor (which translates the goal to an automaton) has nothing to find and is not
    built; otherwise it judges the whole word."""
    goal = agent.goal
    word = tuple(word)
    base = AgentVerdict(agent.name, agent.goal_text, word, Verdict.VIOLATED, "", lasso, source)
    departs = None if lasso is None else lasso.departure(word)
    satisfied = lasso is not None and departs is None and holds(goal, *letters(lasso))
    alphabet = goal.atoms() | agent.service_names
    if not (satisfied and lasso is not None and alphabet.issuperset((*word, *lasso.prefix, *lasso.loop))):
        from ltlcraft.monitor import Monitor  # (the translator: only when a bad prefix is possible)

        monitor = Monitor(goal, agent.service_names)  # the online monitor's verdict, on the whole word
        monitor.run(word)
        k = monitor.violated_at
        if k == 0:
            return dataclasses.replace(base, reason="the goal is unsatisfiable: no word satisfies it")
        if k is not None:
            return dataclasses.replace(base, reason=f"bad prefix: no continuation of the first {k} services "
                                       f"satisfies the goal (service {k}: {word[k - 1]!r} at t = {times[k - 1]:.3f} s)")
    if lasso is None:
        return dataclasses.replace(base, verdict=Verdict.INCONCLUSIVE, reason=missing)
    cycles = lasso.copies(word)
    base = dataclasses.replace(base, verdict=Verdict.INCONCLUSIVE, cycles=cycles)
    if departs is not None:
        return dataclasses.replace(base, cycles=0, reason=f"the word leaves the {source} lasso at service "
                                   f"{departs + 1}: {word[departs]!r} at t = {times[departs]:.3f} s, the lasso has "
                                   f"{lasso.letter(departs)!r}")
    if cycles < min_cycles:
        return dataclasses.replace(base, reason=f"{_copies(cycles)} of the loop observed, "
                                   f"{min_cycles} required (--min-cycles)")
    if not satisfied:
        return dataclasses.replace(base, reason=f"the {source} lasso does not satisfy the goal")
    return dataclasses.replace(base, verdict=Verdict.CERTIFIED,
                               reason=f"{_copies(cycles)} of the loop observed (>= {min_cycles}); "
                               "the lasso satisfies the goal")


# ------------------------------------------------------------------------------------------------
# The whole trace
# ------------------------------------------------------------------------------------------------

def _judge_agent(mission: Mission, agent: Agent, trace: Trace, min_cycles: int,
                 infer: bool) -> tuple[list[Check], AgentVerdict]:
    """One agent's validity and plan checks, and its LTL verdict on the plan's or inferred lasso."""
    c, header, plan = trace.columns, trace.header, trace.header.plans.get(agent.name)
    provides = [e for e in trace.events if isinstance(e, Provide) and e.agent == agent.name]
    checks = [validity_check(mission, agent, c, provides, header.unrecorded, header.position_tolerance,
                             1.0 / header.sample_rate)]
    if plan is not None:
        checks.append(_plan_check(plan, agent))
    plan_ok = plan is not None and checks[-1].ok
    word = [e.service for e in provides]
    times = [e.t for e in provides]
    if "events" in header.unrecorded:
        lasso, source, missing = None, "plan", "not recorded: events (no provided services to judge)"
    elif infer:
        lasso, source = infer_lasso(word, min_cycles), "inferred"
        missing = f"no lasso explains the word with {min_cycles} full copies of its loop"
    else:
        lasso, source = (_plan_lasso(plan) if plan is not None and plan_ok else None), "plan"
        missing = ("no plan for this agent in the trace header (try --infer)" if plan is None else
                   "the plan in the trace header is not valid for the mission" if not plan_ok else
                   "the plan's loop provides no service")
    return checks, ltl_verdict(agent, word, times, lasso, source, missing, min_cycles)


#: What every physical check is derived from: the sample times and each agent's pose.
POSE_FIELDS = ("x", "y", "theta")


def require_finite(c: Columns, unrecorded: frozenset[str], path: str) -> None:
    """Raise TraceError when a sample time or a recorded pose value is missing (null, read as NaN)
    or not finite: bad input, said once. Left to the checks, one such value would fail most of
    them at once, and for the rest of the run (the joint angles unwrap the headings cumulatively)."""
    fields = [("t", c.t), *((f"{a}.{f}", c.of(f, a)) for a in c.agents for f in POSE_FIELDS
                            if f"{a}.{f}" not in unrecorded)]
    if all(math.isfinite(float(np.add.reduce(v))) for _, v in fields):   # (the usual case: one sum per column)
        return
    bad = np.zeros(len(c), dtype=bool)
    for _, v in fields:
        bad |= ~np.isfinite(v)
    idx = np.flatnonzero(bad)
    if not idx.size:   # (finite values whose sum overflows)
        return
    i = int(idx[0])
    names = ", ".join(name for name, v in fields if not math.isfinite(float(v[i])))
    when = f"t = {c.t[i]:.3f} s" if math.isfinite(float(c.t[i])) else (
        f"after t = {c.t[i - 1]:.3f} s" if i and math.isfinite(float(c.t[i - 1])) else "its time missing")
    more = f"; {idx.size} samples have one, the last is sample {int(idx[-1]) + 1}" if idx.size > 1 else ""
    line = sample_line(path, i)
    where = f"{path}:" if line is None else f"{path}:{line}:"
    raise TraceError(f"{where} sample {i + 1} ({when}) has no finite {names} (null, NaN or infinite): every "
                     f"sample needs a number for its time and each recorded pose{more}")


def verify_trace(trace: str | os.PathLike[str] | Trace, mission: Mission | None = None, *,
                 min_cycles: int = 2, infer: bool = False, tolerances: Tolerances | None = None) -> VerifyResult:
    """Verify a trace (a path, or a `Trace` already read) against its own mission or, if given,
    `mission` (which must match it, except in its `verify` tolerances).

    With `infer`, each agent is judged on the shortest lasso that explains its word instead of the
    plan recorded in the header. The physical checks use `tolerances`, by default the mission's
    (`verify:` of the spec, else of the trace's mission). Raises TraceError / SpecError on bad input.
    """
    if min_cycles < 1:
        raise ValueError("min_cycles must be at least 1")
    if not isinstance(trace, Trace):
        trace = read_trace(trace)
    path = trace.path
    recorded = trace.header.mission
    if mission is not None:
        require_same_mission(recorded, mission, str(path))
    else:
        mission = recorded
    rate = mission.simulation.sample_rate
    if trace.header.sample_rate != rate:   # (the time and kinematics checks take the header's)
        where = "the spec" if mission is not recorded else "the trace's mission"
        error = SpecError if mission is not recorded else TraceError
        raise error(f"{path}: header sample_rate {trace.header.sample_rate:g} Hz differs from {where}'s "
                    f"simulation.sample_rate {rate:g} Hz")
    c = trace.columns
    require_finite(c, trace.header.unrecorded, str(path))
    checks: list[Check] = []
    verdicts: list[AgentVerdict] = []
    for agent in mission.agents:
        agent_checks, verdict = _judge_agent(mission, agent, trace, min_cycles, infer)
        checks += agent_checks
        verdicts.append(verdict)
    unrecorded = trace.header.unrecorded
    tol = mission.verify if tolerances is None else tolerances
    # The kinematics before the rod state: their arrays are freed before it is made (less memory
    # touched at once: 44 MB instead of 64 MB on the 365,294-sample bench trace).
    kinematics = kinematics_checks(mission, c, trace.header.sample_rate, tol, unrecorded)
    derived = derive(mission, c)
    period = 1.0 / trace.header.sample_rate
    slack = tol.time * period   # how far a sample time may be off
    checks += [_not_checked(k, unrecorded) for k in (*contact_checks(mission, c, trace.events, derived, tol),
                                                     *protocol_checks(mission, c, trace.events, slack),
                                                     lead_check(mission, c, trace.events, period, slack))]
    checks += [_not_checked(k, unrecorded) for k in physical_checks(mission, c, trace.header.sample_rate, tol,
                                                                    derived, unrecorded, kinematics)]
    return VerifyResult(str(path), mission.name, len(c), len(trace.events), (float(c.t[0]), float(c.t[-1])),
                        str(trace.end.reason), min_cycles, infer, tuple(verdicts), tuple(checks), tol,
                        tuple(sorted(unrecorded)), trace.header.position_tolerance)
