"""The topic map (YAML, version 1): which topics of a robot log hold each agent's pose and wrench
and the mission's events, and which clock stamps them. Validated against the mission with
file:line:col errors by the shared YAML walker; `topic_map_schema()` is its JSON Schema.

    version: 1
    time: header            # header stamps (default), or `log`: the bag's receive time
    agents:
      A: {pose: /A/pose, wrench: /A/ft}    # wrench optional
      G: {pose: /G/pose, wrench: /G/ft}
    events: /mission/events # optional: std_msgs/msg/String, one JSON event per message
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from ltlcraft.errors import SpecError
from ltlcraft.mission.model import Mission
from ltlcraft.yamlnodes import NodeReader, read_text

VERSION = 1
TIME_SOURCES = ("header", "log")
POSE_TYPES = ("geometry_msgs/msg/PoseStamped", "nav_msgs/msg/Odometry")
WRENCH_TYPES = ("geometry_msgs/msg/WrenchStamped",)
EVENT_TYPES = ("std_msgs/msg/String",)
_TOP_KEYS = ("version", "time", "agents", "events")
_AGENT_KEYS = ("pose", "wrench")


@dataclass(frozen=True, slots=True)
class AgentTopics:
    """One agent's topics: its pose (required) and its force/torque sensor (optional)."""

    pose: str
    wrench: str | None = None


@dataclass(frozen=True, slots=True)
class TopicMap:
    """Where a log holds what the verifier needs; `agents` in the mission's order."""

    agents: tuple[tuple[str, AgentTopics], ...]
    events: str | None = None
    time: str = "header"
    source: str = ""

    def topics(self) -> dict[str, tuple[str, str, tuple[str, ...]]]:
        """topic -> (role, agent or "", accepted message types), for every topic named."""
        out: dict[str, tuple[str, str, tuple[str, ...]]] = {}
        for name, t in self.agents:
            out[t.pose] = ("pose", name, POSE_TYPES)
            if t.wrench is not None:
                out[t.wrench] = ("wrench", name, WRENCH_TYPES)
        if self.events is not None:
            out[self.events] = ("events", "", EVENT_TYPES)
        return out


def load_topic_map(path: str | Path, mission: Mission) -> TopicMap:
    """Read and validate a topic map for `mission` (its agents exactly); SpecError names
    file:line:column on bad input."""
    path = Path(path)
    return _Reader(str(path), read_text(path, "a topic map")).topic_map(mission)


class _Reader(NodeReader):
    def topic_map(self, mission: Mission) -> TopicMap:
        root = self.compose("a topic map")
        if root is None:
            raise SpecError(f"{self.source}: empty file; a topic map needs at least 'agents'")
        top = self.mapping(root, "", _TOP_KEYS, required=("agents",),
                           what="a topic map (a mapping with 'agents')")
        if "version" in top:
            version = self.number(top["version"][1], "version", integer=True)
            if version != VERSION:
                self.fail(top["version"][1], "version",
                          f"unsupported topic map version {version}; this ltlcraft reads version {VERSION}")
        time = "header"
        if "time" in top:
            time = self.string(top["time"][1], "time", "`header` or `log`")
            if time not in TIME_SOURCES:
                self.fail(top["time"][1], "time", f"expected `header` or `log`, got {time!r}")
        seen: dict[str, str] = {}
        agents_node = top["agents"][1]
        entries = self.mapping(agents_node, "agents", None, what="a mapping of agent names to their topics")
        names = [a.name for a in mission.agents]
        for name, (knode, _) in entries.items():
            if name not in names:
                self.fail(knode, f"agents.{name}", f"no agent {name!r} in the mission ({', '.join(names)})")
        for name in names:
            if name not in entries:
                self.fail(agents_node, "agents", f"missing agent '{name}' of the mission")
        agents = []
        for name in names:
            path = f"agents.{name}"
            fields = self.mapping(entries[name][1], path, _AGENT_KEYS, required=("pose",))
            pose = self.topic(fields["pose"][1], f"{path}.pose", seen)
            wrench = self.topic(fields["wrench"][1], f"{path}.wrench", seen) if "wrench" in fields else None
            agents.append((name, AgentTopics(pose, wrench)))
        events = self.topic(top["events"][1], "events", seen) if "events" in top else None
        return TopicMap(tuple(agents), events, time, self.source)

    def topic(self, node: yaml.Node, path: str, seen: dict[str, str]) -> str:
        """A topic name (`/` then a name), used for one role only."""
        name = self.string(node, path, "a topic name such as /A/pose")
        if not name.startswith("/") or any(c.isspace() for c in name):
            self.fail(node, path, f"expected a topic name such as /A/pose, got {name!r}")
        if name in seen:
            self.fail(node, path, f"topic {name} is already the {seen[name]}")
        seen[name] = path
        return name


def topic_map_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a topic map."""
    topic = {"type": "string", "pattern": r"^/\S*$"}
    agent = {"type": "object", "required": ["pose"], "additionalProperties": False, "properties": {
        "pose": {**topic, "description": f"{' or '.join(POSE_TYPES)} (yaw from the quaternion)"},
        "wrench": {**topic, "description": f"{WRENCH_TYPES[0]}: force.x axial force F, force.y lateral, "
                   "torque.z joint torque; without it the force checks are not checked"},
    }}
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "https://ltlcraft.invalid/topics-v1.schema.json",
        "title": "ltlcraft topic map of a robot log, version 1",
        "type": "object", "required": ["agents"], "additionalProperties": False,
        "properties": {
            "version": {"const": 1, "default": 1},
            "time": {"enum": list(TIME_SOURCES), "default": "header",
                     "description": "header stamps, or the log's receive time for every message"},
            "agents": {"type": "object", "additionalProperties": agent,
                       "description": "exactly the mission's agents, each with its topics"},
            "events": {**topic, "description": f"{EVENT_TYPES[0]}, each message one JSON event as in a "
                       "trace ({\"t\", \"event\", \"agent\", ...}); without it the event checks are not checked"},
        },
    }
