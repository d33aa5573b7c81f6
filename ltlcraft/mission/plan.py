"""A robot's plan: a lasso of waypoints (region, service), prefix then a suffix repeated forever,
with the via-points of each step's path; its cost, independent certification, JSON form and
one-line rendering."""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from itertools import pairwise
from typing import Any

import numpy as np

from ltlcraft.errors import SpecError
from ltlcraft.geometry import Shapes
from ltlcraft.logic.formula import Formula
from ltlcraft.logic.lasso import holds
from ltlcraft.logic.words import LassoWord
from ltlcraft.mission.model import Mission


@dataclass(frozen=True, slots=True)
class Waypoint:
    """Go to `region` and provide `service` there (None: a region with no service, planner benches only)."""

    region: str
    service: str | None


@dataclass(frozen=True, slots=True)
class Cost:
    """prefix + weight * suffix = total, in metres of travel."""

    prefix: float
    suffix: float
    total: float


Point = tuple[float, float]


@dataclass(frozen=True, slots=True)
class Plan:
    """One agent's certified lasso plan and the size of the automaton it was planned on.

    `via` holds the via-points of each step's path (no service is provided there), one entry per
    step of start → prefix → suffix → back to the suffix's first waypoint (len(prefix) + 1 +
    len(suffix) entries); empty when every step is a straight line."""

    agent: str
    prefix: tuple[Waypoint, ...]
    suffix: tuple[Waypoint, ...]
    cost: Cost
    certified: bool
    automaton_states: int = 0
    automaton_edges: int = 0
    via: tuple[tuple[Point, ...], ...] = ()

    def legs(self) -> list[tuple[str | None, str, tuple[Point, ...]]]:
        """Each step as (from region or None for the start, to region, its via-points)."""
        names = [w.region for w in self.prefix] + [w.region for w in self.suffix]
        k = len(self.prefix)
        ends = list(zip([None, *names[:k]], names[:k + 1], strict=True))
        ends += list(zip(names[k:], names[k + 1:] + names[k:k + 1], strict=True))
        via = self.via or ((),) * len(ends)
        return [(a, b, v) for (a, b), v in zip(ends, via, strict=True)]


#: The cost of one step: from a region (None: the start) to a region.
Step = Callable[[str | None, str], float]


def straight(start: Point, where: Mapping[str, Point]) -> Step:
    """Steps along straight lines between the start and the regions' centres."""
    return lambda a, b: math.dist(start if a is None else where[a], where[b])


def route_cost(step: Step, prefix: Sequence[Waypoint], suffix: Sequence[Waypoint], weight: float) -> Cost:
    """The objective of a lasso as written: step(start, w1) + … + step(wk, c1) + weight·(step(c1, c2)
    + … + step(cm, c1))."""
    if not suffix:
        raise ValueError("a plan's suffix must be non-empty")
    pts = [w.region for w in prefix]
    cyc = [w.region for w in suffix]
    route: list[str | None] = [None, *pts, cyc[0]]
    pre = sum(step(a, b) for a, b in pairwise(route) if b is not None)
    suf = sum(step(a, b) for a, b in zip(cyc, cyc[1:] + cyc[:1], strict=True))
    return Cost(pre, suf, pre + weight * suf)


def lasso_cost(start: Point, where: Mapping[str, Point], prefix: Sequence[Waypoint],
               suffix: Sequence[Waypoint], weight: float) -> Cost:
    """The objective of a lasso on straight lines: |start→w1| + … + |wk→c1| + weight·(|c1→c2| + … + |cm→c1|)."""
    return route_cost(straight(start, where), prefix, suffix, weight)


