"""A located walker over composed YAML: every node keeps its line/column (`yaml.compose`), and
each reader checks one node and raises `SpecError("file:line:col: yaml.path: what was expected")`.

Shared by the mission loader (`mission/spec.py`) and the topic map of robot logs (`ros/topics.py`).
"""
from __future__ import annotations

import difflib
import math
import re
from pathlib import Path
from typing import Any, NoReturn

import yaml

from ltlcraft.errors import SpecError

_INT = "tag:yaml.org,2002:int"
_FLOAT = "tag:yaml.org,2002:float"
_BOOL = "tag:yaml.org,2002:bool"
_STR = "tag:yaml.org,2002:str"
_NULL = "tag:yaml.org,2002:null"
_MERGE = "tag:yaml.org,2002:merge"

_EXPONENT = re.compile(r"[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)[eE][-+]?[0-9]+")


def read_text(path: Path, what: str) -> str:
    """The UTF-8 text of a YAML input file; a missing or unreadable file is a SpecError naming it."""
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SpecError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise SpecError(f"{path}: is a directory, not {what}") from None
    except UnicodeDecodeError as err:
        raise SpecError(f"{path}: not UTF-8 text ({err.reason} at byte {err.start})") from None
    except OSError as err:
        raise SpecError(f"{path}: cannot read ({err.strerror})") from None


class NodeReader:
    """Reads the nodes of one YAML text (`source` names it in messages) with located errors."""

    def __init__(self, source: str, text: str) -> None:
        self.source = source
        self.text = text
        self.nodes: dict[str, yaml.Node] = {}  # dotted path -> the node its value was read from

    def compose(self, what: str) -> yaml.Node | None:
        """The root node of the text (None when empty); YAML syntax errors are located."""
        try:
            return yaml.compose(self.text, Loader=yaml.SafeLoader)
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
            raise SpecError(f"{self.source}: YAML nested too deeply to be {what}") from None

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
        """A non-blank string scalar; an empty or blank one is refused as such."""
        if not isinstance(node, yaml.ScalarNode) or node.tag != _STR:
            self.fail(node, path, f"expected {what}, got {self.describe(node)}")
        if not str(node.value).strip():
            blank = "an empty string" if not node.value else "a blank string (only spaces; empty)"
            self.fail(node, path, f"expected {what}, got {blank}")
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
