"""A robot log as the trace model: resample its topics onto one time base and fill the columns
every check reads, marking what the log does not record, so every check runs exactly as on a
simulated trace (and one lacking its data is `not checked`, never passed).

Resampling: a uniform grid at the mission's `simulation.sample_rate`, from the latest first
message to the earliest last message over the pose and wrench topics (the span where every
numeric topic has data); x, y, each wrench component and the *unwrapped* yaw are interpolated
linearly between the two messages around each grid time (yaw is unwrapped per topic first, so a
turn through ±π interpolates the short way and the column stays continuous, as simulated theta is).

Leadership comes from the `lead` events: from each one until the next, its agent leads (mode
`lead`) and the other follows (`follow`); before the first, no agent leads. The run-level force
and joint torque (`F`, `T_f`) are the follower's wrench (force.x, torque.z). The controller's
internals (F_d, ρ_f, ρ_τ, C_ML), the rod geometry (L, φ_l, φ_f) and the commanded (u, r) are not
in a log: they are listed as unrecorded, as are the wrench fields without a wrench topic, the
leadership without lead events, and the events without an events topic. The header's
`position_tolerance` bounds the error resampling can add to a position (`position_tolerance`):
the validity check widens each region by it.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from ltlcraft.errors import TraceError
from ltlcraft.mission.model import Mission
from ltlcraft.ros.bag import RawLog, Series, read_log
from ltlcraft.ros.topics import TopicMap
from ltlcraft.trace import (
    AGENT_FIELDS,
    MODES,
    RUN_FIELDS,
    Columns,
    Lead,
    Trace,
    TraceEnd,
    TraceHeader,
)
from ltlcraft.vocab import EndReason, Mode

# Columns no robot log holds: controller internals, the rod geometry, the commanded inputs.
NEVER_RECORDED_RUN = ("L", "phi_f", "phi_l", "F_d", "rho_f", "rho_tau", "c_ml")
NEVER_RECORDED_AGENT = ("u", "r")
WRENCH_FIELDS = ("F", "lateral", "T")  # per-agent columns from force.x, force.y, torque.z


def log_trace(path: str | Path, topics: TopicMap, mission: Mission) -> Trace:
    """Read the log at `path` through `topics` and build the trace the verifier checks."""
    return trace_from_log(read_log(path, topics), mission, Path(path))


def grid(series: list[Series], rate: float, log: str) -> np.ndarray:
    """The uniform time base at `rate` over the span every series covers."""
    t0 = max(float(s.t[0]) for s in series)
    t1 = min(float(s.t[-1]) for s in series)
    if t1 < t0:
        first = max(series, key=lambda s: s.t[0])
        last = min(series, key=lambda s: s.t[-1])
        raise TraceError(f"{log}: the topics do not overlap in time: {last.topic} ends at {t1:.3f} s, "
                         f"before {first.topic} starts at {t0:.3f} s")
    n = math.floor((t1 - t0) * rate + 1e-9) + 1
    return t0 + np.arange(n) / rate


def resample(s: Series, t: np.ndarray, angle: int | None = None) -> np.ndarray:
    """The series' values at times `t` by linear interpolation; column `angle` unwrapped first."""
    values = s.values.copy()
    if angle is not None:
        values[:, angle] = np.unwrap(values[:, angle])
    return np.column_stack([np.interp(t, s.t, values[:, j]) for j in range(values.shape[1])])


def position_tolerance(poses: list[Series], t: np.ndarray, speed: float) -> float:
    """How far a resampled position can be from the true one: at time s between pose messages at a
    and b, a robot driving at most `speed` is within speed·(s − a) of p(a) and speed·(b − s) of
    p(b), so within 2·speed·(b − a)·w(1 − w) ≤ speed·(b − a)/2 of the interpolated point
    (w = (s − a)/(b − a)): the longest gap between messages within the grid's span bounds it."""
    gap = 0.0
    for s in poses:
        lo, hi = np.searchsorted(s.t, t[0], "right") - 1, np.searchsorted(s.t, t[-1], "left") + 1
        inside = s.t[max(lo, 0):hi]
        if len(inside) > 1:
            gap = max(gap, float(np.diff(inside).max()))
    return speed * gap / 2


