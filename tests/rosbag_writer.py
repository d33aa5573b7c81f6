"""Test helper: write robot logs with the `rosbags` library itself (independently of
`ltlcraft.ros.export`), as a lab's recorder would: rosbag2 with MCAP or SQLite storage, a single
.mcap file, or a ROS 1 .bag; poses as PoseStamped or Odometry, wrenches, events as JSON Strings."""
from __future__ import annotations

import json
import math
import shutil
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Message:
    """One message: `kind` pose | odom | wrench | event | raw; `stamp` the header stamp; the log
    (receive) time is stamp + latency."""

    topic: str
    kind: str
    stamp: float
    values: Any
    latency: float = 0.004


def _time(store: Any, t: float) -> Any:
    sec = math.floor(t)
    return store.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=min(round((t - sec) * 1e9), 999_999_999))


def _header(store: Any, t: float, ros1: bool) -> Any:
    h = store.types["std_msgs/msg/Header"]
    return h(seq=0, stamp=_time(store, t), frame_id="map") if ros1 else h(stamp=_time(store, t), frame_id="map")


def _pose(store: Any, x: float, y: float, yaw: float) -> Any:
    T = store.types
    q = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))
    return T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0), orientation=q)


def _build(store: Any, m: Message, ros1: bool) -> tuple[str, Any]:
    T = store.types
    if m.kind == "pose":
        return "geometry_msgs/msg/PoseStamped", T["geometry_msgs/msg/PoseStamped"](
            header=_header(store, m.stamp, ros1), pose=_pose(store, *m.values))
    if m.kind == "odom":
        v = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
        cov = np.zeros(36)
        return "nav_msgs/msg/Odometry", T["nav_msgs/msg/Odometry"](
            header=_header(store, m.stamp, ros1), child_frame_id="base_link",
            pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=_pose(store, *m.values), covariance=cov),
            twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=T["geometry_msgs/msg/Twist"](linear=v, angular=v),
                                                             covariance=cov))
    if m.kind == "wrench":
        fx, fy, tz = m.values
        vec = T["geometry_msgs/msg/Vector3"]
        return "geometry_msgs/msg/WrenchStamped", T["geometry_msgs/msg/WrenchStamped"](
            header=_header(store, m.stamp, ros1),
            wrench=T["geometry_msgs/msg/Wrench"](force=vec(x=fx, y=fy, z=0.0), torque=vec(x=0.0, y=0.0, z=tz)))
    text = m.values if m.kind == "raw" else json.dumps(m.values)
    return "std_msgs/msg/String", T["std_msgs/msg/String"](data=text)


def write_bag(path: Path, messages: Iterable[Message], storage: str = "mcap") -> Path:
    """Write `messages` (in receive-time order) as `storage`: mcap | sqlite (rosbag2 folders),
    mcap-file (the folder's single .mcap, moved to `path`), ros1 (a .bag at `path`)."""
    from rosbags.typesys import Stores, get_typestore

    ros1 = storage == "ros1"
    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    ordered = sorted(messages, key=lambda m: m.stamp + m.latency)
    if ros1:
        from rosbags.rosbag1 import Writer as Writer1

        writer: Any = Writer1(path)
    else:
        from rosbags.rosbag2 import StoragePlugin, Writer

        plugin = StoragePlugin.SQLITE3 if storage == "sqlite" else StoragePlugin.MCAP
        folder = path.with_name(path.name + ".d") if storage == "mcap-file" else path
        writer = Writer(folder, version=9, storage_plugin=plugin)
    with writer:
        connections: dict[str, Any] = {}
        for m in ordered:
            msgtype, msg = _build(store, m, ros1)
            if m.topic not in connections:
                connections[m.topic] = writer.add_connection(m.topic, msgtype, typestore=store)
            raw = store.serialize_ros1(msg, msgtype) if ros1 else store.serialize_cdr(msg, msgtype)
            writer.write(connections[m.topic], round((m.stamp + m.latency) * 1e9), raw)
    if storage == "mcap-file":
        next(folder.glob("*.mcap")).rename(path)
        shutil.rmtree(folder)
    return path
