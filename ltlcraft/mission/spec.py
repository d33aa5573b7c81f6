"""Load a mission file (YAML, format version 1) into the frozen `Mission` of `model.py`.

The YAML is composed with PyYAML (`yaml.compose`) so every node keeps its line/column; the walker
of `ltlcraft.yamlnodes` checks each node and raises `SpecError("file:line:col: yaml.path: what was
expected")`.
Sections other than `regions` and `agents` default to the model's values and may be partial.
The walker checks shape (types, keys, lengths, formula syntax); the rules on values are
`ltlcraft.mission.validate`'s, located here through the node each dotted path was read from.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from ltlcraft.errors import FormulaSyntaxError, SpecError
from ltlcraft.logic.formula import Formula
from ltlcraft.logic.parse import parse
from ltlcraft.mission.model import (
    Agent,
    Gains,
    Mission,
    ObjectParams,
    Obstacle,
    Planner,
    ProtocolParams,
    Region,
    RobotLimits,
    SimSettings,
    Tolerances,
    Transition,
    Workspace,
)
from ltlcraft.mission.validate import VERSION, bound_text, problems
from ltlcraft.yamlnodes import NodeReader, read_text

_TOP_KEYS = ("version", "name", "workspace", "regions", "obstacles", "transitions", "object", "robot", "agents",
             "protocol", "planner", "simulation", "controllers", "verify")
_SHAPES = ("polygon", "box", "circle")
_AGENT_KEYS = ("start", "leader", "services", "goal", "robot")


@dataclass(frozen=True, slots=True)
class LoadedSpec:
    """A validated mission and the warnings (plain messages) found while loading it."""

    mission: Mission
    warnings: tuple[str, ...]


def load_mission(path: str | Path) -> Mission:
    """Read and validate a mission file; raises `SpecError` naming file:line:column on bad input."""
    return load_spec(path).mission


def load_spec(path: str | Path) -> LoadedSpec:
    """Like `load_mission`, also returning warnings (overlapping regions) for the CLI to print."""
    path = Path(path)
    text = read_text(path, "a mission file")
    return _Reader(str(path), text).mission()


def located(mission: Mission, path: str) -> str:
    """Where a dotted path of a loaded mission's file is, for a message about the mission found
    after loading (a plan step the pair cannot drive): "file:line:col" of the node it was read from
    (the file read again), the source alone when the file no longer reads as that mission, the
    mission's name when it has no file."""
    if not mission.source:
        return mission.name
    try:
        reader = _Reader(mission.source, read_text(Path(mission.source), "a mission file"))
        if reader.mission().mission != mission:
            return mission.source
    except SpecError:
        return mission.source
    return reader.where(reader.locate(path))


