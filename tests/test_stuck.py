"""A room the leader cannot drive: `compile` refuses a region the pair cannot stand on (exit 2,
located), and a leader that finds no manoeuvre to its target hands the lead over within a bounded
time instead of standing as a silent leader (which made two leaders once its partner claimed)."""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest
from worlds import WALL

from ltlcraft.cli import main
from ltlcraft.mission.model import Obstacle
from ltlcraft.mission.spec import load_mission
from ltlcraft.nesting import synthesized
from ltlcraft.sim import leader
from ltlcraft.sim.backend import header
from ltlcraft.sim.world import simulate
from ltlcraft.trace import Claim, Lead, SyncDetected, Yield
from ltlcraft.trace.write import TraceWriter
from ltlcraft.verify import verify_trace
from ltlcraft.vocab import CheckName

RADIUS = 0.2                                  # both robots' footprint in WALL (the default)
NEED = RADIUS + leader.TRACK_MARGIN           # what the leader keeps from obstacles where it stands
P3 = (4.5, 3.0)                               # region P3 of WALL, served by G


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "m.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def pillar_at(gap: float) -> str:
    """WALL with its pillar (radius 0.2) moved to `gap` m beside P3's centre (edge to centre)."""
    old = "pillar: {circle: {center: [5.3, 2.0], radius: 0.2}}"
    assert old in WALL
    return WALL.replace(old, f"pillar: {{circle: {{center: [{P3[0] + 0.2 + gap}, {P3[1]}], radius: 0.2}}}}")


