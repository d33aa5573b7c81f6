"""Load a mission file (YAML, format version 1) into the frozen `Mission` of `model.py`.

The YAML is composed with PyYAML (`yaml.compose`) so every node keeps its line/column; a small
walker checks each node and raises `SpecError("file:line:col: yaml.path: what was expected")`.
Sections other than `regions` and `agents` default to the model's values and may be partial.
The walker checks shape (types, keys, lengths, formula syntax); the rules on values are
`ltlcraft.mission.validate`'s, located here through the node each dotted path was read from.
"""
from __future__ import annotations

import dataclasses
import difflib
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

import yaml

from ltlcraft.errors import FormulaSyntaxError, SpecError
from ltlcraft.logic.formula import Formula
from ltlcraft.logic.parse import parse
from ltlcraft.mission.model import (
    Agent,
    Gains,
    Mission,
    ObjectParams,
    Planner,
    Protocol,
    Region,
    Simulation,
    Workspace,
)
from ltlcraft.mission.validate import VERSION, bound_text, problems

DEFAULT_SPEC = "specs/paper.yaml"

_INT = "tag:yaml.org,2002:int"
_FLOAT = "tag:yaml.org,2002:float"
_BOOL = "tag:yaml.org,2002:bool"
_STR = "tag:yaml.org,2002:str"
_NULL = "tag:yaml.org,2002:null"
_MERGE = "tag:yaml.org,2002:merge"

_EXPONENT = re.compile(r"[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)[eE][-+]?[0-9]+")
_TOP_KEYS = ("version", "name", "workspace", "regions", "object", "agents", "protocol", "planner",
             "simulation", "controllers")
_AGENT_KEYS = ("start", "leader", "services", "goal")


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
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SpecError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise SpecError(f"{path}: is a directory, not a mission file") from None
    except UnicodeDecodeError as err:
        raise SpecError(f"{path}: not UTF-8 text ({err.reason} at byte {err.start})") from None
    except OSError as err:
        raise SpecError(f"{path}: cannot read ({err.strerror})") from None
    return _Reader(str(path), text).mission()