def canonical(prefix: Sequence[Waypoint],
              suffix: Sequence[Waypoint]) -> tuple[tuple[Waypoint, ...], tuple[Waypoint, ...]]:
    """The same infinite route written once: the suffix reduced to its primitive root and the
    prefix's tail folded into it while it repeats the suffix's end (never costs more)."""
    cyc = list(suffix)
    m = len(cyc)
    for p in range(1, m + 1):
        if m % p == 0 and cyc == cyc[:p] * (m // p):
            cyc = cyc[:p]
            break
    pre = list(prefix)
    while pre and pre[-1] == cyc[-1]:
        pre.pop()
        cyc = cyc[-1:] + cyc[:-1]
    return tuple(pre), tuple(cyc)


def word(prefix: Sequence[Waypoint], suffix: Sequence[Waypoint]) -> LassoWord[frozenset[str]]:
    """A lasso's word: one letter per waypoint, the service provided there (∅ for none)."""
    def letter(w: Waypoint) -> frozenset[str]:
        return frozenset() if w.service is None else frozenset({w.service})
    return LassoWord(tuple(prefix), tuple(suffix)).map(letter)


def check_lasso(plan: Plan, goal: Formula, start: Point, where: Mapping[str, Point],
                labelling: Mapping[str, Sequence[str]], weight: float, step: Step | None = None,
                obstacles: Shapes | None = None) -> bool:
    """Independent certificate: each service is offered where it is provided (None only where the
    region offers nothing), the word satisfies `goal` (lasso semantics), the cost is right (each
    step the length of its path through its via-points, or what `step` says: explicit
    transitions) and no path touches one of the `obstacles`."""
    if not plan.suffix or (plan.via and len(plan.via) != len(plan.prefix) + 1 + len(plan.suffix)):
        return False
    for w in plan.prefix + plan.suffix:
        offered = labelling.get(w.region)
        if offered is None or (w.service not in offered if w.service is not None else bool(offered)):
            return False
    if not holds(goal, *word(plan.prefix, plan.suffix)):
        return False
    paths = {}
    for a, b, via in plan.legs():
        paths[a, b] = [start if a is None else where[a], *via, where[b]]
    if obstacles is not None and not obstacles.empty:
        ends = np.array([(p, q) for path in paths.values() for p, q in pairwise(path)], dtype=float).reshape(-1, 2, 2)
        if len(ends) and not (obstacles.segment_clearance(ends[:, 0], ends[:, 1]) > 0.0).all():
            return False
    if step is None:
        def step(a: str | None, b: str) -> float:
            return sum(math.dist(p, q) for p, q in pairwise(paths[a, b]))
    cost = route_cost(step, plan.prefix, plan.suffix, weight)
    return all(math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-9) for a, b in
               zip((cost.prefix, cost.suffix, cost.total), (plan.cost.prefix, plan.cost.suffix, plan.cost.total),
                   strict=True))


def certify(plan: Plan, mission: Mission) -> bool:
    """Does `plan` provide only offered services, satisfy its agent's goal, cost what it says and
    keep every path off the obstacles?"""
    try:
        agent = mission.agent(plan.agent)
    except KeyError:
        return False
    where = {r.name: r.center for r in mission.regions}
    step = None
    if mission.transitions:
        from ltlcraft.mission.routes import routes

        step = routes(mission, agent).cost
    return check_lasso(plan, agent.goal, agent.start[:2], where, agent.labelling,
                       mission.planner.suffix_weight, step, Shapes.of_obstacles(mission.obstacles))


def plan_to_json(plan: Plan) -> dict[str, Any]:
    """The JSON form of one plan (the `agents.<ID>` entry of `ltlcraft compile --json`)."""
    def wps(ws: Sequence[Waypoint]) -> list[dict[str, Any]]:
        return [{"region": w.region, "service": w.service} for w in ws]
    out = {
        "agent": plan.agent,
        "prefix": wps(plan.prefix),
        "suffix": wps(plan.suffix),
        "cost": {"prefix": plan.cost.prefix, "suffix": plan.cost.suffix, "total": plan.cost.total},
        "certified": plan.certified,
        "automaton": {"states": plan.automaton_states, "edges": plan.automaton_edges},
    }
    if any(plan.via):   # straight plans write what they wrote before via-points existed
        out["via"] = [[list(p) for p in leg] for leg in plan.via]
    return out


