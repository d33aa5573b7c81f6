"""The verifier's parts on small inputs: header mission, spec matching, the LTL verdict's pieces,
and the vectorised contact/protocol checks on hand-made columns."""
from __future__ import annotations

import dataclasses
import itertools
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ltlcraft.errors import SpecError
from ltlcraft.logic.lasso import holds
from ltlcraft.logic.parse import parse
from ltlcraft.logic.translate import translate
from ltlcraft.logic.words import LassoWord, infer_lasso, letters
from ltlcraft.mission.codec import mission_from_json, mission_to_json
from ltlcraft.mission.model import Agent, Region
from ltlcraft.mission.spec import load_mission
from ltlcraft.monitor import Monitor
from ltlcraft.trace import AGENT_FIELDS, MODES, RUN_FIELDS, Columns, ContactLost, Lead, Provide, SpinEnd, SyncDetected
from ltlcraft.verify import (
    contact_checks, fairness_bound, ltl_verdict, protocol_checks, require_same_mission, validity_check,
)
from oracles import bad_prefix
from strategies import formulas

PAPER = load_mission(Path(__file__).parents[1] / "specs" / "paper.yaml")


def header_of(mission) -> dict:
    return {"mission": json.loads(json.dumps(mission_to_json(mission)))}


def mission_from_header(header: dict):
    return mission_from_json(header["mission"], "header mission")


# -- the mission in the header ----------------------------------------------------------------------

def test_header_mission_round_trips() -> None:
    assert mission_from_header(header_of(PAPER)) == PAPER


@pytest.mark.parametrize(("edit", "fragment"), [
    (lambda m: m.pop("regions"), "header mission: missing field 'regions'"),
    (lambda m: m.update(colour="red"), "header mission: unknown field 'colour'"),
    (lambda m: m["regions"][1].update(center=[3.48]), "header mission.regions[1].center: expected a list of 2"),
    (lambda m: m["agents"][0].update(leader="yes"), 'header mission.agents[0].leader: expected bool, got "yes"'),
    (lambda m: m["object"].update(max_force=None), "header mission.object.max_force: expected float, got null"),
    (lambda m: m["protocol"].update(t_syn=json.loads("1e400")), "header mission.protocol.t_syn: expected a finite number"),
])
def test_header_mission_errors_name_the_field(edit, fragment: str) -> None:
    h = header_of(PAPER)
    edit(h["mission"])
    with pytest.raises(SpecError) as err:
        mission_from_header(h)
    assert fragment in str(err.value)


def with_region(mission, name: str, center: tuple[float, float]):
    regions = tuple(Region(r.name, center if r.name == name else r.center, r.radius) for r in mission.regions)
    return dataclasses.replace(mission, regions=regions)


def test_spec_mismatch_names_the_field_and_both_values() -> None:
    spec = with_region(PAPER, "P2", (3.5, 1.78))
    with pytest.raises(SpecError) as err:
        require_same_mission(PAPER, spec, "t.jsonl")
    assert "regions.P2.center differs: trace [3.48, 1.78], spec [3.5, 1.78]" in str(err.value)
    assert "t.jsonl" in str(err.value)


def test_spec_mismatch_reports_missing_and_extra_entries() -> None:
    spec = dataclasses.replace(PAPER, regions=(*PAPER.regions, Region("P6", (1.0, 1.0), 0.2)))
    with pytest.raises(SpecError, match="regions.P6 is in the spec but not in the trace"):
        require_same_mission(PAPER, spec, "t")
    goal = dataclasses.replace(PAPER.agents[1], goal="GF pG2")
    with pytest.raises(SpecError, match=r'agents.G.goal differs: trace "GF pG2 & GF pG3", spec "GF pG2"'):
        require_same_mission(PAPER, dataclasses.replace(PAPER, agents=(PAPER.agents[0], goal)), "t")


