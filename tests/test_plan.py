"""Plans: golden plans of the example specs (costs from an independent brute force), certify,
canonical form, JSON round trip, rendering, and the explanations of unsatisfiable goals."""
from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from ltlcraft.errors import SpecError, UnsatisfiableError
from ltlcraft.logic.lasso import holds
from ltlcraft.logic.parse import parse
from ltlcraft.mission.model import Mission
from ltlcraft.mission.plan import (
    Cost, Plan, Waypoint, canonical, certify, plan_from_json, plan_to_json, plans_from_json, plans_to_json, render,
)
from ltlcraft.mission.product import plan_instance, synthesize
from ltlcraft.mission.spec import load_mission

SPECS = Path(__file__).parents[1] / "specs"

# Golden plans: (prefix, suffix) as "region:service" strings.
GOLDEN = {
    "paper": {"A": ([], ["P1:pA1", "P4:pA4", "P5:pA5"]), "G": ([], ["P2:pG2", "P3:pG3"])},
    "surveillance": {"A": ([], ["S1:watch1", "S3:watch3"]), "B": ([], ["S4:scan4", "S2:scan2"])},
    "sequencing": {"A": (["Q1:pick", "Q2:drop"], ["Q1:pick", "Q3:home"]),
                   "B": (["Q4:inspect", "Q6:report"], ["Q5:dock", "Q4:inspect"])},
    "until": {"A": (["U1:fetch"], ["U3:charge", "U2:deliver"]), "B": (["U4:unlock"], ["U5:open", "U6:close"])},
}


def wp(text: str) -> Waypoint:
    region, service = text.split(":")
    return Waypoint(region, service)


def brute_optimum(mission: Mission, agent: str, max_prefix: int = 2, max_cycle: int = 4) -> float:
    """Cheapest lasso over the agent's (region, service) steps, checked by lasso semantics."""
    a = mission.agent(agent)
    goal = a.goal
    where = {r.name: r.center for r in mission.regions}
    steps = [(r, s) for r, ss in a.services for s in ss]
    beta = mission.planner.suffix_weight
    best = math.inf
    for k in range(max_prefix + 1):
        for pre in itertools.product(steps, repeat=k):
            for m in range(1, max_cycle + 1):
                for cyc in itertools.product(steps, repeat=m):
                    pts = [a.start[:2], *(where[r] for r, _ in pre), where[cyc[0][0]]]
                    loop = [where[r] for r, _ in cyc]
                    cost = sum(map(math.dist, pts, pts[1:])) + beta * sum(map(math.dist, loop, loop[1:] + loop[:1]))
                    if cost < best and holds(goal, [frozenset({s}) for _, s in pre], [frozenset({s}) for _, s in cyc]):
                        best = cost
    return best


@pytest.mark.parametrize("spec", sorted(GOLDEN))
def test_golden_plans_are_optimal_and_certified(spec: str) -> None:
    mission = load_mission(SPECS / f"{spec}.yaml")
    plans = synthesize(mission)
    assert sorted(plans) == sorted(GOLDEN[spec])
    for agent, (prefix, suffix) in GOLDEN[spec].items():
        plan = plans[agent]
        assert (plan.prefix, plan.suffix) == (tuple(map(wp, prefix)), tuple(map(wp, suffix)))
        assert plan.certified and certify(plan, mission)
        assert plan.cost.total == pytest.approx(brute_optimum(mission, agent), rel=1e-9)
        assert plan.cost.total == pytest.approx(plan.cost.prefix + mission.planner.suffix_weight * plan.cost.suffix)


def test_synthesis_is_deterministic() -> None:
    mission = load_mission(SPECS / "until.yaml")
    assert synthesize(mission) == synthesize(mission)


def test_certify_rejects_wrong_service_word_or_cost() -> None:
    mission = load_mission(SPECS / "paper.yaml")
    good = synthesize(mission)["A"]
    assert certify(good, mission)
    moved = Plan("A", (), (Waypoint("P2", "pA1"),) + good.suffix[1:], good.cost, True)
    assert not certify(moved, mission)  # pA1 is not offered at P2
    short = Plan("A", (), good.suffix[:2], good.cost, True)
    assert not certify(short, mission)  # never provides pA5
    wrong_cost = Plan("A", good.prefix, good.suffix, Cost(good.cost.prefix, good.cost.suffix, good.cost.total + 1), True)
    assert not certify(wrong_cost, mission)
    assert not certify(Plan("Z", good.prefix, good.suffix, good.cost, True), mission)


def test_canonical_folds_the_prefix_tail_and_repeated_cycles() -> None:
    a, b, c = Waypoint("R1", "a"), Waypoint("R2", "b"), Waypoint("R3", "c")
    assert canonical([c, a, b], [a, b, a, b]) == ((c,), (a, b))
    assert canonical([a, b, c], [a, b, c]) == ((), (a, b, c))
    assert canonical([c, a], [b, c, a]) == ((), (c, a, b))
    assert canonical([a], [b]) == ((a,), (b,))


