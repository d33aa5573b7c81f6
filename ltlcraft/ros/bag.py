"""Read the topics a topic map names from a robot log, through `rosbags` (pure Python, no ROS):
a rosbag2 folder (MCAP or SQLite storage), a single .mcap file, or a ROS 1 .bag.

Each pose and wrench topic becomes a time series, the events topic a list of event records; every
problem with the log (unreadable or truncated, a topic missing or of the wrong type, a message that
does not decode, a clock going backwards, an event that is not JSON) is a TraceError naming the
log, the topic, the message index (from 1, per topic) and its time.
"""
from __future__ import annotations

import json
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ltlcraft.errors import TraceError
from ltlcraft.ros import require_rosbags
from ltlcraft.ros.topics import TopicMap
from ltlcraft.trace import Event, event_from_json
from ltlcraft.vocab import EventKind

# A run exported by ltlcraft carries its trace header (mission, plans) here, as one JSON String.
HEADER_TOPIC = "/ltlcraft/header"


@dataclass(frozen=True, slots=True)
class Series:
    """One numeric topic: times (s, non-decreasing) and one row of values per message."""

    topic: str
    t: np.ndarray
    values: np.ndarray


@dataclass(frozen=True, slots=True)
class RawLog:
    """What a log holds for the verifier: per agent its pose series (x, y, yaw) and wrench series
    (axial force.x, lateral force.y, torque.z) if mapped, the events (None: no events topic
    mapped), and the header record of a run ltlcraft exported."""

    poses: dict[str, Series]
    wrenches: dict[str, Series]
    events: tuple[Event, ...] | None
    header: dict[str, Any] | None


def yaw(qx: float, qy: float, qz: float, qw: float) -> float:
    """The rotation about z of a unit quaternion (ROS order x, y, z, w)."""
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


def _stamp(msg: Any) -> float:
    stamp = msg.header.stamp
    return stamp.sec + stamp.nanosec * 1e-9


def _pose_row(msg: Any) -> tuple[float, float, float]:
    pose = msg.pose.pose if hasattr(msg, "twist") else msg.pose  # Odometry wraps a PoseWithCovariance
    p, q = pose.position, pose.orientation
    return p.x, p.y, yaw(q.x, q.y, q.z, q.w)


def _wrench_row(msg: Any) -> tuple[float, float, float]:
    f, tq = msg.wrench.force, msg.wrench.torque
    return f.x, f.y, tq.z


def read_log(path: str | Path, topics: TopicMap) -> RawLog:
    """Read the mapped topics of the log at `path` (see the module docstring for its kinds)."""
    require_rosbags()
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    log = Path(path)
    if not log.exists():
        raise TraceError(f"{log}: no such log (a rosbag2 folder, a .mcap file or a ROS 1 .bag)")
    store = get_typestore(Stores.ROS1_NOETIC if log.suffix == ".bag" else Stores.ROS2_HUMBLE)
    wanted = topics.topics()
    try:
        reader = AnyReader([log], default_typestore=store)
        reader.open()
    except Exception as err:  # noqa: BLE001 - rosbags raises many kinds on a damaged or foreign file
        raise TraceError(f"{log}: unreadable log ({err}); expected a complete rosbag2 folder, .mcap "
                         "or ROS 1 .bag (a recording cut short has no index or footer)") from None
    try:
        present = {c.topic: c.msgtype for c in reader.connections}
        for topic, (role, agent, types) in wanted.items():
            what = f"{agent}'s {role}" if agent else role
            if topic not in present:
                listed = ", ".join(sorted(present)) or "none"
                raise TraceError(f"{log}: topic {topic} ({what} in {topics.source}) is not in the log; "
                                 f"its topics: {listed}")
            if present[topic] not in types:
                raise TraceError(f"{log}: topic {topic} ({what}) has message type {present[topic]}, "
                                 f"expected {' or '.join(types)}")
        read = set(wanted)
        if present.get(HEADER_TOPIC) == "std_msgs/msg/String":
            read.add(HEADER_TOPIC)
        rows: dict[str, list[tuple[float, ...]]] = {t: [] for t in wanted}
        times: dict[str, list[float]] = {t: [] for t in wanted}
        events: list[Event] = []
        header = None
        agents = {name for name, _ in topics.agents}
        for topic, index, t, msg in _messages(reader, log, read, topics.time):
            where = f"{log}: topic {topic} message {index} (t = {t:.3f} s)"
            if topic == HEADER_TOPIC:
                header = _json(msg.data, where, "the ltlcraft header")
                continue
            role = wanted[topic][0]
            if role == "events":
                event = _event(msg.data, where, t, topics.time, agents)
                t = event.t
                where = f"{log}: topic {topic} message {index} (t = {t:.3f} s)"
                events.append(event)
            else:
                rows[topic].append(_pose_row(msg) if role == "pose" else _wrench_row(msg))
            if times[topic] and t < times[topic][-1]:
                raise TraceError(f"{where}: the clock goes backwards ({t:.6f} s after {times[topic][-1]:.6f} s)")
            times[topic].append(t)
    finally:
        reader.close()
    series = {topic: Series(topic, np.asarray(times[topic], dtype=float),
                            np.asarray(rows[topic], dtype=float).reshape(-1, 3))
              for topic, (role, _, _) in wanted.items() if role != "events"}
    for s in series.values():
        if not len(s.t):
            raise TraceError(f"{log}: topic {s.topic} has no messages")
        if not np.isfinite(s.values).all():
            i = int(np.flatnonzero(~np.isfinite(s.values).all(axis=1))[0])
            raise TraceError(f"{log}: topic {s.topic} message {i + 1} (t = {s.t[i]:.3f} s): "
                             "a value is not a finite number")
    poses = {name: series[a.pose] for name, a in topics.agents}
    wrenches = {name: series[a.wrench] for name, a in topics.agents if a.wrench is not None}
    return RawLog(poses, wrenches, tuple(events) if topics.events is not None else None, header)


