"""Every rule a mission must satisfy, in one place, for every way a mission is built.

`problems(mission)` yields each broken rule as a `Problem(path, message)`, `path` being the
dotted key of the mission file (`agents.G.start`, `protocol.t_syn`). The YAML loader maps the
path to its node (so the error names file:line:col), the trace reader prefixes `header mission`,
and `check` (used by the executors) names the mission's source. The loader checks only the
shape of what it reads (types, known keys, list lengths, formula syntax); what the values must
satisfy is here, so a mission the co-simulation would refuse is refused by `compile` too; on a
well-formed mission that includes what the robots can physically do (`ltlcraft.sim.feasibility`).
"""
from __future__ import annotations

import dataclasses
import difflib
import functools
import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from ltlcraft.errors import SpecError
from ltlcraft.geometry import Shapes, polygon_area, self_intersection
from ltlcraft.mission.model import Mission, Region
from ltlcraft.mission.schema import BOUNDS, SECTIONS

VERSION = 1
N_AGENTS = 2
#: The follower's detector needs whole spin cycles, at least two (sim-notes §4).
MIN_SPIN_CYCLES = 2


@dataclass(frozen=True, slots=True)
class Problem:
    """One broken rule: where (a dotted mission-file path) and what was expected."""

    path: str
    message: str


def bound_text(cls: type, name: str, integer: bool) -> tuple[str, str, float]:
    """(what the field takes in words, the bound's operator or "", the bound) for field `name`."""
    op, bound = BOUNDS[cls].get(name, ("", 0))
    what = f"{'an integer' if integer else 'a number'}{f' {op} {bound:g}' if op else ''}"
    return what, op, bound


def _sections(obj: Any, path: str) -> Iterator[Problem]:
    """The lower bounds of every numeric field of a defaulted section (and its sub-sections)."""
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        sub = f"{path}.{f.name}"
        if dataclasses.is_dataclass(value):
            yield from _sections(value, sub)
            continue
        what, op, bound = bound_text(type(obj), f.name, isinstance(value, int))
        if op and not (value > bound if op == ">" else value >= bound):
            yield Problem(sub, f"expected {what}, got {value:g}")


