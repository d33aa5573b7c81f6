"""Edge cases of the leader's manoeuvres (`ltlcraft.sim.manoeuvre`)."""
from __future__ import annotations

import dataclasses
from pathlib import Path

from ltlcraft.mission.product import synthesize
from ltlcraft.mission.spec import load_mission
from ltlcraft.sim.backend import RunOptions, run
from ltlcraft.sim.manoeuvre import Path as Manoeuvre
from ltlcraft.sim.manoeuvre import reeds_shepp
from ltlcraft.trace import read_trace

SPECS = Path(__file__).resolve().parents[1] / "specs"


def test_a_path_without_pieces_samples_its_start() -> None:
    """`reeds_shepp` from a pose to itself offers the empty word first; sampling it used to raise
    IndexError (a leader starting on its first waypoint's centre crashed the run)."""
    start = (1.0, 2.0, 0.5)
    empty = reeds_shepp(start, start, 0.5)[0]
    assert empty.pieces == () and empty.length == 0.0
    s = Manoeuvre(start, (), 0.0, 0).sample(0.01)
    assert (s.x.tolist(), s.y.tolist(), s.theta.tolist()) == ([1.0], [2.0], [0.5])
    assert (s.curvature.tolist(), s.direction.tolist(), s.left.tolist()) == ([0.0], [1.0], [0.0])


def test_a_leader_starting_on_its_first_waypoint_serves_it(tmp_path: Path) -> None:
    mission = load_mission(SPECS / "paper.yaml")
    leader = next(a for a in mission.agents if a.leader)
    plans = synthesize(mission)
    first = (*plans[leader.name].prefix, *plans[leader.name].suffix)[0].region
    center = next(r.center for r in mission.regions if r.name == first)
    partner = next(a for a in mission.agents if not a.leader)
    dx, dy = partner.start[0] - leader.start[0], partner.start[1] - leader.start[1]
    moved = [dataclasses.replace(a, start=(center[0], center[1], a.start[2])) if a.leader else
             dataclasses.replace(a, start=(center[0] + dx, center[1] + dy, a.start[2])) for a in mission.agents]
    mission = dataclasses.replace(mission, agents=tuple(moved))
    out = tmp_path / "t.jsonl"
    result = run(mission, synthesize(mission), RunOptions(out, duration=30.0, engine="python"))
    assert result.legs >= 1
    provides = [e for e in read_trace(out).events if e.kind == "provide" and e.agent == leader.name]
    assert provides and provides[0].region == first