class _Reader:
    """Walks the composed YAML of one file, building model objects and raising located errors."""

    def __init__(self, source: str, text: str) -> None:
        self.source = source
        self.text = text
        self.warnings: list[str] = []
        self.nodes: dict[str, yaml.Node] = {}  # dotted path -> the node its value was read from

    # -- errors -------------------------------------------------------------------------------
    def where(self, node: yaml.Node | None) -> str:
        if node is None:
            return f"{self.source}"
        return f"{self.source}:{node.start_mark.line + 1}:{node.start_mark.column + 1}"

    def locate(self, path: str) -> yaml.Node | None:
        """The node of `path`, or of the nearest enclosing path that was read."""
        while path not in self.nodes and path:
            path = path.rsplit("[", 1)[0] if path.endswith("]") else path.rpartition(".")[0]
        return self.nodes.get(path)

    def fail(self, node: yaml.Node | None, path: str, message: str) -> NoReturn:
        prefix = f"{path}: " if path else ""
        raise SpecError(f"{self.where(node)}: {prefix}{message}")

    # -- generic node readers -----------------------------------------------------------------
    def mapping(self, node: yaml.Node, path: str, keys: tuple[str, ...] | None,
                required: tuple[str, ...] = (), what: str = "a mapping") -> dict[str, tuple[yaml.Node, yaml.Node]]:
        """The entries of a mapping node as {key: (key node, value node)}; `keys` None = any key."""
        if not isinstance(node, yaml.MappingNode):
            self.fail(node, path, f"expected {what}, got {self.describe(node)}")
        out: dict[str, tuple[yaml.Node, yaml.Node]] = {}
        merged: dict[str, tuple[yaml.Node, yaml.Node]] = {}
        for knode, vnode in node.value:
            if knode.tag == _MERGE:  # `<<: *base`: the base's entries, unless given here
                for base in vnode.value if isinstance(vnode, yaml.SequenceNode) else [vnode]:
                    for key, entry in self.mapping(base, path, keys).items():
                        merged.setdefault(key, entry)
                continue
            if not isinstance(knode, yaml.ScalarNode) or knode.tag not in (_STR, _INT):
                self.fail(knode, path, f"expected a name as key, got {self.describe(knode)}")
            key = str(knode.value)
            sub = f"{path}.{key}" if path else key
            if key in out:
                self.fail(knode, sub, "duplicate key")
            if keys is not None and key not in keys:
                close = difflib.get_close_matches(key, keys, n=1, cutoff=0.6)
                hint = f"; did you mean '{close[0]}'?" if close else f"; expected one of {', '.join(keys)}"
                self.fail(knode, sub, f"unknown key '{key}'{hint}")
            out[key] = (knode, vnode)
        for key, entry in merged.items():
            out.setdefault(key, entry)
        for key, (_, vnode) in out.items():
            self.nodes.setdefault(f"{path}.{key}" if path else key, vnode)
        for key in required:
            if key not in out:
                self.fail(node, path, f"missing required key '{key}'")
        return out

    def describe(self, node: yaml.Node) -> str:
        """A short phrase for what the user wrote, used after 'got'."""
        if isinstance(node, yaml.MappingNode):
            return "a mapping"
        if isinstance(node, yaml.SequenceNode):
            return f"a list of {len(node.value)}"
        if node.tag == _NULL:
            return "nothing (null)"
        if node.tag == _BOOL:
            return f"a boolean ({node.value})"
        if node.tag in (_INT, _FLOAT):
            return f"the number {node.value}"
        return f"the string {node.value!r}"

    def scalar_value(self, node: yaml.ScalarNode) -> Any:
        return yaml.constructor.SafeConstructor().construct_object(node)

    def number(self, node: yaml.Node, path: str, integer: bool = False, what: str | None = None) -> float:
        """A finite int/float scalar (YAML booleans and quoted strings are not numbers)."""
        want = what or ("an integer" if integer else "a number")
        tags = (_INT,) if integer else (_INT, _FLOAT)
        if not integer and isinstance(node, yaml.ScalarNode) and node.style is None and _EXPONENT.fullmatch(node.value):
            value = float(node.value)  # YAML 1.1 reads a plain `1e-3` as a string; people mean a number
        elif not isinstance(node, yaml.ScalarNode) or node.tag not in tags:
            self.fail(node, path, f"expected {want}, got {self.describe(node)}")
        else:
            value = self.scalar_value(node)
        if isinstance(value, int) and abs(value) >= 2**63:
            self.fail(node, path, f"expected {want}, got {node.value}, which is too large")
        if not math.isfinite(value):
            self.fail(node, path, f"expected a finite number, got {node.value}")
        return int(value) if integer else float(value)

    def string(self, node: yaml.Node, path: str, what: str = "a string") -> str:
        if not isinstance(node, yaml.ScalarNode) or node.tag != _STR or not str(node.value).strip():
            self.fail(node, path, f"expected {what}, got {self.describe(node)}")
        return str(node.value)

    def boolean(self, node: yaml.Node, path: str) -> bool:
        if not isinstance(node, yaml.ScalarNode) or node.tag != _BOOL:
            self.fail(node, path, f"expected true or false, got {self.describe(node)}")
        return bool(self.scalar_value(node))

    def numbers(self, node: yaml.Node, path: str, n: int, what: str) -> tuple[float, ...]:
        """A list of exactly `n` numbers; `what` names them in the message, e.g. '[x, y]'."""
        expected = f"a list of {n} numbers {what}"
        if not isinstance(node, yaml.SequenceNode) or len(node.value) != n:
            self.fail(node, path, f"expected {expected}, got {self.describe(node)}")
        return tuple(self.number(item, f"{path}[{i}]", what=f"a number (in {expected})")
                     for i, item in enumerate(node.value))

    def section(self, entries: dict[str, tuple[yaml.Node, yaml.Node]], key: str, cls: type) -> Any:
        """A defaulted dataclass section given partially or not at all (`simulation: {seed: 3}`)."""
        if key not in entries:
            return cls()
        return self.fields(entries[key][1], key, cls)

    def fields(self, node: yaml.Node, path: str, cls: type) -> Any:
        """Override the numeric fields of dataclass `cls` (int fields take integers only)."""
        names = tuple(f.name for f in dataclasses.fields(cls))
        values: dict[str, Any] = {}
        default = cls()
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
        try:
            root = yaml.compose(self.text, Loader=yaml.SafeLoader)
        except yaml.MarkedYAMLError as err:
            mark = err.problem_mark or err.context_mark
            where = f"{self.source}:{mark.line + 1}:{mark.column + 1}" if mark else self.source
            problem = err.problem or err.context or "invalid YAML"
            raise SpecError(f"{where}: YAML syntax error: {problem}") from None
        except yaml.reader.ReaderError as err:  # a control character: locate it in the text
            before = self.text[:err.position]
            where = f"{self.source}:{before.count(chr(10)) + 1}:{err.position - before.rfind(chr(10))}"
            raise SpecError(f"{where}: YAML syntax error: character U+{err.character:04X} is not allowed") from None
        except yaml.YAMLError as err:
            raise SpecError(f"{self.source}: YAML syntax error: {err}") from None
        except RecursionError:
            raise SpecError(f"{self.source}: YAML nested too deeply to be a mission file") from None
        if root is None:
            raise SpecError(f"{self.source}: empty file; a mission needs at least 'regions' and 'agents'")
        top = self.mapping(root, "", _TOP_KEYS, required=("regions", "agents"),
                           what="a mission (a mapping with 'regions' and 'agents')")
        version = int(self.number(top["version"][1], "version", integer=True)) if "version" in top else VERSION
        name = self.string(top["name"][1], "name") if "name" in top else Path(self.source).stem
        workspace = self.workspace(top["workspace"][1]) if "workspace" in top else Workspace()
        regions = self.regions(top["regions"][1])
        obj = self.section(top, "object", ObjectParams)
        agents = self.agents(top["agents"][1])
        mission = Mission(
            name=name, workspace=workspace, regions=tuple(regions.values()), object=obj,
            agents=agents, protocol=self.section(top, "protocol", Protocol),
            planner=self.section(top, "planner", Planner),
            simulation=self.section(top, "simulation", Simulation),
            controllers=self.section(top, "controllers", Gains),
            version=version, source=self.source,
        )
        for broken in problems(mission):
            self.fail(self.locate(broken.path), broken.path, broken.message)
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

    def agents(self, node: yaml.Node) -> tuple[Agent, ...]:
        entries = self.mapping(node, "agents", None, what="a mapping of agent names to their settings")
        return tuple(self.agent(name, anode) for name, (_, anode) in entries.items())

    def agent(self, name: str, node: yaml.Node) -> Agent:
        path = f"agents.{name}"
        fields = self.mapping(node, path, _AGENT_KEYS, required=("start", "services", "goal"))
        start = self.numbers(fields["start"][1], f"{path}.start", 3, "[x, y, theta]")
        leader = self.boolean(fields["leader"][1], f"{path}.leader") if "leader" in fields else False
        services = self.services(fields["services"][1], f"{path}.services")
        goal_node = fields["goal"][1]
        text = self.string(goal_node, f"{path}.goal", "an LTL formula (a string)")
        return Agent(name, (start[0], start[1], start[2]), leader, services,
                     self.formula(text, goal_node, f"{path}.goal"), text)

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