def test_run_settings_and_source_are_not_compared() -> None:
    sim = dataclasses.replace(PAPER.simulation, cycles=7, duration=12.0, seed=5)
    settings = dataclasses.replace(PAPER, simulation=sim, source="elsewhere.yaml")
    require_same_mission(PAPER, settings, "t")  # accepted: raises nothing
    with pytest.raises(SpecError) as err:  # one real difference on top: only it is reported
        require_same_mission(PAPER, with_region(settings, "P2", (3.5, 1.78)), "t")
    detail = str(err.value).split(": ", 1)[1]
    assert detail == "regions.P2.center differs: trace [3.48, 1.78], spec [3.5, 1.78]"


# -- LTL pieces ---------------------------------------------------------------------------------------

def aut(text: str, atoms=("a", "b", "c")):
    return translate(parse(text), exclusive=True, atoms=atoms)


@pytest.mark.parametrize(("goal", "word", "expected"), [
    ("G !c", "a b c a", 3),
    ("G !c", "a b a", None),
    ("G(a -> X b)", "a b a c", 4),
    ("GF a & GF b", "c c c c", None),
    ("a & X c", "a b", 2),
    ("b U c", "b b a", 3),
    ("F a & G !a", "", 0),
])
def test_bad_prefix_is_the_shortest_prefix_with_no_good_continuation(goal: str, word: str, expected) -> None:
    assert bad_prefix(aut(goal), word.split()) == expected


@settings(max_examples=150, deadline=None)
@given(formulas(max_size=12), st.lists(st.sampled_from("abc"), max_size=6),
       st.lists(st.sampled_from("abc"), max_size=3), st.lists(st.sampled_from("abc"), min_size=1, max_size=3))
def test_bad_prefix_agrees_with_the_lasso_oracle(f, word, more, loop) -> None:
    """Past a bad prefix no lasso satisfies the goal; before it, the oracle may not refute it."""
    k = bad_prefix(translate(f, exclusive=True, atoms=("a", "b", "c")), word)
    letters = [frozenset({s}) for s in (*word, *more)]
    cycle = [frozenset({s}) for s in loop]
    if k is not None:
        assert not holds(f, letters[:k] + letters[len(word):], cycle)
        assert not holds(f, letters, cycle)


def test_bad_prefix_is_tight_for_a_satisfiable_continuation() -> None:
    """Before the bad position some continuation satisfies the goal, found by brute force."""
    f = parse("G(a -> X b) & GF c")
    word = "c a b a a".split()
    k = bad_prefix(aut("G(a -> X b) & GF c"), word)
    assert k == 5
    letters = [frozenset({s}) for s in word]
    continuations = ([frozenset({s}) for s in seq] for n in range(1, 4) for seq in itertools.product("abc", repeat=n))
    assert any(holds(f, letters[:k - 1], list(loop)) for loop in continuations)


def test_departure_and_copies() -> None:
    lasso = LassoWord(("x",), ("a", "b"))
    assert lasso.departure("x a b a".split()) is None
    assert lasso.departure("x a a".split()) == 2
    assert lasso.copies("x a b a b a".split()) == 2
    assert lasso.copies("x".split()) == 0


@pytest.mark.parametrize(("word", "k", "expected"), [
    ("a b a b", 2, LassoWord((), ("a", "b"))),
    ("c a b a b a", 2, LassoWord(("c",), ("a", "b"))),
    ("a a b a b", 2, LassoWord(("a",), ("a", "b"))),
    ("a b c", 2, None),
    ("a b c a b c", 3, None),
    ("", 1, None),
])
def test_infer_lasso_examples(word: str, k: int, expected) -> None:
    assert infer_lasso(word.split(), k) == expected


@given(st.lists(st.sampled_from("ab"), max_size=9), st.integers(1, 3))
def test_infer_lasso_is_the_shortest_explanation(word, k) -> None:
    """Brute force: every (u, v) with v inside the word that it is a prefix of, K copies of v seen."""
    w = tuple(word)
    explaining = [LassoWord(w[:p], w[p:p + q]) for p in range(len(w)) for q in range(1, len(w) - p + 1)]
    explaining = [lasso for lasso in explaining if lasso.departure(w) is None and lasso.copies(w) >= k]
    found = infer_lasso(word, k)
    if found is None:
        assert explaining == []
    else:
        assert found in explaining
        assert len(found.prefix) + len(found.loop) == min(len(u) + len(v) for u, v in explaining)


