"""The whole protocol: the paper's leadership order, contact and funnels held, synchronisation,
claims, a second mission, determinism."""
from __future__ import annotations

import dataclasses
import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest

from ltlcraft.errors import SpecError
from ltlcraft.mission.codec import mission_to_json
from ltlcraft.mission.model import Agent, Mission, ObjectParams, Region, SimSettings, Workspace
from ltlcraft.mission.product import synthesize
from ltlcraft.mission.spec import load_mission
from ltlcraft.sim.backend import RunOptions, execute, run
from ltlcraft.sim.faults import Bias, Saturation
from ltlcraft.sim import leader
from ltlcraft.trace import MODES, iter_records, read_trace

ROOT = Path(__file__).resolve().parents[1]
PAPER_ORDER = ["A:P1", "A:P4", "G:P2", "G:P3", "A:P5"]
SEEDS = (0, 1, 2)


@pytest.fixture(scope="module")
def paper():
    mission = load_mission(ROOT / "specs" / "paper.yaml")
    return mission, synthesize(mission)


@pytest.fixture(scope="module")
def paper_traces(paper, tmp_path_factory):
    """Each seed until both agents completed 2 suffix cycles (~215 s simulated)."""
    mission, plans = paper
    out = tmp_path_factory.mktemp("paper")
    return {s: read_trace(execute(mission, plans, RunOptions(out / f"s{s}.jsonl", seed=s, cycles=2, duration=400)).trace)
            for s in SEEDS}


def _kind(trace, kind):
    return [e for e in trace.events if e.kind == kind]


def _word(trace, agent):
    return [e.service for e in _kind(trace, "provide") if e.agent == agent]


def _plan_word(plan, n):
    return [w.service for w in itertools.islice(itertools.chain(plan.prefix, itertools.cycle(plan.suffix)), n)]


@pytest.mark.parametrize("seed", SEEDS)
def test_paper_order_and_fair_alternation(paper, paper_traces, seed):
    _, plans = paper
    tr = paper_traces[seed]
    assert tr.end.reason == "cycles_done"
    order = [f"{e.agent}:{e.region}" for e in _kind(tr, "arrive")]
    assert order[:5] == PAPER_ORDER
    leaders = [o.split(":")[0] for o in order]
    assert max(len(list(g)) for _, g in itertools.groupby(leaders)) <= 2
    for agent, plan in plans.items():                 # each provides its plan's word, 2 cycles at least
        word = _word(tr, agent)
        assert word == _plan_word(plan, len(word))
        assert len(word) >= len(plan.prefix) + 2 * len(plan.suffix)


@pytest.mark.parametrize("seed", SEEDS)
def test_object_held_and_follower_in_its_funnel(paper, paper_traces, seed):
    mission, _ = paper
    tr = paper_traces[seed]
    assert not _kind(tr, "contact_lost")
    last = [rec for _, rec in iter_records(tr.path) if "agents" in rec][-1]
    assert last["violations"] == 0
    f_d = mission.controllers.f_d
    c = tr.columns
    for i in range(len(c)):
        assert 0.0 < c.value("F")[i] - f_d < c.value("rho_f")[i], c.t[i]
        assert abs(c.value("phi_f")[i]) < math.pi / 2, c.t[i]
        assert abs(c.value("T_f")[i]) < c.value("rho_tau")[i], c.t[i]
        assert c.value("L")[i] < mission.object.length


@pytest.mark.parametrize("seed", SEEDS)
def test_sync_estimate_and_claims(paper_traces, seed):
    tr = paper_traces[seed]
    syncs = _kind(tr, "sync_detected")
    assert len(syncs) == len(_kind(tr, "spin_end")) >= 10
    for e in syncs:
        assert abs(e.estimate - e.true_end) < 0.1
    # Elections: between one spin end and the next, exactly one claim, felt by the other agent
    # after it was made and before that agent's own claim time.
    ends = [e.t for e in _kind(tr, "spin_end")] + [math.inf]
    for start, stop in zip(ends, ends[1:]):
        window = [e for e in tr.events if start <= e.t < stop]
        claims = [e for e in window if e.kind == "claim"]
        yields = [e for e in window if e.kind == "yield"]
        if stop == math.inf and not claims:
            continue                                   # the run ended inside this election
        assert len(claims) == 1 and len(yields) == 1
        (c,), (y,) = claims, yields
        assert y.agent != c.agent and c.t < y.t
        loser = next(e for e in window if e.agent == y.agent and e.kind in ("spin_end", "sync_detected"))
        assert y.t < loser.claim_at
        assert c.claim_at < loser.claim_at


def _second_mission() -> Mission:
    """Other layout and goals than the paper: 3 A-regions visited in order, G between two regions,
    G leads first, another object stiffness."""
    regions = (Region("R1", (0.8, 0.8), 0.15), Region("R2", (3.0, 1.0), 0.15), Region("R3", (3.1, 3.0), 0.15),
               Region("R4", (1.0, 3.2), 0.15), Region("R5", (2.0, 2.0), 0.15))
    a = Agent("A", (2.3, 1.6, 1.2), False, (("R2", ("a2",)), ("R3", ("a3",)), ("R5", ("a5",))),
              "GF(a5 & X(a3 & X a2))")
    th = 1.2
    g = Agent("G", (2.3 + 0.96 * math.cos(th), 1.6 + 0.96 * math.sin(th), th + math.pi), True,
              (("R1", ("g1",)), ("R4", ("g4",))), "G F g1 & G F g4 & G(g1 -> X !g1)")
    return Mission(name="second", workspace=Workspace(((0.0, 0.0), (4.0, 4.0))), regions=regions,
                   object=ObjectParams(stiffness=300.0), agents=(a, g), simulation=SimSettings(seed=3))


