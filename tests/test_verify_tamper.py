"""`ltlcraft verify` end to end: a real `ltlcraft run` trace passes (once the simulator respects the
robot limits; until then the physically valid synthetic trace stands in), and every kind of
tampering with it fails the verifier for the right reason (exit code and message); JSON and JUnit."""
from __future__ import annotations

import dataclasses
import gzip
import io
import json
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ltlcraft.cli import main
from ltlcraft.logic.words import LassoWord
from ltlcraft.mission.codec import mission_to_json
from ltlcraft.mission.plan import plan_to_json
from ltlcraft.mission.product import synthesize
from ltlcraft.mission.spec import load_mission
from ltlcraft.trace import TraceWriter
from ltlcraft.verify import verify_trace

SPEC = Path(__file__).parents[1] / "specs" / "paper.yaml"
Records = list[dict]


def records(path: Path) -> Records:
    return [json.loads(line) for line in path.read_text().splitlines()]


def tamper(src: Path, dst: Path, edit: Callable[[Records], None], fix_end: bool = True) -> Path:
    """Apply `edit` to the records of `src` and write `dst`; `fix_end` recounts the end record."""
    recs = records(src)
    edit(recs)
    if fix_end:
        body = recs[1:-1]
        recs[-1].update(samples=sum("agents" in r for r in body), events=sum("event" in r for r in body))
    dst.write_text("".join(json.dumps(r) + "\n" for r in recs))
    return dst


def provides(recs: Records, agent: str) -> list[int]:
    """Indices of the agent's provide events."""
    return [i for i, r in enumerate(recs) if r.get("event") == "provide" and r["agent"] == agent]


def verify(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str]:
    """Run `ltlcraft verify ARGS`; the exit code and stdout + stderr."""
    code = main(["verify", *args])
    out = capsys.readouterr()
    return code, out.out + out.err


def agent_line(output: str, agent: str) -> str:
    """The row of the agents table for `agent`."""
    return next(line for line in output.splitlines() if line.split()[:1] == [agent])


def check_line(output: str, name: str, scope: str) -> str:
    """The row of the checks table for (check, scope)."""
    return next(line for line in output.splitlines() if line.split()[:2] == [name, scope])


# -- the untampered trace -------------------------------------------------------------------------------

def test_real_run_is_certified_with_one_cycle(trace: Path, capsys) -> None:
    code, out = verify(capsys, str(trace), "--min-cycles", "1", "--strict")
    assert code == 0, out
    assert agent_line(out, "A").split()[1] == agent_line(out, "G").split()[1] == "certified"
    assert "(pA1 pA4 pA5)^ω" in agent_line(out, "A") and "(pG2 pG3)^ω" in agent_line(out, "G")
    assert re.search(r" 0 of \d+ checks failed \(strict\): PASS", out)


def test_too_few_cycles_is_inconclusive_and_fails_only_strict(physical_trace_path: Path, capsys) -> None:
    code, out = verify(capsys, str(physical_trace_path), "--min-cycles", "3")
    for agent in ("A", "G"):
        assert agent_line(out, agent).split()[1] == "inconclusive"
        assert "2 full copies of the loop observed, 3 required (--min-cycles)" in agent_line(out, agent)
    assert code == 0
    assert verify(capsys, str(physical_trace_path), "--min-cycles", "3", "--strict")[0] == 1


def test_infer_finds_the_plans_loops(trace: Path) -> None:
    r = verify_trace(trace, min_cycles=1, infer=True)
    assert [(a.verdict, a.lasso, a.lasso_source) for a in r.agents] == [
        ("certified", LassoWord((), ("pA1", "pA4", "pA5")), "inferred"),
        ("certified", LassoWord((), ("pG2", "pG3")), "inferred")]


def test_spec_that_matches_is_accepted_and_result_is_deterministic(trace: Path, tmp_path: Path) -> None:
    a = verify_trace(trace, load_mission(SPEC), min_cycles=1)
    assert a.certified and a.to_json() == verify_trace(trace, min_cycles=1).to_json()
    packed = tmp_path / "trace.jsonl.gz"
    packed.write_bytes(gzip.compress(trace.read_bytes()))
    b = verify_trace(packed, min_cycles=1)
    assert dataclasses.replace(b, trace=a.trace) == a