@pytest.mark.parametrize("short", [0.16, 0.02])
def test_a_region_nearer_an_obstacle_than_the_leader_needs_is_refused_located(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], short: float) -> None:
    gap = NEED - short
    path = write(tmp_path, pillar_at(gap))
    assert main(["compile", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}:7:16: regions.P3.center: region P3's centre (4.5, 3) is {gap:.3g} m from obstacle pillar" in err
    assert f"so it needs {NEED:.3g} m" in err and "Traceback" not in err


def test_a_region_just_clear_of_what_the_leader_needs_compiles(tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["compile", str(write(tmp_path, pillar_at(NEED + 0.02)))]) == 0
    assert "certified" in capsys.readouterr().out


def test_a_region_the_object_cannot_leave_at_any_heading_is_refused(tmp_path: Path,
                                                                    capsys: pytest.CaptureFixture[str]) -> None:
    # P3 inside a ring of 16 posts 0.6 m out: the leader's footprint fits, the object (0.98 m) has
    # no gap to pass between the posts.
    posts = "".join(f"  post{k}: {{circle: {{center: [{P3[0] + 0.6 * math.cos(k * math.pi / 8):.4f}, "
                    f"{P3[1] + 0.6 * math.sin(k * math.pi / 8):.4f}], radius: 0.08}}}}\n" for k in range(16))
    text = WALL.replace("obstacles:\n", "obstacles:\n" + posts)
    text = text.replace("workspace: {bounds: [[0, 0], [6, 4]]}", "workspace: {bounds: [[0, 0], [6, 4.5]]}")
    path = write(tmp_path, text)
    assert main(["compile", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}:7:16: regions.P3.center: region P3's centre (4.5, 3): the pair cannot stand with its leader" in err
    assert "Traceback" not in err


def room(regions: str, a_services: str, a_goal: str, w2: float) -> str:
    """A 5 × 3 m room with a post at (4.0, 2.4): A leads first and serves `a_services`, G serves P3.
    The race weights are small so that G's stall horizon is ~20 s."""
    return f"""\
version: 1
name: room
workspace: {{bounds: [[0, 0], [5, 3]]}}
regions:
{regions}obstacles:
  post: {{circle: {{center: [4.0, 2.4], radius: 0.2}}}}
agents:
  A: {{start: [2.5, 1.5, 0.0], leader: true, services: {a_services}, goal: "{a_goal}"}}
  G: {{start: [1.53, 1.5, 0.0], services: {{P3: [g3]}}, goal: "GF g3"}}
protocol: {{f_syn: 1.0, t_syn: 3.0, w1: 0.5, w2: {w2}}}
"""


def run_with_post_at(tmp_path: Path, text: str, post: tuple[float, float], duration: float) -> tuple[list, dict]:
    """Plan the mission as written (it compiles), then run the agents with the post moved to `post`
    (where compile refuses it: the agents are run directly); the events and the run-level checks."""
    valid = load_mission(write(tmp_path, text))
    plans = synthesized(valid)
    mission = dataclasses.replace(valid, obstacles=(Obstacle("post", (post,), 0.2),))
    trace = tmp_path / "trace.jsonl"
    events: list = []
    with TraceWriter(trace, header(mission, plans, 0, "cosim")) as writer:
        outcome = simulate(mission, plans, writer, seed=0, cycles=5, duration=duration, on_event=events.append)
        writer.close(outcome.reason)
    checks = {c.name: c for c in verify_trace(trace, mission, min_cycles=1).checks if c.agent is None}
    return events, checks


def test_a_leader_that_finds_no_manoeuvre_hands_over_within_a_bounded_time(tmp_path: Path) -> None:
    # A's only target P2, then 0.1 m from the post: A's first leg has no manoeuvre
    text = room("  P2: {center: [4.0, 1.5], radius: 0.15}\n  P3: {center: [1.0, 0.8], radius: 0.15}\n",
                "{P2: [a2]}", "GF a2", 2.4)
    events, checks = run_with_post_at(tmp_path, text, (4.0, 1.8), 40.0)
    stuck = [e for e in events if isinstance(e, Yield) and e.cause == "stuck"]
    assert stuck and stuck[0].agent == "A"
    # the first plan at t = 0, retries after 1 and 2 more seconds: the third failure hands over
    bound = leader.REPLAN_EVERY * (2 ** (leader.STUCK_PLANS - 1) - 1)
    assert stuck[0].t <= bound + 0.1, stuck[0]
    # G's stall rule re-runs the election (a sync of its own), G claims and leads to P3
    after = [e for e in events if e.t > stuck[0].t]
    sync = next(e for e in after if isinstance(e, SyncDetected) and e.agent == "G")
    assert sync.fallback == "stalled"
    claim = next(e for e in after if isinstance(e, Claim))
    assert claim.agent == "G" and claim.t >= sync.t
    assert any(isinstance(e, Lead) and e.agent == "G" and e.region == "P3" for e in after)
    assert checks[CheckName.PROTOCOL_ONE_LEADER].ok, checks[CheckName.PROTOCOL_ONE_LEADER]
    assert checks[CheckName.PROTOCOL_SYNC_BEFORE_CHANGE].ok


def test_a_robot_due_to_claim_with_no_manoeuvre_abstains_and_follows_its_partner(tmp_path: Path) -> None:
    # region_hugs_pillar's shape: A leads first to P1; its next target P2 is 0.1 m from the post
    # and A's claim comes first (P2 is near, G's P3 far, W2 small)
    text = room("  P1: {center: [2.2, 1.5], radius: 0.15}\n  P2: {center: [3.0, 1.5], radius: 0.15}\n"
                "  P3: {center: [4.5, 0.6], radius: 0.15}\n", "{P1: [a1], P2: [a2]}", "GF a1 & GF a2", 0.5)
    events, checks = run_with_post_at(tmp_path, text, (3.0, 1.8), 45.0)
    leads = [(e.agent, e.region) for e in events if isinstance(e, Lead)]
    assert leads[:2] == [("A", "P1"), ("G", "P3")], leads   # A never claims the leg it cannot drive
    # A's slot came first (its criterion was the smaller), yet the first claim is G's, and A obeys it
    race = {e.agent: e for e in events if e.kind.value in ("spin_end", "sync_detected") and e.t < 30.0}
    assert race["A"].claim_at < race["G"].claim_at, race
    claims = [e for e in events if isinstance(e, Claim)]
    felt = next(e for e in events if isinstance(e, Yield))
    assert claims[0].agent == "G" and felt.agent == "A" and felt.cause == "felt" and felt.t > claims[0].t
    assert checks[CheckName.PROTOCOL_ONE_LEADER].ok, checks[CheckName.PROTOCOL_ONE_LEADER]
    assert checks[CheckName.PROTOCOL_SYNC_BEFORE_CHANGE].ok
