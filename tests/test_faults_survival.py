"""Faults the protocol must survive, not just report: bias during waits, missed claims, missed
syncs, a pair where nobody leads; and a small sweep under faults where both goals progress."""
from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from ltlcraft.mission.model import Mission
from ltlcraft.mission.product import synthesize
from ltlcraft.mission.spec import load_mission
from ltlcraft.sim.agent import WAIT, Agent, Observation, criterion_cap, stall_horizon
from ltlcraft.sim.faults import Bias, Burst, Delay, Saturation
from ltlcraft.sweep.engine import Task, run_task, run_tasks
from ltlcraft.sweep.params import Range, parse_vary, run_seed
from ltlcraft.trace import MODES, Claim, SyncDetected, Yield, read_trace

SPEC = Path(__file__).resolve().parents[1] / "specs" / "paper.yaml"


@pytest.fixture(scope="module")
def paper() -> Mission:
    return load_mission(SPEC)


def short(mission: Mission, duration: float, cycles: int = 1) -> Mission:
    return replace(mission, simulation=replace(mission.simulation, duration=duration, cycles=cycles))


def fixed(key: str, value: float) -> Range:
    return parse_vary(f"{key}={value}")


def wait_drift(trace: Path) -> list[float]:
    """For every stretch where both robots wait: the largest displacement of either robot (m)."""
    c = read_trace(trace).columns
    both = (c.mode == MODES.index("wait")).all(axis=1)
    x, y = c.per_agent("x"), c.per_agent("y")
    edges = np.flatnonzero(np.diff(np.concatenate(([0], both.astype(int), [0]))))
    return [float(np.hypot(x[b:e] - x[b], y[b:e] - y[b]).max()) for b, e in zip(edges[::2], edges[1::2])]


def test_a_03_newton_bias_does_not_walk_the_pair_during_waits(paper: Mission, tmp_path: Path) -> None:
    trace = tmp_path / "bias.jsonl"
    rec = run_task(Task(short(paper, 40.0), 0, run_seed(0, 0), (), (Bias("G", force=0.3),), trace=str(trace)))
    drift = wait_drift(trace)
    assert rec.outcome == "timeout" and len(drift) >= 2  # two waits in 40 s
    assert max(drift) < 0.01  # sim-notes §3: 34 cm in a 6.8 s wait without the deadband


def test_a_missed_claim_is_obeyed_through_the_moved_rule(paper: Mission, tmp_path: Path) -> None:
    deaf = tuple(fixed(f"controllers.claim_{k}", 1000.0) for k in ("force", "torque", "lateral"))
    trace = tmp_path / "deaf.jsonl"
    rec = run_task(Task(short(paper, 25.0), 0, run_seed(0, 0), deaf, trace=str(trace)))   # the first election
    events = read_trace(trace).events
    claims = [e for e in events if isinstance(e, Claim)]
    yields = [e for e in events if isinstance(e, Yield)]
    assert [e.agent for e in claims] == ["A"]  # G never claims as well
    assert [(e.agent, e.cause) for e in yields] == [("G", "moved")]
    g_slot = next(e for e in events if isinstance(e, SyncDetected) and e.agent == "G").claim_at
    assert claims[0].t < g_slot and yields[0].t == pytest.approx(g_slot, abs=0.002)  # at its own slot
    assert rec.outcome == "timeout" and "protocol.one_leader" not in rec.checks_failed
    assert rec.claims_missed == 1 and rec.recoveries == 1


def test_missed_syncs_do_not_deadlock(paper: Mission) -> None:
    rec = run_task(Task(short(paper, 65.0), 0, run_seed(0, 0), (fixed("controllers.detect_a_min", 100.0),)))
    assert rec.sync_missed >= 2 and rec.provides["A"] >= 3  # the waiting ex-leader re-claims each time
    assert rec.outcome == "timeout" and not rec.deadlock and not rec.checks_failed.get("contact.kept")


