"""The project's fixed vocabularies, each declared once as a `StrEnum`.

Members are `str`s equal to the words the trace, the verifier's JSON and the sweep summary have
always used, so JSON bytes are unchanged; code compares members, never bare strings. Importing
this module costs nothing (no numpy, no translator), so the report and sweeps use it freely.
"""
from __future__ import annotations

from enum import StrEnum


class Mode(StrEnum):
    """A robot's protocol state (`ltlcraft.sim.agent`): LEAD → ALIGN → SPIN → WAIT → {LEAD, FOLLOW}."""

    LEAD = "lead"
    ALIGN = "align"
    SPIN = "spin"
    WAIT = "wait"
    FOLLOW = "follow"

    @property
    def leading(self) -> bool:
        """Whether a robot in this mode acts as the leader (`wait` is neither, `follow` the follower)."""
        return self in (Mode.LEAD, Mode.ALIGN, Mode.SPIN)


class EventKind(StrEnum):
    """The `event` field of a trace event record."""

    LEAD = "lead"
    ARRIVE = "arrive"
    PROVIDE = "provide"
    SPIN_START = "spin_start"
    SPIN_END = "spin_end"
    SYNC_DETECTED = "sync_detected"
    CLAIM = "claim"
    YIELD = "yield"
    CONTACT_LOST = "contact_lost"


class EndReason(StrEnum):
    """How a run ended (the trace's end record `reason`)."""

    CYCLES_DONE = "cycles_done"
    DURATION = "duration"
    CONTACT_LOST = "contact_lost"
    CRUSHED = "crushed"
    LOG_END = "end of log"  # a trace built from a robot log: the log ends, for no reason it records

    @property
    def failed(self) -> bool:
        """The object was dropped or crushed."""
        return self in (EndReason.CONTACT_LOST, EndReason.CRUSHED)


class Verdict(StrEnum):
    """The verifier's LTL verdict on one agent's word."""

    CERTIFIED = "certified"
    INCONCLUSIVE = "inconclusive"
    VIOLATED = "violated"


class CheckName(StrEnum):
    """The verifier's checks (per agent: validity, plan, geometry.joint, kinematics.*, workspace,
    obstacles (the footprint); the rest over the run, obstacles also for the rod)."""

    VALIDITY = "validity"
    PLAN = "plan"
    CONTACT_FORCE = "contact.force"
    CONTACT_PHI_F = "contact.phi_f"
    CONTACT_FUNNEL_FORCE = "contact.funnel_force"
    CONTACT_FUNNEL_TORQUE = "contact.funnel_torque"
    CONTACT_KEPT = "contact.kept"
    PROTOCOL_ONE_LEADER = "protocol.one_leader"
    PROTOCOL_FIRST_LEADER = "protocol.first_leader"
    PROTOCOL_SYNC_BEFORE_CHANGE = "protocol.sync_before_change"
    PROTOCOL_FAIRNESS = "protocol.fairness"
    PROTOCOL_MODES = "protocol.modes"
    PROTOCOL_LEADS = "protocol.leads"
    GEOMETRY_RECORDED = "geometry.recorded"
    GEOMETRY_JOINT = "geometry.joint"
    GEOMETRY_LATERAL = "geometry.lateral"
    GEOMETRY_CLEARANCE = "geometry.clearance"
    KINEMATICS_SPEED = "kinematics.speed"
    KINEMATICS_TURN_RATE = "kinematics.turn_rate"
    KINEMATICS_ACCEL = "kinematics.accel"
    KINEMATICS_TURN_ACCEL = "kinematics.turn_accel"
    KINEMATICS_SIDEWAYS = "kinematics.sideways"
    KINEMATICS_VELOCITY = "kinematics.velocity"
    WORKSPACE = "workspace"
    OBSTACLES = "obstacles"
    TIME_ORDER = "time.order"
    TIME_RATE = "time.rate"
    TIME_GAP = "time.gap"
    TIME_START = "time.start"