class _Reader(NodeReader):
    """Walks the composed YAML of a mission file, building model objects and raising located errors."""

    def __init__(self, source: str, text: str) -> None:
        super().__init__(source, text)
        self.warnings: list[str] = []

    def section(self, entries: dict[str, tuple[yaml.Node, yaml.Node]], key: str, cls: type) -> Any:
        """A defaulted dataclass section given partially or not at all (`simulation: {seed: 3}`)."""
        if key not in entries:
            return cls()
        return self.fields(entries[key][1], key, cls)

    def fields(self, node: yaml.Node, path: str, cls: type, default: Any = None) -> Any:
        """Override the numeric fields of dataclass `cls` (int fields take integers only), starting
        from `default` (the class's defaults when None)."""
        names = tuple(f.name for f in dataclasses.fields(cls))
        values: dict[str, Any] = {}
        default = cls() if default is None else default
        for key, (_, vnode) in self.mapping(node, path, names).items():
            sub = f"{path}.{key}"
            current = getattr(default, key)
            if dataclasses.is_dataclass(current):
                values[key] = self.fields(vnode, sub, type(current))
                continue
            integer = isinstance(current, int)
            what, _, _ = bound_text(cls, key, integer)
            values[key] = self.number(vnode, sub, integer=integer, what=what)
        return dataclasses.replace(default, **values)

    # -- the mission --------------------------------------------------------------------------
    def mission(self) -> LoadedSpec:
        root = self.compose("a mission file")
        if root is None:
            raise SpecError(f"{self.source}: empty file; a mission needs at least 'regions' and 'agents'")
        top = self.mapping(root, "", _TOP_KEYS, required=("regions", "agents"),
                           what="a mission (a mapping with 'regions' and 'agents')")
        version = int(self.number(top["version"][1], "version", integer=True)) if "version" in top else VERSION
        name = self.string(top["name"][1], "name") if "name" in top else Path(self.source).stem
        workspace = self.workspace(top["workspace"][1]) if "workspace" in top else Workspace()
        regions = self.regions(top["regions"][1])
        obj = self.section(top, "object", ObjectParams)
        robot = self.section(top, "robot", RobotLimits)
        agents = self.agents(top["agents"][1], robot)
        mission = Mission(
            name=name, workspace=workspace, regions=tuple(regions.values()), object=obj,
            agents=agents, protocol=self.section(top, "protocol", ProtocolParams),
            planner=self.section(top, "planner", Planner),
            simulation=self.section(top, "simulation", SimSettings),
            controllers=self.section(top, "controllers", Gains), robot=robot,
            version=version, source=self.source, verify=self.section(top, "verify", Tolerances),
            obstacles=self.obstacles(top["obstacles"][1]) if "obstacles" in top else (),
            transitions=self.transitions(top["transitions"][1]) if "transitions" in top else (),
        )
        for broken in problems(mission):
            where = broken.path
            if ".robot." in where and where not in self.nodes:   # not overridden: the robot section says it
                where = "robot." + where.split(".robot.", 1)[1]
            self.fail(self.locate(where), broken.path, broken.message)
        return LoadedSpec(mission, tuple(self.warnings))

    def workspace(self, node: yaml.Node) -> Workspace:
        entries = self.mapping(node, "workspace", ("bounds",))
        if "bounds" not in entries:
            return Workspace()
        bnode = entries["bounds"][1]
        what = "[[xmin, ymin], [xmax, ymax]]"
        if not isinstance(bnode, yaml.SequenceNode) or len(bnode.value) != 2:
            self.fail(bnode, "workspace.bounds", f"expected {what}, got {self.describe(bnode)}")
        lo = self.numbers(bnode.value[0], "workspace.bounds[0]", 2, "[xmin, ymin]")
        hi = self.numbers(bnode.value[1], "workspace.bounds[1]", 2, "[xmax, ymax]")
        return Workspace(((lo[0], lo[1]), (hi[0], hi[1])))

    def regions(self, node: yaml.Node) -> dict[str, Region]:
        entries = self.mapping(node, "regions", None, what="a mapping of region names to {center, radius}")
        out: dict[str, Region] = {}
        for name, (_, rnode) in entries.items():
            path = f"regions.{name}"
            fields = self.mapping(rnode, path, ("center", "radius"), required=("center", "radius"))
            cx, cy = self.numbers(fields["center"][1], f"{path}.center", 2, "[x, y]")
            radius = self.number(fields["radius"][1], f"{path}.radius")
            for other in out.values():
                gap = math.dist(other.center, (cx, cy))
                if gap < other.radius + radius:
                    self.warnings.append(
                        f"{self.where(rnode)}: {path}: regions {other.name} and {name} overlap "
                        f"(centres {gap:.3g} m apart, radii {other.radius:g} + {radius:g}): "
                        "a point in both counts as either")
            out[name] = Region(name, (cx, cy), radius)
        return out

    def obstacles(self, node: yaml.Node) -> tuple[Obstacle, ...]:
        """`name: {polygon: [[x, y], ...]}`, `{box: {center, size, angle}}` or `{circle: {center, radius}}`."""
        what = "a mapping of obstacle names to {polygon: ...}, {box: ...} or {circle: ...}"
        out = []
        for name, (_, onode) in self.mapping(node, "obstacles", None, what=what).items():
            path = f"obstacles.{name}"
            shape = self.mapping(onode, path, _SHAPES, what="one of {polygon: [[x, y], ...]}, "
                                 "{box: {center, size, angle}}, {circle: {center, radius}}")
            if len(shape) != 1:
                self.fail(onode, path, f"expected exactly one of {', '.join(_SHAPES)}, got {len(shape)}")
            ((kind, (_, snode)),) = shape.items()
            sub = f"{path}.{kind}"
            if kind == "polygon":
                if not isinstance(snode, yaml.SequenceNode) or len(snode.value) < 3:
                    self.fail(snode, sub, f"expected a list of at least 3 vertices [x, y], got {self.describe(snode)}")
                vertices = [self.numbers(v, f"{sub}[{i}]", 2, "[x, y]") for i, v in enumerate(snode.value)]
                out.append(Obstacle(name, tuple((v[0], v[1]) for v in vertices)))
            elif kind == "box":
                fields = self.mapping(snode, sub, ("center", "size", "angle"), required=("center", "size"))
                cx, cy = self.numbers(fields["center"][1], f"{sub}.center", 2, "[x, y]")
                w, h = self.numbers(fields["size"][1], f"{sub}.size", 2, "[width, height]")
                if not (w > 0 and h > 0):
                    self.fail(fields["size"][1], f"{sub}.size", f"expected a width and height > 0, got [{w:g}, {h:g}]")
                angle = self.number(fields["angle"][1], f"{sub}.angle") if "angle" in fields else 0.0
                c, s_ = math.cos(angle), math.sin(angle)
                corners = ((-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2))
                out.append(Obstacle(name, tuple((cx + c * dx - s_ * dy, cy + s_ * dx + c * dy) for dx, dy in corners)))
            else:
                fields = self.mapping(snode, sub, ("center", "radius"), required=("center", "radius"))
                cx, cy = self.numbers(fields["center"][1], f"{sub}.center", 2, "[x, y]")
                radius = self.number(fields["radius"][1], f"{sub}.radius")
                if not radius > 0:
                    self.fail(fields["radius"][1], f"{sub}.radius", f"expected a number > 0, got {radius:g}")
                out.append(Obstacle(name, ((cx, cy),), radius))
        return tuple(out)

    def transitions(self, node: yaml.Node) -> tuple[Transition, ...]:
        """A list of `[A, B]` or `[A, B, cost]`: the edges of the transition system, both ways."""
        if not isinstance(node, yaml.SequenceNode):
            self.fail(node, "transitions", f"expected a list of [region, region] or [region, region, cost], "
                      f"got {self.describe(node)}")
        if not node.value:   # an empty system would connect nothing; the roadmap is what omitting it gives
            self.fail(node, "transitions", "expected at least one [region, region] edge, got an empty list (omit "
                      "`transitions:` to let the roadmap connect the regions)")
        out = []
        for i, item in enumerate(node.value):
            path = f"transitions[{i}]"
            self.nodes[path] = item
            if not isinstance(item, yaml.SequenceNode) or len(item.value) not in (2, 3):
                self.fail(item, path, f"expected [region, region] or [region, region, cost], got {self.describe(item)}")
            a = self.string(item.value[0], f"{path}[0]", "a region name")
            b = self.string(item.value[1], f"{path}[1]", "a region name")
            cost = self.number(item.value[2], f"{path}[2]", what="a cost in metres") if len(item.value) == 3 else None
            if cost is not None:
                self.nodes[f"{path}.cost"] = item.value[2]
            out.append(Transition(a, b, cost))
        return tuple(out)

    def agents(self, node: yaml.Node, robot: RobotLimits) -> tuple[Agent, ...]:
        entries = self.mapping(node, "agents", None, what="a mapping of agent names to their settings")
        return tuple(self.agent(name, anode, robot) for name, (_, anode) in entries.items())

    def agent(self, name: str, node: yaml.Node, robot: RobotLimits) -> Agent:
        path = f"agents.{name}"
        fields = self.mapping(node, path, _AGENT_KEYS, required=("start", "services", "goal"))
        start = self.numbers(fields["start"][1], f"{path}.start", 3, "[x, y, theta]")
        leader = self.boolean(fields["leader"][1], f"{path}.leader") if "leader" in fields else False
        services = self.services(fields["services"][1], f"{path}.services")
        goal_node = fields["goal"][1]
        text = self.string(goal_node, f"{path}.goal", "an LTL formula (a string)")
        if "robot" in fields:
            robot = self.fields(fields["robot"][1], f"{path}.robot", RobotLimits, robot)
        return Agent(name, (start[0], start[1], start[2]), leader, services,
                     self.formula(text, goal_node, f"{path}.goal"), text, robot)

    def services(self, node: yaml.Node, path: str) -> tuple[tuple[str, tuple[str, ...]], ...]:
        """The labelling region -> services (a single name stands for a list of one)."""
        entries = self.mapping(node, path, None, what="a mapping of region names to lists of services")
        if not entries:
            self.fail(node, path, "expected at least one region with a service")
        out = []
        for region, (_, vnode) in entries.items():
            sub = f"{path}.{region}"
            listed = isinstance(vnode, yaml.SequenceNode)
            items = [vnode] if isinstance(vnode, yaml.ScalarNode) else vnode.value if listed else None
            if not items:
                self.fail(vnode, sub, f"expected a list of service names, got {self.describe(vnode)}")
            names: list[str] = []
            for i, item in enumerate(items):
                where = f"{sub}[{i}]"
                self.nodes[where] = item
                names.append(self.string(item, where if listed else sub, "a service name"))
            out.append((region, tuple(names)))
        return tuple(out)

    def formula(self, goal: str, node: yaml.Node, path: str) -> Formula:
        """The goal parsed; a syntax error points into the YAML file (exact on the scalar's first line)."""
        line, col = node.start_mark.line, node.start_mark.column
        style = node.style if isinstance(node, yaml.ScalarNode) else None
        if style in ('"', "'"):
            col += 1  # after the opening quote
        elif style in ("|", ">"):  # block scalar: the text starts on the next line, indented
            line += 1
            following = self.text.splitlines()[line] if line < len(self.text.splitlines()) else ""
            col = len(following) - len(following.lstrip(" "))
        try:
            return parse(goal, source=self.source, line_offset=line, col_offset=col)
        except FormulaSyntaxError as err:
            lines = self.text.splitlines()
            shown = lines[err.line - 1] if 0 < err.line <= len(lines) else goal
            hint = ""
            if style in ('"', "'") and node.end_mark.line > node.start_mark.line:
                hint = (f" (the quoted goal runs from line {node.start_mark.line + 1} to line "
                        f"{node.end_mark.line + 1}: is its closing quote missing?)")
            raise SpecError(f"{self.source}:{err.line}:{err.column}: {path}: {err.message}{hint}\n"
                            f">>> {shown}\n    {' ' * (err.column - 1)}^") from None