def test_a_follower_left_standing_re_runs_the_election(paper: Mission) -> None:
    plans = synthesize(paper)
    centers = {wp.region: paper.region(wp.region).center for wp in plans["G"].suffix}
    diameter = paper.workspace.diameter
    g, p, dt = paper.controllers, paper.protocol, paper.simulation.dt
    agent = Agent("G", plans["G"], centers, 0.0, False, p, g, dt, paper.workspace.bounds, paper.object,
                  paper.agent("G").robot, paper.agent("A").robot.radius)
    horizon = stall_horizon(criterion_cap(diameter, p), p, g)
    pose = paper.agent("G").start
    events: list[tuple[float, str]] = []
    t = 0.0
    while t < horizon + 30.0 and agent.mode != "lead":
        cmd = agent.step(Observation(t, *pose, 6.5, 0.0, 0.0, t))
        events += [(t, kind) for kind, _ in cmd.events]
        t += dt
    kinds = [k for _, k in events]
    assert kinds[:3] == ["sync_detected", "claim", "lead"]
    assert horizon < events[0][0] < horizon + 1.0 and agent.mode == "lead"


def test_both_goals_progress_in_a_sweep_under_faults(paper: Mission) -> None:
    faults = (Bias(force=0.3), Burst(factor=2.0), Saturation(scale=0.7), Delay(delay=0.005))
    tasks = [Task(short(paper, 400.0), i, run_seed(3, i), (parse_vary("simulation.noise.scale=1:1.5"),), faults)
             for i in range(2)]
    for rec in run_tasks(tasks, workers=2):
        assert rec.outcome == "completed" and not rec.deadlock, rec
        assert rec.verdicts == {"A": "certified", "G": "certified"}, rec
        assert rec.provides["A"] >= 3 and rec.provides["G"] >= 2
        assert {f["kind"] for f in rec.faults} == {"bias", "burst", "saturation", "delay"}
        assert not math.isnan(rec.mission_time)


def test_a_held_sample_is_no_claim_but_a_fresh_deviation_is(paper: Mission) -> None:
    """Staleness comes from the reading's timestamp: a held sample (old stamp) is ignored however
    far off it is; the same offset in fresh samples is a claim, and so is it when the fresh
    samples repeat one value exactly (a quantised sensor), which the old equal-value rule missed."""
    plans = synthesize(paper)
    centers = {wp.region: paper.region(wp.region).center for wp in plans["G"].suffix}
    g, p, dt = paper.controllers, paper.protocol, paper.simulation.dt
    pose = paper.agent("G").start

    def waiting_agent() -> tuple[Agent, float]:
        agent = Agent("G", plans["G"], centers, 0.0, False, p, g, dt, paper.workspace.bounds, paper.object,
                      paper.agent("G").robot, paper.agent("A").robot.radius)
        t = 0.0
        while agent.mode != WAIT:  # the stall rule brings a still follower into WAIT
            agent.step(Observation(t, *pose, 6.5, 0.0, 0.0, t))
            t += dt
        return agent, t

    def kinds(agent: Agent, t: float, lateral: list[float], held: bool) -> list[str]:
        noise = np.random.default_rng(0).normal(0.0, 0.01, 2000 + len(lateral) + 1000)  # fresh samples
        values = np.concatenate((noise[:2000], lateral, noise[-1000:]))
        out = []
        for k, v in enumerate(values):
            tk = t + k * dt
            stale = held and 2000 <= k < 2000 + len(lateral)
            stamp = t + 1999 * dt if stale else tk
            out += [kind for kind, _ in agent.step(Observation(tk, *pose, 6.5, 0.0, float(v), stamp)).events]
        return out

    agent, t = waiting_agent()  # a dropout holding one sample 0.3 N off for 100 ms: no claim
    assert kinds(agent, t, [0.3] * 100, held=True) == []
    agent, t = waiting_agent()  # the same offset in samples that stay fresh: a claim is felt
    assert kinds(agent, t, list(0.3 + np.random.default_rng(1).normal(0.0, 0.01, 100)), held=False) == ["yield"]
    agent, t = waiting_agent()  # fresh but quantised: one value repeated exactly is still a claim
    assert kinds(agent, t, [0.3] * 100, held=False) == ["yield"]