AGENT = Agent("A", (0.0, 0.0, 0.0), True, (("P1", ("a",)), ("P2", ("b",)), ("P3", ("c",))), "GF a & GF b & G !c")


def test_verdicts_violated_certified_inconclusive() -> None:
    times = [float(i) for i in range(9)]
    v = ltl_verdict(AGENT, "a b a b c".split(), times, LassoWord((), ("a", "b")), "plan", "", 2)
    assert v.verdict == "violated" and "first 5 services" in v.reason and "'c' at t = 4.000 s" in v.reason
    v = ltl_verdict(AGENT, "a b a b a".split(), times, LassoWord((), ("a", "b")), "plan", "", 2)
    assert (v.verdict, v.cycles) == ("certified", 2)
    v = ltl_verdict(AGENT, "a b a".split(), times, LassoWord((), ("a", "b")), "plan", "", 2)
    assert v.verdict == "inconclusive" and "1 full copy of the loop observed, 2 required" in v.reason
    v = ltl_verdict(AGENT, "a a b".split(), times, LassoWord((), ("a", "b")), "plan", "", 2)
    assert v.verdict == "inconclusive" and "leaves the plan lasso at service 2: 'a'" in v.reason
    v = ltl_verdict(AGENT, "a a a a".split(), times, LassoWord((), ("a",)), "inferred", "", 2)
    assert v.verdict == "inconclusive" and "inferred lasso does not satisfy the goal" in v.reason
    v = ltl_verdict(AGENT, ["a"], times, None, "plan", "no plan here", 2)
    assert (v.verdict, v.reason) == ("inconclusive", "no plan here")


@settings(max_examples=200, deadline=None)
@given(formulas(max_size=10), st.lists(st.sampled_from("abcd"), max_size=3),
       st.lists(st.sampled_from("abcd"), max_size=2), st.lists(st.sampled_from("abcd"), min_size=1, max_size=3),
       st.integers(0, 8), st.booleans())
def test_verdict_is_violated_exactly_when_the_monitor_finds_a_bad_prefix(f, word, prefix, loop, n, follow) -> None:
    """The verdict skips the monitor when the word follows a lasso that satisfies the goal: it must
    still say `violated` exactly when the monitor would (d is no service of the agent's)."""
    agent = Agent("A", (0.0, 0.0, 0.0), True, (("P1", ("a", "b")), ("P2", ("c",))), f)
    lasso = LassoWord(tuple(prefix), tuple(loop))
    if follow:   # the word is a prefix of the lasso (the case where the monitor may be skipped)
        word = [lasso.letter(i) for i in range(n)]
    monitor = Monitor(f, agent.service_names)
    monitor.run(word)
    v = ltl_verdict(agent, word, [float(i) for i in range(len(word))], lasso, "plan", "", 1)
    assert (v.verdict == "violated") == (monitor.violated_at is not None)
    if v.verdict == "certified":
        assert holds(f, *letters(lasso))


# -- contact and protocol on hand-made columns --------------------------------------------------------

def columns(n: int = 6, leader=None, modes=None, **run) -> Columns:
    """n samples 0.1 s apart of a healthy pair (A leads, G follows); override any run column."""
    values = {"L": 0.97, "F": 7.0, "T_f": 0.0, "phi_f": 0.0, "phi_l": 0.0, "F_d": 5.0, "rho_f": 3.0,
              "rho_tau": 0.2, "c_ml": 0.0}
    values.update(run)
    mode = np.array(modes if modes is not None else [["lead", "follow"]] * n)
    return Columns(
        agents=("A", "G"), t=np.arange(n) * 0.1,
        leader=np.array(leader if leader is not None else [0] * n),
        mode=np.vectorize(MODES.index)(mode),
        run=np.stack([np.broadcast_to(np.asarray(values[f], float), (n,)) for f in RUN_FIELDS], axis=1),
        agent=pair_at_rest(n))