def test_result_is_deterministic_and_the_same_from_gzip(physical_trace_path: Path, tmp_path: Path) -> None:
    a = verify_trace(physical_trace_path)
    assert a.certified and a.to_json() == verify_trace(physical_trace_path).to_json()
    packed = tmp_path / "trace.jsonl.gz"
    packed.write_bytes(gzip.compress(physical_trace_path.read_bytes()))
    assert dataclasses.replace(verify_trace(packed), trace=a.trace) == a


# -- tampering: bad input (exit 2) ----------------------------------------------------------------------

def test_deleted_provide_without_fixing_the_end_record(trace: Path, tmp_path: Path, capsys) -> None:
    bad = tamper(trace, tmp_path / "t.jsonl", lambda rs: rs.pop(provides(rs, "A")[1]), fix_end=False)
    code, out = verify(capsys, str(bad))
    assert code == 2 and "end record counts" in out and "events, file holds" in out


def test_file_cut_mid_line(trace: Path, tmp_path: Path, capsys) -> None:
    text = trace.read_text()
    bad = tmp_path / "t.jsonl"
    bad.write_text(text[: len(text) // 2])
    code, out = verify(capsys, str(bad))
    assert code == 2 and "truncated line (no newline at end of file)" in out
    assert out.startswith("ltlcraft verify: ") and "Traceback" not in out


def test_final_line_dropped(trace: Path, tmp_path: Path, capsys) -> None:
    bad = tamper(trace, tmp_path / "t.jsonl", lambda rs: rs.pop(), fix_end=False)
    code, out = verify(capsys, str(bad))
    assert code == 2 and "truncated trace: no end record" in out


def test_wrong_format_version(trace: Path, tmp_path: Path, capsys) -> None:
    bad = tamper(trace, tmp_path / "t.jsonl", lambda rs: rs[0].update(version=2))
    code, out = verify(capsys, str(bad))
    assert code == 2 and "unsupported trace version 2" in out


def move_p2(rs: Records) -> None:
    next(r for r in rs[0]["mission"]["regions"] if r["name"] == "P2")["center"] = [3.5, 1.78]


def test_changed_header_mission_against_the_spec(trace: Path, tmp_path: Path, capsys) -> None:
    bad = tamper(trace, tmp_path / "t.jsonl", move_p2)
    code, out = verify(capsys, str(bad), "--spec", str(SPEC))
    assert code == 2 and "regions.P2.center differs: trace [3.5, 1.78], spec [3.48, 1.78]" in out


# -- tampering: violations (exit 1) ---------------------------------------------------------------------

def test_changed_header_mission_without_spec_breaks_validity(trace: Path, tmp_path: Path, capsys) -> None:
    bad = tamper(trace, tmp_path / "t.jsonl", move_p2)
    code, out = verify(capsys, str(bad), "--min-cycles", "1")
    assert code == 1
    assert "FAIL" in check_line(out, "validity", "G") and "G is not in P2" in check_line(out, "validity", "G")


def test_deleted_provide_with_fixed_counts_is_caught_by_the_word(trace: Path, tmp_path: Path, capsys) -> None:
    bad = tamper(trace, tmp_path / "t.jsonl", lambda rs: rs.pop(provides(rs, "A")[1]))
    code, out = verify(capsys, str(bad), "--min-cycles", "1", "--strict")
    assert code == 1 and "leaves the plan lasso at service 2: 'pA5'" in out and "the lasso has 'pA4'" in out
    inferred = verify_trace(bad, min_cycles=1, infer=True).agents[0]
    assert inferred.verdict == "inconclusive" and "inferred lasso does not satisfy the goal" in inferred.reason


def test_provide_moved_to_a_region_not_offering_it(trace: Path, tmp_path: Path, capsys) -> None:
    bad = tamper(trace, tmp_path / "t.jsonl", lambda rs: rs[provides(rs, "A")[1]].update(region="P5"))
    code, out = verify(capsys, str(bad), "--min-cycles", "1")
    assert code == 1
    row = check_line(out, "validity", "A")
    assert row.split()[2:4] == ["FAIL", "1"]
    assert "provide 'pA4' at P5" in row and "not offered there (A is offered pA5 at P5)" in row


def test_position_shifted_out_of_the_region(trace: Path, tmp_path: Path, capsys) -> None:
    def shift(rs: Records) -> None:
        t = rs[provides(rs, "A")[0]]["t"]
        for r in rs:
            if "agents" in r and abs(r["t"] - t) < 0.5:
                r["agents"]["A"]["x"] += 0.3

    code, out = verify(capsys, str(tamper(trace, tmp_path / "t.jsonl", shift)), "--min-cycles", "1")
    assert code == 1
    row = check_line(out, "validity", "A")
    assert "FAIL" in row and "provide 'pA1' at P1" in row and "A is not in P1" in row and "outside the radius 0.15" in row


def test_force_not_positive_on_one_sample(trace: Path, tmp_path: Path) -> None:
    samples_at: list[float] = []

    def crush(rs: Records) -> None:
        k = [i for i, r in enumerate(rs) if "agents" in r][500]
        rs[k]["F"] = 0.0
        samples_at.append(rs[k]["t"])

    r = verify_trace(tamper(trace, tmp_path / "t.jsonl", crush), min_cycles=1)
    force = next(c for c in r.checks if c.name == "contact.force")
    assert (force.ok, force.count, force.first, force.last) == (False, 1, samples_at[0], samples_at[0])
    assert f"F = 0 N at t = {samples_at[0]:.3f} s, outside (0, 29.97)" in force.detail
    assert r.exit_code() == 1


def test_leader_changed_without_a_sync(trace: Path, tmp_path: Path, capsys) -> None:
    at: list[float] = []

    def usurp(rs: Records) -> None:   # a sample on A's first leg, after the start
        k = next(i for i, r in enumerate(rs) if "agents" in r and r["t"] >= 0.5 and r["agents"]["A"]["mode"] == "lead")
        rs[k]["leader"] = "G"
        at.append(rs[k]["t"])

    code, out = verify(capsys, str(tamper(trace, tmp_path / "t.jsonl", usurp)), "--min-cycles", "1")
    assert code == 1
    assert "names leader G but A in lead" in check_line(out, "protocol.one_leader", "run")
    sync = check_line(out, "protocol.sync_before_change", "run")
    assert sync.split()[2:4] == ["FAIL", "2"] and f"passes A -> G at t = {at[0]:.3f} s with no sync since the start" in sync


# -- output formats -------------------------------------------------------------------------------------

def test_json_output_is_the_full_result(physical_trace_path: Path, capsys) -> None:
    code = main(["verify", str(physical_trace_path), "--json"])
    doc = json.loads(capsys.readouterr().out)   # (stderr holds the warning that no --spec was given)
    assert code == 0 and doc["certified"] and not doc["violated"]
    assert [a["lasso"] for a in doc["agents"]] == [{"prefix": [], "loop": ["a1"]}, {"prefix": [], "loop": ["g2"]}]
    assert {c["name"] for c in doc["checks"]} >= {"validity", "plan", "contact.force", "protocol.fairness",
                                                  "kinematics.speed", "time.gap"}
    assert doc["tolerances"]["speed"] == 1e-3
    speed = next(c for c in doc["checks"] if c["name"] == "kinematics.speed")
    assert (speed["limit"], speed["tolerance"], speed["unit"]) == (0.6, 1e-3, "m/s")


def test_the_verify_process_exits_quickly_with_all_its_output(physical_trace_path: Path, tmp_path: Path) -> None:
    """`python -m ltlcraft verify` skips the interpreter's teardown (`cli.entrypoint`): its buffered
    stdout (more than one buffer of it) and stderr, its JUnit file and its exit code are all there."""
    bad = tamper(physical_trace_path, tmp_path / "t.jsonl", lambda rs: rs[provides(rs, "A")[1]].update(region="R2"))
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}   # (buffered, as by default)
    for path, code in ((physical_trace_path, 0), (bad, 1)):
        junit = tmp_path / f"{code}.xml"
        done = subprocess.run([sys.executable, "-m", "ltlcraft", "verify", str(path), "--json", "--junit", str(junit)],
                              capture_output=True, text=True, env=env, cwd=Path(__file__).parents[1], check=False)
        assert done.returncode == code and len(done.stdout) > io.DEFAULT_BUFFER_SIZE, done.stderr
        assert json.loads(done.stdout)["violated"] is bool(code) and "warning: no --spec" in done.stderr
        assert ET.parse(junit).getroot().get("failures") == str(code)


def test_junit_has_a_case_per_agent_per_check_and_marks_failures(physical_trace_path: Path, tmp_path: Path,
                                                                capsys) -> None:
    bad = tamper(physical_trace_path, tmp_path / "t.jsonl", lambda rs: rs[provides(rs, "A")[1]].update(region="R2"))
    report = tmp_path / "out" / "junit.xml"
    code, _ = verify(capsys, str(bad), "--junit", str(report), "--strict", "--min-cycles", "3")
    assert code == 1 and [p.name for p in report.parent.iterdir()] == ["junit.xml"]
    suite = ET.parse(report).getroot().find("testsuite")
    cases = {(c.get("classname"), c.get("name")): c for c in suite.iter("testcase")}
    for agent in ("A", "G"):
        assert {(f"shuttle.{agent}", n) for n in ("ltl", "validity", "plan", "kinematics.speed")} <= set(cases)
    assert {("shuttle.run", "contact.force"), ("shuttle.run", "time.gap")} <= set(cases)
    failed = {k for k, c in cases.items() if c.find("failure") is not None}
    assert failed == {("shuttle.A", "validity"), ("shuttle.A", "ltl"), ("shuttle.G", "ltl")}
    assert suite.get("failures") == "3" and suite.get("tests") == str(len(cases))
    assert "2 full copies" in cases[("shuttle.G", "ltl")].find("failure").get("message")


def test_junit_skips_inconclusive_when_not_strict(physical_trace_path: Path, tmp_path: Path, capsys) -> None:
    report = tmp_path / "junit.xml"
    assert verify(capsys, str(physical_trace_path), "--junit", str(report), "--min-cycles", "3")[0] == 0
    suite = ET.parse(report).getroot().find("testsuite")
    assert (suite.get("failures"), suite.get("skipped")) == ("0", "2")


# -- random edits never certify a violated word -------------------------------------------------------

SAFE_GOAL = "GF pA1 & GF pA4 & G !pA5"
# pA5 is provided four times, so three edits leave it in the word: every edit stays violated.
WORD = [("P1", "pA1"), ("P4", "pA4")] * 3 + [("P5", "pA5"), ("P1", "pA1"), ("P5", "pA5"), ("P4", "pA4"),
                                            ("P5", "pA5"), ("P5", "pA5")]


@pytest.fixture(scope="module")
def violated_trace(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A synthetic trace in which A (goal: never pA5) leads every leg and provides WORD."""
    paper = load_mission(SPEC)
    a = dataclasses.replace(paper.agents[0], goal=SAFE_GOAL)
    mission = dataclasses.replace(paper, agents=(a, paper.agents[1]),   # (one sample a second)
                                  simulation=dataclasses.replace(paper.simulation, sample_rate=1.0))
    plans = synthesize(mission)
    header = {"mission": mission_to_json(mission), "plans": {n: plan_to_json(p) for n, p in plans.items()},
              "seed": 0, "dt": 0.001, "sample_rate": 1.0, "backend": "synthetic"}
    path = tmp_path_factory.mktemp("synthetic") / "violated.jsonl"
    with TraceWriter(path, header) as w:
        for k, (region, service) in enumerate(WORD):
            x, y = mission.region(region).center
            for t, mode in ((2.0 * k, "lead"), (2.0 * k + 1, "align")):
                w.sample({"t": t, "leader": "A",
                          "agents": {"A": {"x": x, "y": y, "theta": 0, "u": 0, "r": 0, "u_cmd": 0, "r_cmd": 0, "mode": mode, "F": 7,
                                           "T": 0, "lateral": 0},
                                     "G": {"x": x - 0.97, "y": y, "theta": 0, "u": 0, "r": 0, "u_cmd": 0, "r_cmd": 0, "mode": "follow",
                                           "F": 7, "T": 0, "lateral": 0}},
                          "L": 0.97, "F": 7.0, "T_f": 0.0, "phi_f": 0.0, "phi_l": 0.0, "F_d": 5.0, "rho_f": 3.0,
                          "rho_tau": 0.2, "c_ml": 0.0})
            w.event(2.0 * k + 1, "provide", "A", region=region, service=service)
        w.close("duration")
    return path


EDITS = st.lists(st.tuples(st.sampled_from(["delete", "duplicate", "swap"]), st.integers(0, 99), st.integers(0, 99)),
                 max_size=3)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(edits=EDITS)
def test_random_provide_edits_never_certify_a_violated_word(violated_trace: Path, tmp_path: Path, edits) -> None:
    def edit(rs: Records) -> None:
        for kind, i, j in edits:
            idx = provides(rs, "A")
            a, b = idx[i % len(idx)], idx[j % len(idx)]
            if kind == "delete":
                rs.pop(a)
            elif kind == "duplicate":
                rs.insert(a + 1, dict(rs[a]))
            else:
                for key in ("region", "service"):
                    rs[a][key], rs[b][key] = rs[b][key], rs[a][key]

    bad = tamper(violated_trace, tmp_path / "edited.jsonl", edit)
    for infer in (False, True):
        r = verify_trace(bad, min_cycles=1, infer=infer)
        assert r.agents[0].verdict == "violated" and "bad prefix" in r.agents[0].reason
        assert r.exit_code(strict=False) == 1


# -- malformed content beyond the structure (exit 2) and header plans ------------------------------------

@pytest.mark.parametrize(("edit", "fragment"), [
    (lambda rs: rs[provides(rs, "A")[0]].update(agent="Z"), "names agent 'Z', not one of the mission's ['A', 'G']"),
    (lambda rs: rs[provides(rs, "A")[0]].pop("service"), "(provide at t = 1.0) lacks a 'region' or 'service' string"),
    (lambda rs: rs[0]["plans"]["A"].pop("suffix"), "header plans.A: malformed plan JSON"),
    (lambda rs: rs[0]["plans"].update(Z=rs[0]["plans"]["A"]), "header plans.Z: no such agent in the mission"),
    (lambda rs: rs[0]["mission"]["agents"][0].update(goal="G (pA1"), "t.jsonl: header mission.agents[0].goal: 'G (pA1' is not LTL: missing closing parenthesis"),
    (lambda rs: rs[0]["mission"].pop("agents"), "header mission: missing field 'agents'"),
    (lambda rs: [r["agents"].pop("G") for r in rs if "agents" in r], "samples record agents ['A'], the mission has ['A', 'G']"),
])
def test_malformed_content_is_bad_input(violated_trace: Path, tmp_path: Path, capsys, edit, fragment: str) -> None:
    code, out = verify(capsys, str(tamper(violated_trace, tmp_path / "t.jsonl", edit)))
    assert code == 2 and fragment in out and "Traceback" not in out


def test_missing_or_invalid_plans_leave_the_verdict_inconclusive(violated_trace: Path, tmp_path: Path) -> None:
    def honest(rs: Records) -> None:  # A provides its plan's word, (pA1 pA4)^ω, twice
        for k, i in enumerate(provides(rs, "A")):
            rs[i].update(region=("P1", "P4")[k % 2], service=("pA1", "pA4")[k % 2])

    good = tamper(violated_trace, tmp_path / "good.jsonl", honest)
    assert verify_trace(good, min_cycles=2).agents[0].verdict == "certified"

    def no_plans(rs: Records) -> None:
        honest(rs)
        rs[0]["plans"] = {}

    a = verify_trace(tamper(violated_trace, tmp_path / "none.jsonl", no_plans), min_cycles=2).agents[0]
    assert (a.verdict, a.reason) == ("inconclusive", "no plan for this agent in the trace header (try --infer)")

    def bad_plan(rs: Records) -> None:
        honest(rs)
        rs[0]["plans"]["A"]["suffix"][0]["service"] = "pA5"

    r = verify_trace(tamper(violated_trace, tmp_path / "bad.jsonl", bad_plan), min_cycles=2)
    plan = next(c for c in r.checks if c.name == "plan" and c.agent == "A")
    assert not plan.ok and plan.detail == "the plan provides 'pA5' at P1, which offers pA1"
    assert r.agents[0].verdict == "inconclusive" and "not valid for the mission" in r.agents[0].reason
    assert r.exit_code() == 1
