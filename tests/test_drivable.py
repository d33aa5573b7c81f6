"""The drivability check of `compile` (`ltlcraft.mission.drivable`): a plan step the pair cannot
drive (the leader's manoeuvre planner finds no manoeuvre) is refused at its region, and what it
refuses really is undrivable: run anyway, the leader gets stuck there."""
from __future__ import annotations

from pathlib import Path

import pytest
from worlds import WALL, WALL_RUN

from ltlcraft.cli import main
from ltlcraft.errors import SpecError
from ltlcraft.mission.drivable import stuck_steps
from ltlcraft.mission.product import synthesize
from ltlcraft.mission.spec import load_mission
from ltlcraft.sim.backend import header
from ltlcraft.sim.world import simulate
from ltlcraft.trace import Provide, Yield
from ltlcraft.trace.write import TraceWriter

SPECS = Path(__file__).resolve().parents[1] / "specs"


def corridor(p1: tuple[float, float], turn: bool = True) -> str:
    """A corridor 1.6 m wide along the floor of an 8 × 8 m room (and, with `turn`, up its east
    side): the pair, 0.97 m long, cannot turn round in it. A leads first, facing east with G
    behind it, and serves P1 at `p1` and P2 up the corridor; G serves P3 and P4 east of A."""
    right = "[6.4, 1.6], [6.4, 8.0]" if turn else "[8.0, 1.6], [8.0, 8.0]"
    p2 = "[7.2, 7.0]" if turn else "[7.2, 0.8]"
    p4 = "[7.2, 4.0]" if turn else "[6.0, 0.8]"
    return f"""\
version: 1
name: corridor
workspace: {{bounds: [[0, 0], [8, 8]]}}
regions:
  P1: {{center: [{p1[0]}, {p1[1]}], radius: 0.15}}
  P2: {{center: {p2}, radius: 0.15}}
  P3: {{center: [4.0, 0.8], radius: 0.15}}
  P4: {{center: {p4}, radius: 0.15}}
obstacles:
  block: {{polygon: [[0.0, 1.6], {right}, [0.0, 8.0]]}}
object: {{length: 1.0, stiffness: 250, max_force: 30, torsion: 2.0}}
agents:
  A:
    start: [2.0, 0.8, 0.0]
    leader: true
    services: {{P1: [a1], P2: [a2]}}
    goal: "GF a1 & GF a2"
  G:
    start: [1.03, 0.8, 0.0]
    services: {{P3: [g3], P4: [g4]}}
    goal: "GF g3 & GF g4"
protocol: {{f_syn: 1.0, t_syn: 3.0, w1: 2.0, w2: 2.4}}
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "m.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def test_the_corridor_mission_is_refused_at_the_region_behind_the_pair(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, corridor((1.0, 0.8)))
    assert main(["compile", str(path)]) == 2
    err = capsys.readouterr().err
    # P1 lies behind the follower: reaching it needs the pair turned round, which the corridor forbids
    assert f"{path}:5:16: regions.P1.center: agent A's plan steps from its start to P1, which the pair " \
           "cannot drive: with the follower at (1.03, 0.8) and the object at heading 0°" in err
    assert "finds none to region P1 (1, 0.8)" in err and "nearest obstacle: block" in err
    assert "Traceback" not in err


def test_the_same_corridor_with_the_region_ahead_of_the_pair_compiles(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["compile", str(write(tmp_path, corridor((3.0, 0.8))))]) == 0
    assert "certified" in capsys.readouterr().out


@pytest.mark.parametrize("spec", ["warehouse.yaml", "office.yaml"])
def test_the_examples_with_obstacles_compile_and_every_step_is_driven(spec: str) -> None:
    mission = load_mission(SPECS / spec)
    plans = synthesize(mission, drivable=False)
    assert mission.obstacles and stuck_steps(mission, plans) == []
    assert synthesize(mission) == plans


@pytest.mark.parametrize("text", [WALL, WALL_RUN], ids=["wall", "wall-run"])
def test_the_test_worlds_compile(tmp_path: Path, text: str) -> None:
    mission = load_mission(write(tmp_path, text))
    assert stuck_steps(mission, synthesize(mission, drivable=False)) == []


def test_a_mission_built_in_python_is_refused_under_its_name(tmp_path: Path) -> None:
    import dataclasses

    mission = dataclasses.replace(load_mission(write(tmp_path, corridor((1.0, 0.8)))), source=None)
    with pytest.raises(SpecError, match=r"^corridor: regions\.P1\.center: agent A's plan steps"):
        synthesize(mission)


# P1 behind the follower in the corridor at three places, with and without the turn up the east side
REFUSED = [((1.0, 0.8), True), ((0.8, 0.8), True), ((0.8, 0.8), False)]


@pytest.mark.parametrize(("p1", "turn"), REFUSED)
def test_a_refused_mission_run_anyway_leaves_its_leader_stuck(tmp_path: Path, p1: tuple[float, float],
                                                               turn: bool) -> None:
    mission = load_mission(write(tmp_path, corridor(p1, turn)))
    plans = synthesize(mission, drivable=False)
    (stuck,) = stuck_steps(mission, plans)
    assert (stuck.agent, stuck.a, stuck.b) == ("A", None, "P1")
    events: list = []
    with TraceWriter(tmp_path / "trace.jsonl", header(mission, plans, 0, "cosim")) as writer:
        outcome = simulate(mission, plans, writer, seed=0, cycles=1, duration=8.0, on_event=events.append)
        writer.close(outcome.reason)
    # the leader's own planner, tracking the real (noisy) pair, finds no manoeuvre either: stuck
    assert any(isinstance(e, Yield) and e.agent == "A" and e.cause == "stuck" for e in events), events
    assert not any(isinstance(e, Provide) and e.region == "P1" for e in events)