def test_second_mission_completes_with_both_goals_progressing(tmp_path):
    mission = _second_mission()
    plans = synthesize(mission)
    result = run(mission, plans, RunOptions(tmp_path / "t.jsonl", cycles=1, duration=400))
    tr = read_trace(tmp_path / "t.jsonl")
    assert result.reason == tr.end.reason == "cycles_done"
    assert {e.agent for e in _kind(tr, "arrive")} == {"A", "G"}
    for agent, plan in plans.items():
        word = _word(tr, agent)
        assert word == _plan_word(plan, len(word))
        assert len(word) >= len(plan.prefix) + len(plan.suffix)
    c = tr.columns
    assert all(0.0 < c.value("F") - mission.controllers.f_d) and all(c.value("F") - mission.controllers.f_d < c.value("rho_f"))
    assert all(abs(e.estimate - e.true_end) < 0.1 for e in _kind(tr, "sync_detected"))


def test_same_seed_gives_a_byte_identical_trace(paper, tmp_path):
    mission, plans = paper
    paths = [execute(mission, plans, RunOptions(tmp_path / f"{k}.jsonl", seed=s, duration=20)).trace
             for k, s in enumerate((7, 7, 8))]
    a, b, c = (p.read_bytes() for p in paths)
    assert a == b
    assert a != c


def test_header_holds_mission_plans_and_run_settings(paper, tmp_path):
    mission, plans = paper
    run = execute(mission, plans, RunOptions(tmp_path / "t.jsonl", seed=4, duration=1))
    tr = read_trace(run.trace)
    assert (run.samples, run.events) == (len(tr.columns), len(tr.events)) == (tr.end.samples, tr.end.events)
    h = next(iter_records(tr.path))[1]
    assert h["format"] == "ltlcraft-trace" and h["backend"] == "cosim" and h["seed"] == 4
    assert h["mission"] == json.loads(json.dumps(mission_to_json(mission)))
    assert set(h["plans"]) == {"A", "G"} and h["dt"] == mission.simulation.dt
    assert tr.header.mission == mission and tr.header.plans == plans
    assert tr.end.reason == "duration"
    assert len(tr.columns) == round(1 / mission.simulation.dt) // round(1 / (mission.simulation.sample_rate * mission.simulation.dt)) + 1
    modes = {MODES[m] for m in np.unique(tr.columns.mode)}
    assert modes == {"lead", "follow"}


def test_lost_contact_ends_the_run_with_its_reason(paper, tmp_path, monkeypatch):
    mission, plans = paper
    a, g = mission.agents
    apart = dataclasses.replace(mission, agents=(a, dataclasses.replace(g, start=(0.5, 3.06, 0.5))))
    with pytest.raises(SpecError, match="agents.G.start: the start poses do not hold the object"):
        run(apart, plans, RunOptions(tmp_path / "apart.jsonl", duration=5))   # refused, as compile refuses it
    assert not (tmp_path / "apart.jsonl").exists()
    slow = dataclasses.replace(mission, controllers=dataclasses.replace(mission.controllers, uf_max=0.05))
    with monkeypatch.context() as m:   # without the leader's force guard, a follower that cannot keep up drops it
        m.setattr(leader, "GUARD_STOP", -1e3)
        result = run(slow, plans, RunOptions(tmp_path / "t.jsonl", duration=30))
    tr = read_trace(tmp_path / "t.jsonl")
    assert result.reason == tr.end.reason == "contact_lost"
    assert _kind(tr, "contact_lost")[0].reason == "contact_lost"
    # with it, the leader slows down to what the follower can do: the object is held
    result = run(slow, plans, RunOptions(tmp_path / "g.jsonl", duration=30))
    assert result.reason == "duration" and read_trace(tmp_path / "g.jsonl").columns.value("F").min() > 0


def test_faults_corrupt_only_the_faulted_robot(paper, tmp_path):
    mission, plans = paper
    nominal = read_trace(execute(mission, plans, RunOptions(tmp_path / "n.jsonl", seed=1, duration=6)).trace)
    faulty = read_trace(execute(mission, plans, RunOptions(
        tmp_path / "f.jsonl", seed=1, duration=6,
        faults=(Bias(agent="G", force=0.3), Saturation(agent="A", scale=0.1, u_limit=0.6, r_limit=1.5)))).trace)
    assert [f["kind"] for f in faulty.header.faults] == ["bias", "saturation"]
    assert "faults" not in next(iter_records(nominal.path))[1]

    def offset(tr):
        return float(np.mean(tr.columns.of("F", "G") - tr.columns.of("F", "A")))

    assert offset(nominal) == pytest.approx(0.0, abs=0.03)
    assert offset(faulty) == pytest.approx(0.3, abs=0.03)

    def turn(tr):                                   # A's largest heading change between samples
        th = np.unwrap(tr.columns.of("theta", "A"))
        return float(np.abs(np.diff(th)).max())

    assert turn(faulty) <= 0.1 * 1.5 / mission.simulation.sample_rate + 1e-6 < turn(nominal)
