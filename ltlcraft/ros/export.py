"""Write a trace as a rosbag2-compatible MCAP file, viewable in Foxglove and verifiable again.

Topics (agent names from the mission): `/ID/pose` (geometry_msgs/msg/PoseStamped, frame `map`),
`/ID/ft` (geometry_msgs/msg/WrenchStamped: force.x the axial force the robot senses, force.y the
lateral force, torque.z the joint torque), `/mission/events` (std_msgs/msg/String, one JSON event
per message, as in the trace), `/ltlcraft/header` (the trace header as JSON: the mission and the
plans, so a verifier of the log judges on the same plans), and `/ltlcraft/scene`
(visualization_msgs/msg/MarkerArray at SCENE_RATE: the arena, the regions with their services,
both robots and the rod), which Foxglove's 3D panel shows. Header stamps and receive times are the
trace's times. `topic_map_text` is the topic map that reads the file back.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ltlcraft.errors import LtlcraftError
from ltlcraft.fsutil import write_atomic
from ltlcraft.mission.model import Mission
from ltlcraft.ros import require_rosbags
from ltlcraft.ros.bag import HEADER_TOPIC
from ltlcraft.trace import AGENT_FIELDS, Trace, event_record, read_trace

SCENE_TOPIC = "/ltlcraft/scene"
EVENTS_TOPIC = "/mission/events"
SCENE_RATE = 10.0  # Hz
FRAME = "map"
# Marker colours (r, g, b): one per agent in mission order, the rod, the regions, the arena.
AGENT_COLOURS = ((0.12, 0.47, 0.71), (1.0, 0.5, 0.05))
ROD, REGION, ARENA = (0.3, 0.3, 0.3), (0.17, 0.63, 0.17), (0.1, 0.1, 0.1)
ROBOT_SIZE = (0.3, 0.2, 0.1)  # m: a box per robot, long side along its heading


def pose_topic(agent: str) -> str:
    return f"/{agent}/pose"


def wrench_topic(agent: str) -> str:
    return f"/{agent}/ft"


def topic_map_text(mission: Mission) -> str:
    """The topic map (YAML) of an exported run."""
    lines = ["version: 1", "time: header", "agents:"]
    for a in mission.agents:
        lines.append(f"  {a.name}: {{pose: {pose_topic(a.name)}, wrench: {wrench_topic(a.name)}}}")
    lines.append(f"events: {EVENTS_TOPIC}")
    return "\n".join(lines) + "\n"


class _Messages:
    """Builds the messages of one typestore (rosbags classes need every field)."""

    def __init__(self, store: Any) -> None:
        self.store = store
        self.T = store.types

    def stamp(self, t: float) -> Any:
        sec = math.floor(t)
        return self.T["builtin_interfaces/msg/Time"](sec=sec, nanosec=min(round((t - sec) * 1e9), 999_999_999))

    def header(self, t: float) -> Any:
        return self.T["std_msgs/msg/Header"](stamp=self.stamp(t), frame_id=FRAME)

    def point(self, x: float, y: float, z: float = 0.0) -> Any:
        return self.T["geometry_msgs/msg/Point"](x=x, y=y, z=z)

    def pose(self, x: float, y: float, theta: float, z: float = 0.0) -> Any:
        q = self.T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(theta / 2), w=math.cos(theta / 2))
        return self.T["geometry_msgs/msg/Pose"](position=self.point(x, y, z), orientation=q)

    def pose_stamped(self, t: float, x: float, y: float, theta: float) -> Any:
        return self.T["geometry_msgs/msg/PoseStamped"](header=self.header(t), pose=self.pose(x, y, theta))

    def wrench(self, t: float, axial: float, lateral: float, torque: float) -> Any:
        v = self.T["geometry_msgs/msg/Vector3"]
        w = self.T["geometry_msgs/msg/Wrench"](force=v(x=axial, y=lateral, z=0.0), torque=v(x=0.0, y=0.0, z=torque))
        return self.T["geometry_msgs/msg/WrenchStamped"](header=self.header(t), wrench=w)

    def string(self, text: str) -> Any:
        return self.T["std_msgs/msg/String"](data=text)

    def marker(self, t: float, ns: str, ident: int, kind: str, *, pose: Any = None,
               scale: tuple[float, float, float] = (1.0, 1.0, 1.0), rgb: tuple[float, float, float] = ARENA,
               alpha: float = 1.0, points: tuple[Any, ...] = (), text: str = "") -> Any:
        mk = self.T["visualization_msgs/msg/Marker"]
        return mk(
            header=self.header(t), ns=ns, id=ident, type=getattr(mk, kind), action=mk.ADD,
            pose=pose if pose is not None else self.pose(0.0, 0.0, 0.0),
            scale=self.T["geometry_msgs/msg/Vector3"](x=scale[0], y=scale[1], z=scale[2]),
            color=self.T["std_msgs/msg/ColorRGBA"](r=rgb[0], g=rgb[1], b=rgb[2], a=alpha),
            lifetime=self.T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0), frame_locked=False,
            points=list(points), colors=[], texture_resource="",
            texture=self.T["sensor_msgs/msg/CompressedImage"](header=self.header(t), format="",
                                                              data=np.zeros(0, dtype=np.uint8)),
            uv_coordinates=[], text=text, mesh_resource="",
            mesh_file=self.T["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(0, dtype=np.uint8)),
            mesh_use_embedded_materials=False)


def _static_scene(msgs: _Messages, mission: Mission, t: float) -> list[Any]:
    """The markers that never move: the arena and the regions labelled with their services."""
    (x0, y0), (x1, y1) = mission.workspace.bounds
    corners = [msgs.point(x, y) for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0))]
    markers = [msgs.marker(t, "arena", 0, "LINE_STRIP", scale=(0.02, 0.0, 0.0), points=tuple(corners))]
    services: dict[str, list[str]] = {}
    for a in mission.agents:
        for region, names in a.services:
            services.setdefault(region, []).extend(names)
    for i, r in enumerate(mission.regions):
        cx, cy = r.center
        markers.append(msgs.marker(t, "regions", i, "CYLINDER", pose=msgs.pose(cx, cy, 0.0, -0.005),
                                   scale=(2 * r.radius, 2 * r.radius, 0.01), rgb=REGION, alpha=0.4))
        label = f"{r.name}: {', '.join(services.get(r.name, ())) or '-'}"
        markers.append(msgs.marker(t, "labels", i, "TEXT_VIEW_FACING", pose=msgs.pose(cx, cy + r.radius + 0.1, 0.0),
                                   scale=(0.0, 0.0, 0.12), text=label))
    return markers


def _scene(msgs: _Messages, mission: Mission, static: list[Any], t: float,
           poses: list[tuple[float, float, float]]) -> Any:
    """The whole scene at time t: the static markers, then both robots and the rod."""
    markers = list(static)
    for j, (a, (x, y, th)) in enumerate(zip(mission.agents, poses, strict=True)):
        rgb = AGENT_COLOURS[j % len(AGENT_COLOURS)]
        markers.append(msgs.marker(t, "robots", j, "CUBE", pose=msgs.pose(x, y, th, ROBOT_SIZE[2] / 2),
                                   scale=ROBOT_SIZE, rgb=rgb))
        markers.append(msgs.marker(t, "names", j, "TEXT_VIEW_FACING", pose=msgs.pose(x, y, 0.0, 0.3),
                                   scale=(0.0, 0.0, 0.12), rgb=rgb, text=a.name))
    rod = tuple(msgs.point(x, y, ROBOT_SIZE[2]) for x, y, _ in poses)
    markers.append(msgs.marker(t, "rod", 0, "LINE_LIST", scale=(0.03, 0.0, 0.0), rgb=ROD, points=rod))
    return msgs.T["visualization_msgs/msg/MarkerArray"](markers=markers)


def _stream(trace: Trace, mission: Mission, msgs: _Messages) -> Iterator[tuple[str, str, float, Any]]:
    """(topic, message type, time, message) for the whole run, in time order per topic."""
    c = trace.columns
    header = json.dumps(trace.header.to_json())
    yield HEADER_TOPIC, "std_msgs/msg/String", float(c.t[0]), msgs.string(header)
    col = {name: AGENT_FIELDS.index(name) for name in AGENT_FIELDS}
    every = max(1, round(len(c) / max(1e-9, (c.t[-1] - c.t[0])) / SCENE_RATE)) if len(c) > 1 else 1
    events = [event_record(e) for e in trace.events]  # in time order, as the trace holds them
    static = _static_scene(msgs, mission, float(c.t[0]))
    k = 0
    for i, t in enumerate(c.t.tolist()):
        while k < len(events) and events[k]["t"] <= t:
            yield EVENTS_TOPIC, "std_msgs/msg/String", events[k]["t"], msgs.string(json.dumps(events[k]))
            k += 1
        row = c.agent[i].tolist()
        poses = [(r[col["x"]], r[col["y"]], r[col["theta"]]) for r in row]
        for a, r, p in zip(c.agents, row, poses, strict=True):
            yield pose_topic(a), "geometry_msgs/msg/PoseStamped", t, msgs.pose_stamped(t, *p)
            yield (wrench_topic(a), "geometry_msgs/msg/WrenchStamped", t,
                   msgs.wrench(t, r[col["F"]], r[col["lateral"]], r[col["T"]]))
        if i % every == 0:
            by_name = dict(zip(c.agents, poses, strict=True))
            yield SCENE_TOPIC, "visualization_msgs/msg/MarkerArray", t, _scene(
                msgs, mission, static, t, [by_name[a.name] for a in mission.agents])
    for e in events[k:]:
        yield EVENTS_TOPIC, "std_msgs/msg/String", e["t"], msgs.string(json.dumps(e))


def export_mcap(trace: Trace, mission: Mission, out: str | os.PathLike[str]) -> Path:
    """Write `trace` (of `mission`) to `out` as MCAP, atomically (complete or absent)."""
    require_rosbags()
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    target = Path(out)
    store = get_typestore(Stores.ROS2_HUMBLE)
    msgs = _Messages(store)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        work = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    except OSError as err:
        raise LtlcraftError(f"{target}: cannot write ({err.strerror or err})") from None
    try:
        bag = work / "bag"
        with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
            connections: dict[str, Any] = {}
            for topic, msgtype, t, msg in _stream(trace, mission, msgs):
                if topic not in connections:
                    connections[topic] = writer.add_connection(topic, msgtype, typestore=store)
                writer.write(connections[topic], round(t * 1e9), store.serialize_cdr(msg, msgtype))
        os.replace(next(bag.glob("*.mcap")), target)
    except OSError as err:
        raise LtlcraftError(f"{target}: cannot write ({err.strerror or err})") from None
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return target


def export_trace(trace_path: str | os.PathLike[str], out: str | os.PathLike[str]) -> tuple[Path, Path]:
    """Read a trace file and `export_run` it."""
    return export_run(read_trace(trace_path), out)


def export_run(trace: Trace, out: str | os.PathLike[str]) -> tuple[Path, Path]:
    """Write `trace` as MCAP at `out` plus its topic map beside it (`OUT.topics.yaml`); returns
    both paths."""
    mission = trace.header.mission
    target = Path(out)
    mcap = export_mcap(trace, mission, target)
    topics = write_atomic(target.with_name(target.name.removesuffix(".mcap") + ".topics.yaml"),
                          topic_map_text(mission))
    return mcap, topics


