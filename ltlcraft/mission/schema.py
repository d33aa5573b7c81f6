"""The mission file format (version 1) as a JSON Schema, and the numeric bounds `spec.py` enforces.

The numeric sections are derived from the dataclasses of `model.py`, so a field added there
appears here and in the loader without another list to keep in sync.
"""
from __future__ import annotations

import dataclasses
from typing import Any

from ltlcraft.mission.model import (
    Gains,
    Noise,
    ObjectParams,
    Planner,
    ProtocolParams,
    RobotLimits,
    SimSettings,
    Tolerances,
)

# Lower bounds of numeric fields: (">", x) or (">=", x); fields not listed are any finite number.
BOUNDS: dict[type, dict[str, tuple[str, float]]] = {
    ObjectParams: {"length": (">", 0), "stiffness": (">", 0), "max_force": (">", 0), "torsion": (">", 0),
                   "kappa": (">=", 0)},
    ProtocolParams: {"f_syn": (">", 0), "t_syn": (">", 0), "w1": (">=", 0), "w2": (">=", 0)},
    Planner: {"suffix_weight": (">", 0)},
    SimSettings: {"dt": (">", 0), "sample_rate": (">", 0), "duration": (">", 0), "cycles": (">=", 1),
                 "seed": (">=", 0)},
    Noise: {"force": (">=", 0), "torque": (">=", 0), "lateral": (">=", 0)},
    # every gain, rate, limit, threshold and time of the controllers is positive; the times from a
    # sync to a claim (claim_c0, claim_arm), the align hold, the peak confirmation and the claim
    # hold may be zero
    Gains: {f.name: (">=", 0) if f.name in ("claim_c0", "claim_arm", "align_hold", "detect_confirm", "claim_hold")
            else (">", 0) for f in dataclasses.fields(Gains)},
    RobotLimits: {"max_speed": (">", 0), "max_turn_rate": (">", 0), "max_accel": (">", 0),
                  "max_turn_accel": (">", 0), "lag": (">=", 0), "joint_limit": (">", 0), "radius": (">=", 0)},
    Tolerances: {f.name: (">=", 0) for f in dataclasses.fields(Tolerances)},
}
# What each defaulted section is called in the file.
SECTIONS: dict[str, type] = {"object": ObjectParams, "robot": RobotLimits, "protocol": ProtocolParams,
                             "planner": Planner, "simulation": SimSettings, "controllers": Gains,
                             "verify": Tolerances}


def _numbers(n: int, what: str) -> dict[str, Any]:
    return {"type": "array", "items": {"type": "number"}, "minItems": n, "maxItems": n, "description": what}


def _section(cls: type) -> dict[str, Any]:
    """An object schema whose properties are the fields of dataclass `cls`, all optional."""
    default = cls()
    props: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        value = getattr(default, f.name)
        if dataclasses.is_dataclass(value):
            props[f.name] = _section(type(value))
            continue
        prop: dict[str, Any] = {"type": "integer" if isinstance(value, int) else "number", "default": value}
        op, bound = BOUNDS[cls].get(f.name, ("", 0))
        if op:
            prop["exclusiveMinimum" if op == ">" else "minimum"] = bound
        props[f.name] = prop
    return {"type": "object", "properties": props, "additionalProperties": False,
            "description": (cls.__doc__ or "").split("\n")[0]}


def mission_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a mission file."""
    name = {"type": "string", "pattern": r"^\S.*$"}
    region = {"type": "object", "required": ["center", "radius"], "additionalProperties": False,
              "properties": {"center": _numbers(2, "[x, y] in metres"),
                             "radius": {"type": "number", "exclusiveMinimum": 0, "description": "metres"}}}
    agent = {
        "type": "object", "required": ["start", "services", "goal"], "additionalProperties": False,
        "properties": {
            "start": _numbers(3, "[x, y, theta]: metres and radians"),
            "leader": {"type": "boolean", "default": False, "description": "exactly one agent starts as leader"},
            "services": {"type": "object", "minProperties": 1, "description":
                         "labelling: region name -> services the agent can provide there; "
                         "the two agents' services are disjoint",
                         "additionalProperties": {"oneOf": [name, {"type": "array", "items": name, "minItems": 1,
                                                                   "uniqueItems": True}]}},
            "goal": {"type": "string", "description": "LTL in Spot syntax over the agent's services"},
            "robot": {**_section(RobotLimits), "description":
                      "this robot's hardware limits: overrides of the top-level robot section"},
        },
    }
    props: dict[str, Any] = {
        "version": {"const": 1, "default": 1},
        "name": {**name, "description": "defaults to the file name without extension"},
        "workspace": {"type": "object", "additionalProperties": False, "properties": {
            "bounds": {"type": "array", "items": _numbers(2, "[x, y]"), "minItems": 2, "maxItems": 2,
                       "description": "[[xmin, ymin], [xmax, ymax]] in metres", "default": [[0, 0], [4, 4]]}}},
        "regions": {"type": "object", "minProperties": 1, "additionalProperties": region,
                    "description": "areas of interest: discs inside the workspace"},
        "agents": {"type": "object", "minProperties": 2, "maxProperties": 2, "additionalProperties": agent,
                   "description": "exactly two robots; their starts must hold the object: "
                   "L0 - max_force/stiffness < distance < L0"},
    }
    point = _numbers(2, "[x, y] in metres")
    shapes = [
        {"type": "object", "required": ["polygon"], "additionalProperties": False, "properties": {"polygon": {
            "type": "array", "items": point, "minItems": 3,
            "description": "vertices in order, convex or not; the edges may not cross"}}},
        {"type": "object", "required": ["box"], "additionalProperties": False, "properties": {"box": {
            "type": "object", "required": ["center", "size"], "additionalProperties": False, "properties": {
                "center": point, "size": {**_numbers(2, "[width, height] in metres, both > 0"),
                                          "items": {"type": "number", "exclusiveMinimum": 0}},
                "angle": {"type": "number", "default": 0, "description": "radians, counter-clockwise"}}}}},
        {"type": "object", "required": ["circle"], "additionalProperties": False, "properties": {"circle": {
            "type": "object", "required": ["center", "radius"], "additionalProperties": False, "properties": {
                "center": point, "radius": {"type": "number", "exclusiveMinimum": 0, "description": "metres"}}}}},
    ]
    props["obstacles"] = {"type": "object", "additionalProperties": {"oneOf": shapes}, "description":
                          "space the robots, their footprints and the object keep clear of; no region centre "
                          "or start footprint inside one, every served region reachable around them"}
    props["transitions"] = {"type": "array", "minItems": 1,
                            "description": "explicit transition-system edges, both ways: "
                            "[A, B] (cost: the collision-free path length) or [A, B, cost]; without this section "
                            "every pair of regions is joined", "items": {
                                "type": "array", "minItems": 2, "maxItems": 3,
                                "prefixItems": [name, name, {"type": "number", "minimum": 0}]}}
    props.update({key: _section(cls) for key, cls in SECTIONS.items()})
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "https://ltlcraft.invalid/mission-v1.schema.json",
        "title": "ltlcraft mission file, version 1",
        "type": "object", "required": ["regions", "agents"], "additionalProperties": False,
        "properties": props,
    }