def _messages(reader: Any, log: Path, topics: set[str], clock: str) -> Iterator[tuple[str, int, float, Any]]:
    """(topic, index from 1, time, message) of the wanted topics in log order; time is the header
    stamp (`header` clock, for messages that have one) or the receive time (`log`)."""
    connections = [c for c in reader.connections if c.topic in topics]
    counts = dict.fromkeys(topics, 0)
    stream = reader.messages(connections=connections)
    last = "the start of the log"
    while True:
        try:
            connection, received, raw = next(stream)
        except StopIteration:
            return
        except Exception as err:  # noqa: BLE001 - a damaged chunk surfaces as any of rosbags' errors
            raise TraceError(f"{log}: unreadable log after {last} ({err}); the file is damaged or cut short") from None
        topic = connection.topic
        counts[topic] += 1
        t = received * 1e-9
        try:
            msg = reader.deserialize(raw, connection.msgtype)
        except Exception as err:  # noqa: BLE001 - as above: the message bytes are not its type's
            raise TraceError(f"{log}: topic {topic} message {counts[topic]} (t = {t:.3f} s): does not "
                             f"decode as {connection.msgtype} ({err})") from None
        if clock == "header" and hasattr(msg, "header"):
            t = _stamp(msg)
        last = f"topic {topic} message {counts[topic]} (t = {t:.3f} s)"
        yield topic, counts[topic], t, msg


def _json(text: str, where: str, what: str) -> dict[str, Any]:
    try:
        data = json.loads(text)
    except (json.JSONDecodeError, RecursionError, ValueError) as err:
        raise TraceError(f"{where}: {what} is not JSON ({err})") from None
    if not isinstance(data, dict):
        raise TraceError(f"{where}: {what} is not a JSON object")
    return data


def _event(text: str, where: str, received: float, clock: str, agents: set[str]) -> Event:
    """One typed event, as in a trace; its time is its own `t` (header clock) or the receive time."""
    event = _json(text, where, "the event")
    kind = event.get("event")
    if kind not in set(EventKind):
        raise TraceError(f"{where}: unknown event kind {json.dumps(kind)} (expected one of "
                         f"{', '.join(sorted(EventKind))})")
    if event.get("agent") not in agents:
        raise TraceError(f"{where}: the event names agent {json.dumps(event.get('agent'))}, not one of "
                         f"the mission's {sorted(agents)}")
    if clock == "header":
        t = event.get("t")
        if not isinstance(t, (int, float)) or isinstance(t, bool) or not math.isfinite(t):
            raise TraceError(f"{where}: the event has no finite number 't' (with `time: header` an "
                             "event's time is its own 't', on the poses' clock)")
        event["t"] = float(t)
    else:
        event["t"] = received
    try:
        return event_from_json(event)
    except ValueError as err:
        raise TraceError(f"{where}: the {kind} event {err}") from None