def pair_at_rest(n: int) -> np.ndarray:
    """Per-agent columns of the pair standing still at the paper's start poses (0.97 m apart)."""
    agent = np.zeros((n, 2, len(AGENT_FIELDS)))
    for col, a in enumerate(PAPER.agents):
        for field, value in zip(("x", "y", "theta"), a.start, strict=True):
            agent[:, col, AGENT_FIELDS.index(field)] = value
    return agent


def failing(checks) -> dict:
    return {c.name: c for c in checks if not c.ok}


def test_healthy_columns_pass_every_check() -> None:
    c = columns()
    assert failing(contact_checks(PAPER, c, [])) == {}
    assert failing(protocol_checks(PAPER, c, [])) == {}


def test_contact_violations_are_counted_and_located() -> None:
    force = [7.0, 0.0, 7.0, -1.0, 7.0, 30.0]
    bad = failing(contact_checks(PAPER, columns(F=force), []))
    c = bad["contact.force"]
    assert (c.count, c.first, c.last) == (3, pytest.approx(0.1), pytest.approx(0.5))
    assert "F = 0 N at t = 0.100 s, outside (0, 29.97)" in c.detail
    phi = failing(contact_checks(PAPER, columns(phi_f=[0, 0, 1.6, 0, -1.58, 0]), []))["contact.phi_f"]
    assert (phi.count, phi.first, phi.last) == (2, pytest.approx(0.2), pytest.approx(0.4))


def test_funnel_applies_only_where_some_agent_follows() -> None:
    modes = [["lead", "follow"], ["align", "follow"], ["spin", "follow"], ["wait", "wait"], ["wait", "wait"],
             ["lead", "wait"]]
    err = [2.0, 2.0, 3.5, 4.0, -1.0, 5.0]  # F - F_d against rho_f = 3
    bad = failing(contact_checks(PAPER, columns(F=[5.0 + e for e in err], modes=modes), []))
    assert set(bad) == {"contact.funnel_force"}
    assert (bad["contact.funnel_force"].count, bad["contact.funnel_force"].first) == (1, pytest.approx(0.2))
    torque = failing(contact_checks(PAPER, columns(T_f=[0, 0.3, 0, 0, 0.3, 0], modes=modes), []))
    assert torque["contact.funnel_torque"].count == 1


def test_contact_lost_event_fails_the_run() -> None:
    lost = [ContactLost(0.3, "A", reason="stretched")]
    c = failing(contact_checks(PAPER, columns(), lost))["contact.kept"]
    assert c.first == 0.3 and "stretched" in c.detail


def test_two_leaders_and_unsynced_changes_are_protocol_violations() -> None:
    modes = [["lead", "follow"]] * 3 + [["lead", "lead"]] + [["lead", "follow"]] * 2
    bad = failing(protocol_checks(PAPER, columns(modes=modes), []))
    assert set(bad) == {"protocol.one_leader", "protocol.modes"}
    assert "A in lead, G in lead" in bad["protocol.one_leader"].detail
    assert "G goes from follow to lead at t = 0.300 s without its lead event" in bad["protocol.modes"].detail
    # One sample names G the leader while A still leads: two changes, neither after a sync.
    bad = failing(protocol_checks(PAPER, columns(leader=[0, 0, 1, 0, 0, 0]), []))
    assert set(bad) == {"protocol.one_leader", "protocol.sync_before_change"}
    assert bad["protocol.sync_before_change"].count == 2
    assert "passes A -> G at t = 0.200 s with no sync since the start" in bad["protocol.sync_before_change"].detail


def test_a_change_after_a_sync_is_fine_but_each_sync_serves_once() -> None:
    modes = [["lead", "follow"], ["spin", "follow"], ["wait", "wait"], ["follow", "lead"], ["follow", "lead"],
             ["lead", "follow"]]
    # (each marks its agent's way into wait or lead)
    sync = [SpinEnd(0.15, "A"), SyncDetected(0.15, "G"), Lead(0.3, "G"), Lead(0.5, "A")]
    checks = failing(protocol_checks(PAPER, columns(leader=[0, 0, 0, 1, 1, 0], modes=modes), sync))
    assert set(checks) == {"protocol.sync_before_change"}
    assert checks["protocol.sync_before_change"].count == 1
    assert checks["protocol.sync_before_change"].first == pytest.approx(0.5)


