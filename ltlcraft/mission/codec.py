"""A mission as JSON (the trace header's `mission` object) and back, validated like a file.

The JSON form is the dataclasses' fields in declaration order, tuples as lists, and each agent's
goal as written (`Agent.goal_text`): exactly what `dataclasses.asdict` of a string-goal mission
gave, so the traces' bytes do not depend on the goal being a parsed `Formula` now.
"""
from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping
from types import UnionType
from typing import Any, get_args, get_origin, get_type_hints

from ltlcraft.errors import FormulaSyntaxError, InternalError, SpecError
from ltlcraft.mission.model import Agent, Mission
from ltlcraft.mission.validate import problems


def _plain(obj: Any) -> Any:
    if isinstance(obj, Agent):
        data = {f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj) if f.name != "goal_text"}
        data["goal"] = obj.goal_text
        return data
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, tuple):
        return [_plain(v) for v in obj]
    return obj


#: Sections left out of the JSON form when empty, so a mission without them gives the bytes it
#: gave before they existed (traces are compared byte for byte).
_OMITTED_EMPTY = ("obstacles", "transitions")


def mission_to_json(mission: Mission) -> dict[str, Any]:
    """The mission as plain JSON data (lists, not tuples; goals as written; no empty obstacles or
    transitions)."""
    data: dict[str, Any] = _plain(mission)
    for key in _OMITTED_EMPTY:
        if not data[key]:
            del data[key]
    return data


def _fail(path: str, message: str) -> SpecError:
    return SpecError(f"{path}: {message}")


def _build(tp: Any, value: Any, path: str) -> Any:
    """Rebuild a model value of type `tp` from its JSON form (SpecError naming the path)."""
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise _fail(path, f"expected an object, got {json.dumps(value)}")
        hints = get_type_hints(tp)
        known = {f.name: f for f in dataclasses.fields(tp)}
        if tp is Agent:  # the goal is written as text, and parsed by Agent
            hints["goal"] = str
            del known["goal_text"]
        for key in value:
            if key not in known:
                raise _fail(path, f"unknown field {key!r}")
        for name, f in known.items():
            required = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
            if required and name not in value:
                raise _fail(path, f"missing field {name!r}")
        kwargs = {k: _build(hints[k], v, f"{path}.{k}") for k, v in value.items()}
        build: Any = tp
        try:
            return build(**kwargs)
        except FormulaSyntaxError as err:
            raise _fail(f"{path}.goal", f"{kwargs['goal']!r} is not LTL: {err.message}") from None
    origin, args = get_origin(tp), get_args(tp)
    if origin is UnionType and type(None) in args:   # `X | None`
        if value is None:
            return None
        (inner,) = [a for a in args if a is not type(None)]
        return _build(inner, value, path)
    if origin is tuple:
        if not isinstance(value, list) or (args[-1] is not Ellipsis and len(value) != len(args)):
            raise _fail(path, f"expected a list of {len(args)}, got {json.dumps(value)}")
        types = [args[0]] * len(value) if args[-1] is Ellipsis else list(args)
        return tuple(_build(a, v, f"{path}[{i}]") for i, (a, v) in enumerate(zip(types, value, strict=True)))
    if tp is float and isinstance(value, (int, float)) and not isinstance(value, bool):
        if not math.isfinite(value):   # json reads 1e400 as inf; a mission file refuses it too
            raise _fail(path, f"expected a finite number, got {value}")
        return float(value)
    if tp in (int, str, bool) and type(value) is tp:
        return value
    if tp in (int, str, bool, float):
        raise _fail(path, f"expected {tp.__name__}, got {json.dumps(value)}")
    raise InternalError(f"cannot rebuild a value of type {tp!r} from JSON")


def mission_from_json(data: Mapping[str, Any] | Any, where: str = "mission") -> Mission:
    """The Mission of its JSON form, held to every rule of `ltlcraft.mission.validate`; SpecError
    names `where` and the field (`header mission.agents[0].leader: expected bool, got "yes"`).
    A recorded mission is not re-planned: what the robots did is the verifier's to judge."""
    mission: Mission = _build(Mission, data, where)
    for problem in problems(mission, executable=False):
        raise _fail(f"{where}.{problem.path}", problem.message)
    return mission


def mission_to_spec(mission: Mission) -> dict[str, Any]:
    """The mission as a mission file's data (`ltlcraft compile` reads it back to an equal mission):
    the JSON form with regions and agents keyed by name, each agent's services as a mapping, and
    every section written out in full; `source` (where it was read from) is left out."""
    data = {k: v for k, v in mission_to_json(mission).items() if k != "source"}
    data["regions"] = {r.pop("name"): r for r in data["regions"]}
    agents = {}
    for agent in data["agents"]:
        name = agent.pop("name")
        agent["services"] = {region: services for region, services in agent["services"]}
        agents[name] = agent
    data["agents"] = agents
    if "obstacles" in data:
        data["obstacles"] = {o["name"]: ({"circle": {"center": o["vertices"][0], "radius": o["radius"]}}
                                         if o["radius"] > 0 else {"polygon": o["vertices"]}) for o in data["obstacles"]}
    if "transitions" in data:
        data["transitions"] = [[t["a"], t["b"]] if t["cost"] is None else [t["a"], t["b"], t["cost"]]
                               for t in data["transitions"]]
    order = ("version", "name", "workspace", "regions", "object", "agents")
    return {**{k: data[k] for k in order}, **{k: v for k, v in data.items() if k not in order}}