def trace_from_log(raw: RawLog, mission: Mission, log: Path) -> Trace:
    """The trace model of a read log (see the module docstring for what each column holds)."""
    names = tuple(a.name for a in mission.agents)
    rate = mission.simulation.sample_rate
    t = grid([*raw.poses.values(), *raw.wrenches.values()], rate, str(log))
    n, m = len(t), len(names)
    # (and "start": a log's clock and first poses need not be the mission's start, a recorder may begin late)
    unrecorded = {*NEVER_RECORDED_RUN, "start"} | {f"{a}.{f}" for a in names for f in NEVER_RECORDED_AGENT}

    agent = np.full((n, m, len(AGENT_FIELDS)), np.nan)
    for j, name in enumerate(names):
        pose = resample(raw.poses[name], t, angle=2)
        for k, field in enumerate(("x", "y", "theta")):
            agent[:, j, AGENT_FIELDS.index(field)] = pose[:, k]
        if name in raw.wrenches:
            wrench = resample(raw.wrenches[name], t)
            for k, field in enumerate(WRENCH_FIELDS):
                agent[:, j, AGENT_FIELDS.index(field)] = wrench[:, k]
        else:
            unrecorded |= {f"{name}.{f}" for f in WRENCH_FIELDS}

    events = raw.events or ()
    leads = [e for e in events if isinstance(e, Lead)]
    lead_t = np.array([e.t for e in leads], dtype=float)
    lead_who = np.array([names.index(e.agent) for e in leads], dtype=np.int64)
    at = np.searchsorted(lead_t, t, "right") - 1
    leader = np.where(at >= 0, lead_who[np.maximum(at, 0)] if len(leads) else -1, -1)
    mode = np.full((n, m), -1, dtype=np.int64)
    known = leader >= 0
    for j in range(m):
        mode[known, j] = np.where(leader[known] == j, MODES.index(Mode.LEAD), MODES.index(Mode.FOLLOW))
    if not leads:
        unrecorded |= {"leader", "mode"}
    if raw.events is None:
        unrecorded.add("events")

    run = np.full((n, len(RUN_FIELDS)), np.nan)
    if leads and len(raw.wrenches) == m and m == 2:
        follower = np.where(known, 1 - leader, 0)
        rows = np.arange(n)
        for field, source in (("F", "F"), ("T_f", "T")):
            col = agent[rows, follower, AGENT_FIELDS.index(source)]
            run[:, RUN_FIELDS.index(field)] = np.where(known, col, np.nan)
    else:
        unrecorded |= {"F", "T_f"}

    columns = Columns(agents=names, t=t, leader=leader.astype(np.int64), mode=mode, run=run, agent=agent)
    tol = position_tolerance(list(raw.poses.values()), t, max(a.robot.max_speed for a in mission.agents))
    header = _header(raw, mission, rate, log)
    header = dataclasses.replace(header, unrecorded=frozenset(unrecorded), position_tolerance=tol)
    return Trace(log, header, columns, events, TraceEnd(EndReason.LOG_END, n, len(events)))


def _header(raw: RawLog, mission: Mission, rate: float, log: Path) -> TraceHeader:
    """The trace header of a log: the one a run exported by ltlcraft carries (its mission, so the
    spec is compared with it, and its plans), else the spec's mission with no plans."""
    if raw.header is None:
        return TraceHeader(mission, {}, seed=0, dt=1.0 / rate, sample_rate=rate, backend="log")
    try:
        return TraceHeader.from_json(raw.header)
    except TraceError as err:
        raise TraceError(f"{log}: topic /ltlcraft/header: {err}") from None