def _close(word: str, known: list[str], what: str) -> str:
    close = difflib.get_close_matches(word, known, n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else f"; known {what}: {', '.join(known)}"


def problems(mission: Mission, *, executable: bool = True) -> Iterator[Problem]:
    """Every broken rule of `mission`, in the order of the mission file's sections. With
    `executable` (a mission to compile or run), also what the robots cannot do on it
    (`ltlcraft.sim.feasibility`); a recorded mission (a trace's or a log's header) is judged by
    what happened, so it is held to the well-formedness rules only."""
    if mission.version != VERSION:
        yield Problem("version", f"unsupported format version {mission.version}; this ltlcraft reads version {VERSION}")
    yield from _names(mission)
    (x0, y0), (x1, y1) = mission.workspace.bounds
    if not (x0 < x1 and y0 < y1):
        yield Problem("workspace.bounds",
                      f"expected xmin < xmax and ymin < ymax, got {[x0, y0]}, {[x1, y1]}")
    if not mission.regions:
        yield Problem("regions", "expected at least one region")
    for r in mission.regions:
        path = f"regions.{r.name}"
        (cx, cy), radius = r.center, r.radius
        if not radius > 0:
            yield Problem(f"{path}.radius", f"expected a number > 0, got {radius:g}")
        elif not (x0 + radius <= cx <= x1 - radius and y0 + radius <= cy <= y1 - radius):
            yield Problem(f"{path}.center", f"region ({cx}, {cy}) radius {radius} is not inside the workspace "
                          f"bounds [{x0}, {y0}]..[{x1}, {y1}]")
    yield from _obstacles(mission)
    yield from _transitions(mission)
    for key, cls in SECTIONS.items():
        section = getattr(mission, key)
        if type(section) is cls:
            yield from _sections(section, key)
    structural = [*_agents(mission), *_protocol(mission)]
    yield from structural
    if not structural:
        structural = list(_placement(mission, executable))
        yield from structural
    if executable and not structural:   # what the robots can do, on a mission otherwise well formed
        from ltlcraft.sim.feasibility import problems as physical

        yield from physical(mission)


def _names(mission: Mission) -> Iterator[Problem]:
    """The mission's, each region's, agent's and service's name: none may be empty or blank."""
    named = [("name", mission.name)]
    named += [(f"regions.{r.name}", r.name) for r in mission.regions]
    for a in mission.agents:
        named.append((f"agents.{a.name}", a.name))
        named += [(f"agents.{a.name}.services.{region}", s) for region, ss in a.services for s in ss]
    for path, name in named:
        if not name.strip():
            yield Problem(path, "expected a name, got an empty one" if not name else
                          f"expected a name, got {name!r} (blank: empty but for spaces)")


def _agents(mission: Mission) -> Iterator[Problem]:
    agents = mission.agents
    if len(agents) != N_AGENTS:
        yield Problem("agents", f"expected exactly {N_AGENTS} agents (the method is for two robots carrying "
                      f"one object), got {len(agents)}")
        return
    (x0, y0), (x1, y1) = mission.workspace.bounds
    regions = [r.name for r in mission.regions]
    owner: dict[str, str] = {}
    for a in agents:
        path = f"agents.{a.name}"
        yield from _sections(a.robot, f"{path}.robot")
        if not (x0 <= a.start[0] <= x1 and y0 <= a.start[1] <= y1):
            yield Problem(f"{path}.start", f"start ({a.start[0]}, {a.start[1]}) is outside the workspace bounds")
        if not a.services:
            yield Problem(f"{path}.services", "expected at least one region with a service")
        for region, services in a.services:
            sub = f"{path}.services.{region}"
            if region not in regions:
                yield Problem(sub, f"unknown region '{region}'{_close(region, regions, 'regions')}")
            if not services:
                yield Problem(sub, "expected a list of service names")
            for i, service in enumerate(services):
                where = f"{sub}[{i}]"
                if '"' in service:
                    yield Problem(where, f"service name {service!r} contains a double quote, so no goal could name it")
                elif owner.get(service, a.name) != a.name:
                    yield Problem(where, f"service '{service}' is already offered by agent {owner[service]}; "
                                  "the two agents' services must be disjoint")
                elif service in services[:i]:
                    yield Problem(where, f"service '{service}' listed twice")
                owner[service] = a.name
    for a in agents:  # after all services are known, so a foreign service is named as such
        offered = sorted(a.service_names)
        for atom in sorted(a.goal.atoms()):
            if atom not in offered:
                why = (f"it is a service of agent {owner[atom]}" if atom in owner
                       else f"{a.name} offers {', '.join(offered)}")
                yield Problem(f"agents.{a.name}.goal",
                              f"the goal names service '{atom}', which {a.name} offers at no region ({why})")
    leaders = [a.name for a in agents if a.leader]
    if len(leaders) != 1:
        got = "none" if not leaders else " and ".join(leaders)
        yield Problem("agents", f"exactly one agent must start as leader ('leader: true'), got {got}")
    a, b = agents
    obj = mission.object
    d = math.dist(a.start[:2], b.start[:2])
    lo, hi = obj.length - obj.max_force / obj.stiffness, obj.length
    if not lo < d < hi:
        yield Problem(f"agents.{b.name}.start",
                      f"the start poses do not hold the object: {a.name} and {b.name} start {d:.3f} m apart, "
                      f"need L0 - F̄/k_s < d < L0, i.e. {lo:.3f} < d < {hi:.3f}")


def _protocol(mission: Mission) -> Iterator[Problem]:
    p = mission.protocol
    cycles = p.f_syn * p.t_syn
    if not math.isfinite(cycles) or abs(cycles - round(cycles)) > 1e-9 or cycles < MIN_SPIN_CYCLES:
        yield Problem("protocol.t_syn", f"t_syn * f_syn must be a whole number of spin cycles "
                      f"(>= {MIN_SPIN_CYCLES}), got {p.t_syn:g} * {p.f_syn:g} = {cycles:g}")
    sim = mission.simulation
    steps = 1.0 / (sim.sample_rate * sim.dt)
    if sim.sample_rate * sim.dt > 1.0 + 1e-9:
        yield Problem("simulation.sample_rate", f"the trace sample rate {sim.sample_rate:g} Hz exceeds the "
                      f"simulation rate 1/dt = {1.0 / sim.dt:g} Hz")
    elif not abs(steps - round(steps)) <= 1e-9 * steps:
        # Samples fall on the step grid: an uneven period would make the intervals alternate
        # (33 and 34 ms at 30 Hz), which no trace at the stated rate has.
        yield Problem("simulation.sample_rate", f"the sample period 1/{sim.sample_rate:g} Hz = "
                      f"{1.0 / sim.sample_rate:.6g} s is not a whole number of simulation steps "
                      f"(dt = {sim.dt:g} s, {steps:.4g} steps; the nearest rate that is: "
                      f"{1.0 / (max(1, round(steps)) * sim.dt):.6g} Hz)")


def _obstacles(mission: Mission) -> Iterator[Problem]:
    """Each obstacle a disc of radius > 0 or a simple polygon of non-zero area; names unique
    against the regions' (a figure labels both)."""
    regions = {r.name for r in mission.regions}
    for o in mission.obstacles:
        path = f"obstacles.{o.name}"
        if not o.name.strip():
            yield Problem(path, "expected a name, got an empty one")
        if o.name in regions:
            yield Problem(path, f"obstacle '{o.name}' has the name of a region")
        if len(o.vertices) == 1:
            if not o.radius > 0:
                yield Problem(f"{path}.circle.radius", f"expected a number > 0, got {o.radius:g}")
            continue
        if o.radius != 0 or len(o.vertices) < 3:
            yield Problem(path, f"expected a polygon of at least 3 vertices or a circle, got {len(o.vertices)} "
                          f"vertices and radius {o.radius:g}")
            continue
        crossing = self_intersection(o.vertices)
        if _collinear(o.vertices):   # (its edges overlap too, which is not what is wrong)
            yield Problem(f"{path}.polygon", "the polygon has no area: its vertices lie on one line")
        elif crossing is not None:
            i, j = crossing
            n = len(o.vertices)
            what = (f"vertex {i} repeats vertex {(i + 1) % n}" if i == j else
                    f"edge {i}–{(i + 1) % n} meets edge {j}–{(j + 1) % n}")
            yield Problem(f"{path}.polygon", f"the polygon intersects itself ({what}; vertices counted from 0)")
        elif abs(polygon_area(o.vertices)) < 1e-12:
            yield Problem(f"{path}.polygon", "the polygon has no area")


def _collinear(vertices: tuple[tuple[float, float], ...]) -> bool:
    """Whether every vertex lies on the line through the first and the farthest from it."""
    x0, y0 = vertices[0]
    far = max(vertices, key=lambda v: math.hypot(v[0] - x0, v[1] - y0))
    dx, dy = far[0] - x0, far[1] - y0
    scale = math.hypot(dx, dy)
    return scale == 0 or all(abs(dx * (y - y0) - dy * (x - x0)) <= 1e-12 * scale * (1 + scale) for x, y in vertices)


def _transitions(mission: Mission) -> Iterator[Problem]:
    regions = [r.name for r in mission.regions]
    for i, t in enumerate(mission.transitions):
        path = f"transitions[{i}]"
        for k, name in enumerate((t.a, t.b)):
            if name not in regions:
                yield Problem(f"{path}[{k}]", f"unknown region '{name}'{_close(name, regions, 'regions')}")
        if t.a == t.b:
            yield Problem(path, f"a transition joins two regions, got {t.a} twice")
        if t.cost is not None and not t.cost >= 0:
            yield Problem(f"{path}.cost", f"expected a cost >= 0, got {t.cost:g}")


def _placement(mission: Mission, executable: bool) -> Iterator[Problem]:
    """With obstacles: no region centre inside one, with `executable` none too near one for the
    pair to stand there (`_standing`: what the robots can do, so a recorded mission is not held to
    it), no footprint or the rod between the starts touching one, and every region an agent
    serves reachable from its start along the roadmap."""
    if not mission.obstacles or any(len(o.vertices) < 3 and not o.is_circle for o in mission.obstacles):
        return
    import numpy as np

    shapes = Shapes.of_obstacles(mission.obstacles)
    centres = np.array([r.center for r in mission.regions], dtype=float).reshape(-1, 2)
    gaps = shapes.clearance(centres[:, 0], centres[:, 1])
    inside = gaps <= 0.0
    close = False
    for r, bad, gap in zip(mission.regions, inside, gaps, strict=True):
        if bad:
            yield Problem(f"regions.{r.name}.center", f"region {r.name}'s centre ({r.center[0]:g}, {r.center[1]:g}) "
                          f"is inside an obstacle ({nearest(mission, r.center)})")
            continue
        problem = _standing(mission, shapes, r, float(gap)) if executable else None
        if problem is not None:
            close = True
            yield problem
    starts = np.array([a.start[:2] for a in mission.agents], dtype=float)
    gap = shapes.clearance(starts[:, 0], starts[:, 1])
    blocked = False
    for a, g in zip(mission.agents, gap, strict=True):
        if g < a.robot.radius:
            blocked = True
            yield Problem(f"agents.{a.name}.start", f"robot {a.name}'s footprint (radius {a.robot.radius:g} m) at "
                          f"({a.start[0]:g}, {a.start[1]:g}) touches an obstacle ({nearest(mission, a.start[:2])})")
    if not blocked and shapes.segment_clearance(starts[:1], starts[1:])[0] <= 0.0:
        blocked = True
        yield Problem(f"agents.{mission.agents[1].name}.start", "the object between the two start poses crosses an "
                      "obstacle")
    if blocked or close or inside.any():
        return
    from ltlcraft.mission.roadmap import mission_roadmap

    names = [r.name for r in mission.regions]
    for a in mission.agents:
        cost = mission_roadmap(mission).costs(np.vstack([starts[[mission.agents.index(a)]], centres])).dist[0, 1:]
        served = {region for region, _ in a.services}
        for name, c in zip(names, cost, strict=True):
            if name in served and not np.isfinite(c):
                yield Problem(f"regions.{name}.center", f"no collision-free path for the pair reaches region {name} "
                              f"from {a.name}'s start (the route keeps {_clearance(mission):.3g} m from every "
                              "obstacle: the footprint plus the rod's off-tracking in a turn)")


def _standing(mission: Mission, shapes: Shapes, region: Region, gap: float) -> Problem | None:
    """Whether the pair can stand with its leader on the region's centre, by the leader's own rule
    (`ltlcraft.sim.manoeuvre.goal_poses`, from which it plans every manoeuvre to a region): the
    leader's footprint plus its tracking margin off every obstacle, and at some heading of the
    object the partner's footprint plus that margin and the object that margin off too (either
    robot may lead there: the larger footprint counts). Else the leader finds no manoeuvre and
    never arrives; the problem names the distance, the need and the nearest obstacle."""
    from ltlcraft.sim.leader import TRACK_MARGIN
    from ltlcraft.sim.manoeuvre import Arena, goal_poses

    radius = max(a.robot.radius for a in mission.agents)
    need = radius + TRACK_MARGIN
    (cx, cy), path = region.center, f"regions.{region.name}.center"
    where = f"region {region.name}'s centre ({cx:g}, {cy:g})"
    if gap < need:
        return Problem(path, f"{where} is {gap:.3g} m from obstacle {nearest(mission, region.center)}; the leader "
                       f"stands there with its footprint (radius {radius:g} m) and its tracking margin "
                       f"({TRACK_MARGIN:g} m) off every obstacle, so it needs {need:.3g} m")
    obj = mission.object
    rod = obj.length - mission.controllers.f_d / obj.stiffness
    if gap >= rod + need:                  # no obstacle within the object's reach of the centre
        return None
    arena = Arena.of(mission.workspace.bounds, radius, radius, TRACK_MARGIN, shapes)
    if goal_poses(region.center, rod, arena):
        return None
    return Problem(path, f"{where}: the pair cannot stand with its leader there: at every heading of the "
                   f"object ({rod:.3g} m at the force set-point) the partner's footprint (radius {radius:g} m) "
                   f"or the object comes within the tracking margin ({TRACK_MARGIN:g} m) of an obstacle (nearest: "
                   f"{nearest(mission, region.center)}) or of the workspace's edge")


def nearest(mission: Mission, point: tuple[float, ...]) -> str:
    """The obstacle nearest a point, named for a message."""
    import numpy as np

    x, y = np.array(point[0]), np.array(point[1])
    gaps = [float(Shapes.of_obstacles((o,)).clearance(x, y)) for o in mission.obstacles]
    return mission.obstacles[int(np.argmin(gaps))].name


def _clearance(mission: Mission) -> float:
    from ltlcraft.mission.roadmap import pair_clearance

    return pair_clearance(mission)


def check(mission: Mission) -> None:
    """Raise SpecError naming the mission's source and the first broken rule, if any. A mission
    that passed is remembered (missions are frozen): a sweep runs one mission many times, and
    the drivability rules plan manoeuvres (~50 ms for the paper mission, a fifth of a compiled run).
    No rule reads the seed, so missions that differ only in it (a sweep's runs) share the check."""
    _checked(dataclasses.replace(mission, simulation=dataclasses.replace(mission.simulation, seed=0)))


@functools.lru_cache(maxsize=32)
def _checked(mission: Mission) -> None:
    for problem in problems(mission):
        raise SpecError(f"{mission.source or mission.name}: {problem.path}: {problem.message}")
