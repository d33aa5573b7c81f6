"""The information boundary: an agent acts on its own Observation alone (DESIGN.md)."""
from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

from ltlcraft.mission.product import synthesize
from ltlcraft.mission.spec import load_mission
from ltlcraft.sim import agent as agent_module
from ltlcraft.sim.agent import Controller, Observation
from ltlcraft.sim.physics import Plant
from ltlcraft.sim.world import build_controllers, simulate
from ltlcraft.trace import TraceWriter

ROOT = Path(__file__).resolve().parents[1]
#: What an agent may be built from: controllers, detectors, the mission's plain data types and the
#: roadmap of its obstacles (the map, agreed before start).
ALLOWED = {"ltlcraft.mission.model", "ltlcraft.mission.plan", "ltlcraft.mission.roadmap", "ltlcraft.sim.follower",
           "ltlcraft.sim.leader", "ltlcraft.sim.racing", "ltlcraft.sim.sync",
           "ltlcraft.vocab"}  # vocab: the names of modes and events
#: What holds the true state of both robots: never reachable from agent code, even indirectly.
FORBIDDEN = {"ltlcraft.sim.world", "ltlcraft.sim.physics", "ltlcraft.sim.backend", "ltlcraft.trace"}


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """35 s of the paper mission (one full election), every observation and command recorded."""
    mission = load_mission(ROOT / "specs" / "paper.yaml")
    plans = synthesize(mission)
    log: dict[str, list] = {"A": [], "G": []}
    with TraceWriter(tmp_path_factory.mktemp("b") / "t.jsonl", {}) as w:
        simulate(mission, plans, w, seed=2, cycles=1, duration=35.0,
                 observer=lambda name, obs, cmd: log[name].append((obs, cmd)))
        w.close("duration")
    return mission, plans, log


def _ltlcraft_imports(module_name: str) -> set[str]:
    tree = ast.parse(Path(importlib.import_module(module_name).__file__).read_text(encoding="utf-8"))
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            found.add(node.module)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
    return {m for m in found if m.startswith("ltlcraft")}


def test_recorded_observations_alone_reproduce_the_commands(recorded):
    mission, plans, log = recorded
    betas = Plant(mission.object, (mission.agents[0].start, mission.agents[1].start), mission.simulation.dt).betas
    fresh = build_controllers(mission, plans, betas)
    kinds = set()
    for ag in fresh:
        for obs, cmd in log[ag.name]:
            again = ag.step(obs)
            assert again == cmd, obs.t
            kinds.update(k for k, _ in cmd.events)
    assert {"arrive", "spin_end", "sync_detected", "claim", "yield"} <= kinds


def test_agent_code_cannot_reach_the_world_or_the_plant():
    assert _ltlcraft_imports("ltlcraft.sim.agent") <= ALLOWED
    seen, todo = set(), ["ltlcraft.sim.agent"]
    while todo:
        for dep in _ltlcraft_imports(todo.pop()) - seen:
            seen.add(dep)
            todo.append(dep)
    assert not seen & FORBIDDEN, seen & FORBIDDEN
    assert not hasattr(agent_module, "Plant") and not hasattr(agent_module, "simulate")


def test_observation_holds_only_own_pose_and_own_sensor():
    assert Observation._fields == ("t", "x", "y", "theta", "F", "T", "lateral", "stamp")  # stamp: own sensor's


def _reachable(obj, depth=0, seen=None):
    """Every object reachable from `obj` through attributes, containers and slots."""
    seen = set() if seen is None else seen
    if id(obj) in seen or depth > 6 or isinstance(obj, (int, float, str, bytes, complex, type(None))):
        return
    seen.add(id(obj))
    yield obj
    children = []
    if isinstance(obj, dict):
        children = [*obj.keys(), *obj.values()]
    elif isinstance(obj, (list, tuple, set, frozenset)) or type(obj).__name__ == "deque":
        children = list(obj)
    else:
        children = list(getattr(obj, "__dict__", {}).values())
        for cls in type(obj).__mro__:
            for slot in getattr(cls, "__slots__", ()):
                if hasattr(obj, slot):
                    children.append(getattr(obj, slot))
    for c in children:
        yield from _reachable(c, depth + 1, seen)


def test_a_running_agent_holds_no_reference_to_the_partner_or_the_world(recorded):
    mission, plans, _ = recorded
    betas = Plant(mission.object, (mission.agents[0].start, mission.agents[1].start), mission.simulation.dt).betas
    a, g = build_controllers(mission, plans, betas)
    for ag in (a, g):
        ag.step(Observation(0.0, *mission.agent(ag.name).start, 7.3, 0.0, 0.0, 0.0))
    for ag, other in ((a, g), (g, a)):
        objs = list(_reachable(ag))
        assert not any(o is other for o in objs)
        assert not any(isinstance(o, (Plant, TraceWriter)) for o in objs)
        assert [o for o in objs if isinstance(o, Controller)] == [ag]
        services = {o.service for o in objs if type(o).__name__ == "Waypoint"}
        assert services == set(mission.agent(ag.name).service_names)   # its own plan, not the partner's


def test_an_agent_knows_only_the_regions_of_its_own_plan(recorded):
    """The partner's regions (where its goal leads) are not part of what an agent is given."""
    mission, plans, _ = recorded
    betas = Plant(mission.object, (mission.agents[0].start, mission.agents[1].start), mission.simulation.dt).betas
    for ag in build_controllers(mission, plans, betas):
        plan = plans[ag.name]
        handed = ag._centers  # noqa: SLF001 - the test inspects what the agent was handed
        own = {wp.region for wp in (*plan.prefix, *plan.suffix)}
        assert set(handed) == own
        others = {r.center for r in mission.regions if r.name not in own}
        assert others and not others & set(handed.values())