def test_first_leader_must_be_the_missions() -> None:
    modes = [["follow", "lead"]] * 6
    bad = failing(protocol_checks(PAPER, columns(leader=[1] * 6, modes=modes), []))
    assert set(bad) == {"protocol.first_leader", "protocol.modes"}   # (and a run starts with A leading)
    assert "the first sample has A in follow, G in lead" in bad["protocol.modes"].detail


def test_fairness_bound_counts_consecutive_legs() -> None:
    assert fairness_bound(PAPER) == 6  # floor(2 * hypot(4.6, 4) / 2.4) + 1
    leads = [Lead(float(i), a) for i, a in enumerate("AAGAAAAAAAG")]
    c = failing(protocol_checks(PAPER, columns(), leads))["protocol.fairness"]
    assert (c.count, c.first) == (1, 9.0)
    assert failing(protocol_checks(PAPER, columns(), leads[:9])) == {}


def test_validity_allows_the_robots_speed_not_a_controller_gain() -> None:
    """Between two samples a robot can have driven at most its wheels' max_speed: the allowance for a
    provide between samples uses that, whatever `controllers.u_max` says (with u_max 20 the old
    allowance let a provide 0.1 m outside its region pass at 100 Hz; found by the fuzz review)."""
    c = columns()
    c.agent[:, 0, AGENT_FIELDS.index("x")], c.agent[:, 0, AGENT_FIELDS.index("y")] = 1.30 + 0.15 + 0.05, 3.47
    fast_gain = dataclasses.replace(PAPER, controllers=dataclasses.replace(PAPER.controllers, u_max=20.0))
    event = [Provide(0.05, "A", "P1", "pA1")]   # 0.05 s from both samples, 5 cm outside P1
    check = validity_check(fast_gain, fast_gain.agents[0], c, event)
    speed = fast_gain.agents[0].robot.max_speed
    assert not check.ok and f"0.15 + {0.05 * speed:.4f} m it can drive by then" in check.detail, check.detail
    c.agent[:, 0, AGENT_FIELDS.index("x")] = 1.30 + 0.15 + 0.05 * speed * 0.9   # within what it can drive
    assert validity_check(fast_gain, fast_gain.agents[0], c, event).ok


def test_validity_counts_each_invalid_provide_once() -> None:
    c = columns(leader=[0, 0, 0, 1, 1, 1], modes=[["lead", "follow"]] * 3 + [["follow", "lead"]] * 3)
    c.agent[:, 0, AGENT_FIELDS.index("x")], c.agent[:, 0, AGENT_FIELDS.index("y")] = 1.30, 3.47  # A in P1
    events = [Provide(0.1, "A", "P1", "pA1"),   # valid
              Provide(0.2, "A", "P9", "pA1"),   # no such region
              Provide(0.2, "A", "P1", "pA4"),   # not offered at P1
              Provide(0.25, "A", "P4", "pA4"),  # A is 1.3 m away from P4
              Provide(0.4, "A", "P1", "pA1")]   # G leads by then
    check = validity_check(PAPER, PAPER.agents[0], c, events)
    assert (check.ok, check.count, check.first, check.last) == (False, 4, 0.2, 0.4)
    assert check.detail == "provide 'pA1' at P9 (t = 0.200 s): the mission has no region 'P9'"
    problems = [validity_check(PAPER, PAPER.agents[0], c, [e]).detail for e in events[2:]]
    assert "not offered there (A is offered pA1 at P1)" in problems[0]
    assert "A is not in P4" in problems[1] and f"outside the radius 0.15 + {0.05 * PAPER.agents[0].robot.max_speed:.4f} m it can drive by then" in problems[1]
    assert problems[2].endswith("A is not the leader")
    assert validity_check(PAPER, PAPER.agents[0], c, events[:1]).ok