def plan_from_json(d: Mapping[str, Any], agent: str | None = None, *, mission: Mission) -> Plan:
    """Inverse of `plan_to_json`; `agent` names the plan when `d` has no "agent" entry. The JSON's
    "certified" is not trusted: the plan is certified afresh against `mission` (`certify`).
    Malformed input raises SpecError naming the plan and, in words, what is wrong."""
    where = f"plan of {agent}" if agent is not None else "plan"
    if not isinstance(d, Mapping):
        raise SpecError(f"malformed plan JSON: {where}: expected an object, got {type(d).__name__}")

    def wps(items: Any) -> tuple[Waypoint, ...]:
        out = []
        for item in items:
            service = item["service"]
            if not isinstance(item["region"], str) or not (service is None or isinstance(service, str)):
                raise TypeError("region and service must be strings")
            out.append(Waypoint(item["region"], service))
        return tuple(out)

    try:
        cost = d["cost"]
        auto = d.get("automaton", {})
        plan = Plan(
            agent=str(d["agent"] if agent is None else agent),
            prefix=wps(d["prefix"]), suffix=wps(d["suffix"]),
            cost=Cost(float(cost["prefix"]), float(cost["suffix"]), float(cost["total"])),
            certified=False,
            automaton_states=int(auto.get("states", 0)), automaton_edges=int(auto.get("edges", 0)),
            via=tuple(tuple((float(x), float(y)) for x, y in leg) for leg in d.get("via", ())),
        )
    except KeyError as err:
        raise SpecError(f"malformed plan JSON: {where}: missing field {err}") from None
    except (TypeError, ValueError, AttributeError) as err:
        raise SpecError(f"malformed plan JSON: {where}: {err}") from None
    if not plan.suffix:
        raise SpecError(f"malformed plan JSON: {where}: the suffix is empty")
    return replace(plan, certified=certify(plan, mission))


def plans_to_json(spec: str, plans: Mapping[str, Plan]) -> dict[str, Any]:
    """The document written by `ltlcraft compile --json/--out`."""
    return {"spec": spec, "agents": {name: plan_to_json(p) for name, p in plans.items()}}


def plans_from_json(doc: Mapping[str, Any], mission: Mission) -> dict[str, Plan]:
    """Inverse of `plans_to_json` (the spec name is not kept), each plan certified against `mission`."""
    agents = doc.get("agents") if isinstance(doc, Mapping) else None
    if not isinstance(agents, Mapping):
        raise SpecError('malformed plan JSON: expected {"spec": ..., "agents": {...}}')
    return {name: plan_from_json(d, name, mission=mission) for name, d in agents.items()}


def render(plan: Plan, weight: float) -> str:
    """One line for humans: `A  prefix P1:pA1 → P4:pA4   suffix (P5:pA5)^ω   cost 1.0 + 10×2.0 = 21.0  certified`;
    a step through via-points shows their number: `P1:pA1 → (2 via) → P4:pA4`."""
    legs = plan.legs()
    k, m = len(plan.prefix), len(plan.suffix)

    def name(w: Waypoint) -> str:
        return w.region if w.service is None else f"{w.region}:{w.service}"

    def via(i: int) -> list[str]:
        return [f"({len(legs[i][2])} via)"] if legs[i][2] else []

    pre = [part for i, w in enumerate(plan.prefix) for part in (*via(i), name(w))] + via(k)
    cyc = [name(plan.suffix[0])] + [part for j in range(1, m) for part in (*via(k + j), name(plan.suffix[j]))]
    prefix, cycle = " → ".join(pre) or "ε", " → ".join(cyc + via(k + m))
    status = "certified" if plan.certified else "NOT certified"
    c = plan.cost
    return (f"{plan.agent}  prefix {prefix}   suffix ({cycle})^ω   "
            f"cost {c.prefix:.2f} + {weight:g}×{c.suffix:.2f} = {c.total:.2f}  {status}")