def test_json_round_trip_and_malformed_json() -> None:
    mission = load_mission(SPECS / "sequencing.yaml")
    plans = synthesize(mission)
    for plan in plans.values():
        assert plan_from_json(plan_to_json(plan), mission=mission) == plan
    doc = plans_to_json(mission.name, plans)
    assert doc["spec"] == "sequencing" and plans_from_json(doc, mission) == plans
    assert doc["agents"]["A"]["prefix"] == [{"region": "Q1", "service": "pick"}, {"region": "Q2", "service": "drop"}]
    broken = plan_to_json(plans["A"])
    del broken["suffix"]
    with pytest.raises(SpecError, match="malformed plan JSON"):
        plan_from_json(broken, mission=mission)
    with pytest.raises(SpecError, match="malformed plan JSON"):
        plans_from_json({"agents": 3}, mission)
    forged = {**plan_to_json(plans["A"]), "cost": {"prefix": 0.0, "suffix": 0.0, "total": 0.0}}
    assert not plan_from_json(forged, mission=mission).certified  # "certified": true is not trusted


def test_render_shows_prefix_suffix_and_cost() -> None:
    mission = load_mission(SPECS / "paper.yaml")
    plan = synthesize(mission)["A"]
    line = render(plan, 10)
    c = plan.cost
    assert line == (f"A  prefix ε   suffix (P1:pA1 → P4:pA4 → P5:pA5)^ω   "
                    f"cost {c.prefix:.2f} + 10×{c.suffix:.2f} = {c.total:.2f}  certified")


def unsat(goal: str, services: dict[str, list[str]]) -> str:
    regions = {r: ((float(i), 0.0), ss) for i, (r, ss) in enumerate(services.items())}
    with pytest.raises(UnsatisfiableError) as info:
        plan_instance((0.0, 0.0), regions, goal, 10.0)
    return str(info.value)


def test_unsatisfiable_goals_are_explained() -> None:
    assert "unsatisfiable by itself" in unsat("GF a & FG !a", {"R1": ["a"], "R2": ["b"]})
    assert "two or more services in one step (e.g. a and b at once)" in unsat("GF(a & b)", {"R1": ["a"], "R2": ["b"]})
    assert "satisfiable only with steps that provide none" in unsat("G(!a & !b)", {"R1": ["a"], "R2": ["b"]})
    assert "needs service 'e'" in unsat("GF a & GF e", {"R1": ["a"], "R2": ["b"]})


def test_unsatisfiable_mission_goal_exits_1_with_the_agent_named(tmp_path: Path) -> None:
    text = (SPECS / "paper.yaml").read_text().replace('"GF pG2 & GF pG3"', '"GF pG2 & G !pG2"')
    (tmp_path / "x.yaml").write_text(text)
    with pytest.raises(UnsatisfiableError, match="agent G: no plan satisfies the goal") as info:
        synthesize(load_mission(tmp_path / "x.yaml"))
    assert info.value.exit_code == 1


def test_regions_without_service_give_the_empty_letter() -> None:
    regions = {"R0": ((1.0, 0.0), ["a"]), "R1": ((2.0, 0.0), []), "R2": ((9.0, 0.0), ["b"])}
    plan = plan_instance((0.0, 0.0), regions, "GF a & GF !a & G !b", 10.0)
    assert set(plan.suffix) == {Waypoint("R0", "a"), Waypoint("R1", None)}
    assert plan.cost.total == pytest.approx(1.0 + 10 * 2.0)


GOALS = ["GF a & GF b", "GF a & GF b & G !c", "F(a & F b) & GF c", "(!b U a) & GF b", "GF(a & X b)", "FG a | GF b & GF c"]


def brute_instance(start: tuple[float, float], regions: dict[str, tuple[tuple[float, float], list[str]]],
                   goal: str, beta: float, max_prefix: int = 2, max_cycle: int = 3) -> float:
    f = parse(goal)
    steps = [(c, s) for c, ss in regions.values() for s in ss]
    best = math.inf
    for k in range(max_prefix + 1):
        for pre in itertools.product(steps, repeat=k):
            for m in range(1, max_cycle + 1):
                for cyc in itertools.product(steps, repeat=m):
                    pts = [start, *(c for c, _ in pre), cyc[0][0]]
                    loop = [c for c, _ in cyc]
                    cost = sum(map(math.dist, pts, pts[1:])) + beta * sum(map(math.dist, loop, loop[1:] + loop[:1]))
                    if cost < best and holds(f, [frozenset({s}) for _, s in pre], [frozenset({s}) for _, s in cyc]):
                        best = cost
    return best


@pytest.mark.parametrize("goal", GOALS)
def test_plans_match_a_semantic_brute_force_on_random_instances(goal: str) -> None:
    rng = np.random.default_rng(7)
    for _ in range(3):
        pts = rng.uniform(0, 4, size=(4, 2))
        regions = {f"R{i}": ((float(x), float(y)), [s]) for i, ((x, y), s) in enumerate(zip(pts, "abca"))}
        start = (float(rng.uniform(0, 4)), float(rng.uniform(0, 4)))
        beta = float(rng.choice([1.0, 10.0]))
        plan = plan_instance(start, regions, goal, beta)
        assert plan.cost.total == pytest.approx(brute_instance(start, regions, goal, beta), rel=1e-9)
