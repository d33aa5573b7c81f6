"""Robot logs: bags written with `rosbags` (pose at 50 Hz with 2 ms jitter, wrench at 100 Hz,
events) from a simulated run and from hand-made cases verify as the trace does; bad logs exit 2
naming topic, message and time; export → verify gives the trace's verdicts."""
from __future__ import annotations

import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from rosbag_writer import Message, write_bag

from ltlcraft.cli import main
from ltlcraft.mission.spec import load_mission
from ltlcraft.ros.bag import Series
from ltlcraft.ros.log import grid, resample
from ltlcraft.ros.topics import _TOP_KEYS
from ltlcraft.trace import event_record, read_trace
from ltlcraft.verify import VerifyResult

ROOT = Path(__file__).parents[1]
SPEC = ROOT / "specs" / "paper.yaml"
PAPER = load_mission(SPEC)
needs_rosbags = pytest.mark.skipif(importlib.util.find_spec("rosbags") is None,
                                   reason="needs the extra ltlcraft[ros] (rosbags)")
# What no log records (controller internals, the rod's joint angles): these are never checked.
UNRECORDED_IN_LOGS = {"contact.phi_f", "contact.funnel_force", "contact.funnel_torque"}
# The physical checks (issue 13) judge the recording itself (its rate, jitter and noise, with the
# log's real-log tolerances): a log and its trace need not agree on them, and today's simulator
# fails them (issue 12), so the comparisons here leave them out until the simulator respects them.
PHYSICAL = ("geometry.", "kinematics.", "workspace", "obstacles", "time.")


def _physical(name: str) -> bool:
    return name.startswith(PHYSICAL)
MAP = """version: 1
time: header
agents:
  A: {pose: /A/pose, wrench: /A/ft}
  G:
    pose: /G/odom
    wrench: /G/ft
events: /mission/events
"""


def _verify(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, dict | None, str]:
    code = main(["verify", *args, "--json"])
    out, err = capsys.readouterr()
    return code, (json.loads(out) if out.strip() else None), err


def _result(data: dict) -> VerifyResult:
    """A VerifyResult back from its JSON (enough of it for exit codes)."""
    from ltlcraft.verify import AgentVerdict, Check
    from ltlcraft.vocab import CheckName, Verdict

    agents = tuple(AgentVerdict(a["agent"], a["goal"], tuple(a["word"]), Verdict(a["verdict"]), a["reason"])
                   for a in data["agents"])
    checks = tuple(Check(CheckName(c["name"]), c["agent"], c["ok"]) for c in data["checks"])
    return VerifyResult(data["trace"], data["mission"], data["samples"], data["events"], tuple(data["span"]),
                        data["end_reason"], data["min_cycles"], data["infer"], agents, checks)


def _verdicts(result: dict) -> tuple[dict, dict]:
    return ({a["agent"]: a["verdict"] for a in result["agents"]},
            {(c["name"], c["agent"]): c["ok"] for c in result["checks"]})


def _same_verdicts(log: dict, trace: dict, plans: bool = True) -> None:
    """The log's verdicts are the trace's, except the checks whose data no log records (and the
    plan checks, when the log carries no plans)."""
    (log_agents, log_checks), (trace_agents, trace_checks) = _verdicts(log), _verdicts(trace)
    assert log_agents == trace_agents
    assert log_checks.keys() == {k for k in trace_checks if plans or k[0] != "plan"}
    for key, ok in log_checks.items():
        if _physical(key[0]):
            continue
        if key[0] in UNRECORDED_IN_LOGS:
            assert ok is None, key
        else:
            assert ok == trace_checks[key], key


# -- a simulated run, recorded as a lab would ---------------------------------------------------------

@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One real run of the paper's mission, one suffix cycle per agent."""
    out = tmp_path_factory.mktemp("run")
    assert main(["run", str(SPEC), "-o", str(out), "--cycles", "1", "--no-report"]) == 0
    return out / "trace.jsonl"


def _recorded(trace_path: Path, seed: int = 15) -> list[Message]:
    """The run as a robot's recorder would log it: each pose at 50 Hz with ±2 ms stamp jitter
    (the pose at the stamped time) and the final pose, each wrench at 100 Hz, every event as JSON."""
    trace = read_trace(trace_path)
    c, rng = trace.columns, np.random.default_rng(seed)
    out: list[Message] = []
    for j, name in enumerate(c.agents):
        x, y, th = (c.per_agent(f)[:, j] for f in ("x", "y", "theta"))
        th = np.unwrap(th)
        stamps = np.arange(c.t[0], c.t[-1], 0.02) + rng.uniform(-0.002, 0.002, len(np.arange(c.t[0], c.t[-1], 0.02)))
        # (the recorder runs until the run ends: its last pose is the final one, which the last
        # events need, since the verifier judges nothing beyond the samples)
        stamps = np.append(np.clip(stamps, c.t[0], c.t[-1]), c.t[-1])
        kind, topic = ("pose", "/A/pose") if name == "A" else ("odom", "/G/odom")
        for s in stamps:
            out.append(Message(topic, kind, float(s), (float(np.interp(s, c.t, x)), float(np.interp(s, c.t, y)),
                                                       float(np.interp(s, c.t, th)))))
        f, lat, tq = (c.per_agent(k)[:, j] for k in ("F", "lateral", "T"))
        for i in range(len(c)):
            out.append(Message(f"/{name}/ft", "wrench", float(c.t[i]), (float(f[i]), float(lat[i]), float(tq[i]))))
    out += [Message("/mission/events", "event", e.t, event_record(e)) for e in trace.events]
    return out


@needs_rosbags
def test_a_recorded_run_verifies_as_its_trace(run: Path, tmp_path: Path, capsys) -> None:
    bag = write_bag(tmp_path / "run_bag", _recorded(run))
    (tmp_path / "map.yaml").write_text(MAP)
    args = ["--spec", str(SPEC), "--infer", "--min-cycles", "1"]
    code, log, _ = _verify(capsys, str(bag), "--topics", str(tmp_path / "map.yaml"), *args)
    trace_code, trace, _ = _verify(capsys, str(run), *args)
    assert all(c["ok"] for c in trace["checks"])
    _same_verdicts(log, trace, plans=False)
    assert log["samples"] > 0.99 * trace["samples"]
    assert code == 0 and trace_code == 0
    # --strict: not checked is a failure unless allowed, by name or by prefix
    strict = ["--topics", str(tmp_path / "map.yaml"), *args, "--strict"]
    assert _verify(capsys, str(bag), *strict)[0] == 1
    # a log records no funnels (contact.*) and no wheel velocities (kinematics.velocity)
    allowed = ["--allow-unchecked", "contact", "--allow-unchecked", "kinematics.velocity", "--allow-unchecked",
               "time.start"]   # (nor whether the log begins at the mission's start)
    assert _verify(capsys, str(bag), *strict, "--allow-unchecked", "contact")[0] == 1
    assert _verify(capsys, str(bag), *strict, *allowed)[0] == 0
    code, _, err = _verify(capsys, str(bag), *strict, "--allow-unchecked", "contakt")
    assert code == 2 and "--allow-unchecked contakt: no such check" in err
    result = _result(log)
    assert result.exit_code(True, ["contact.phi_f"]) == 1
    assert result.exit_code(True, sorted(UNRECORDED_IN_LOGS | {"kinematics.velocity", "time.start"})) == 0


@needs_rosbags
def test_export_then_verify_gives_the_traces_verdicts(run: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "out" / "run.mcap"
    assert main(["export", str(run), str(out)]) == 0
    topics = out.with_name("run.topics.yaml")
    assert "wrote" in capsys.readouterr().out and topics.is_file()
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]  # no temporary left behind
    for extra in ([], ["--infer", "--min-cycles", "1"]):  # the plans travel in /ltlcraft/header
        code, log, _ = _verify(capsys, str(out), "--topics", str(topics), "--spec", str(SPEC), *extra)
        trace_code, trace, _ = _verify(capsys, str(run), *extra)
        _same_verdicts(log, trace)
        assert code == trace_code
    assert _scene_markers(out) == {"arena", "regions", "labels", "robots", "names", "rod"}


def _scene_markers(path: Path) -> set[str]:
    from rosbags.highlevel import AnyReader

    with AnyReader([path]) as reader:
        conns = [c for c in reader.connections if c.topic == "/ltlcraft/scene"]
        _, _, raw = next(reader.messages(connections=conns))
        msg = reader.deserialize(raw, conns[0].msgtype)
    return {m.ns for m in msg.markers}


@needs_rosbags
def test_run_mcap_writes_a_verifiable_mcap_beside_the_trace(tmp_path: Path, capsys) -> None:
    assert main(["run", str(SPEC), "-o", str(tmp_path), "--duration", "3", "--no-report", "--mcap"]) == 0
    capsys.readouterr()
    assert _scene_markers(tmp_path / "trace.mcap") == {"arena", "regions", "labels", "robots", "names", "rod"}
    code, log, _ = _verify(capsys, str(tmp_path / "trace.mcap"), "--topics", str(tmp_path / "trace.topics.yaml"),
                           "--spec", str(SPEC))
    assert log["samples"] > 250
    assert code == 0


# -- hand-made logs -----------------------------------------------------------------------------------

P1 = PAPER.region("P1").center
HOLD = (P1[0] - 0.97, P1[1], 0.0)  # G, 0.97 m behind A along x: the object held


def _case(a_at=P1, seconds: float = 3.0, seed: int = 0, wrench: bool = True, events=None,
          pose_kind: str = "pose") -> list[Message]:
    """A at `a_at` and G behind it, both still, for `seconds`: poses at 50 Hz ±2 ms, wrenches at
    100 Hz (7 N axial, as the held object at rest), A leading from t = 0 and providing pA1 at 1 s."""
    rng = np.random.default_rng(seed)
    out: list[Message] = []
    g_at = (a_at[0] - 0.97, a_at[1], 0.0)
    for name, (x, y, th) in (("A", (*a_at, 0.0)), ("G", g_at)):
        for s in np.arange(0.0, seconds, 0.02) + rng.uniform(0.0, 0.002, round(seconds / 0.02)):
            out.append(Message(f"/{name}/pose", pose_kind if name == "G" else "pose", float(s), (x, y, th)))
        if wrench:
            out += [Message(f"/{name}/ft", "wrench", float(s), (7.0, 0.0, 0.0)) for s in np.arange(0.0, seconds, 0.01)]
    if events is None:
        events = [{"t": 0.0, "event": "lead", "agent": "A", "region": "P1"},
                  {"t": 1.0, "event": "arrive", "agent": "A", "region": "P1"},
                  {"t": 1.0, "event": "provide", "agent": "A", "region": "P1", "service": "pA1"}]
    out += [Message("/mission/events", "event", e["t"], e) for e in events]
    return out


CASE_MAP = """agents:
  A: {pose: /A/pose, wrench: /A/ft}
  G: {pose: /G/pose, wrench: /G/ft}
events: /mission/events
"""


def _write_map(tmp_path: Path, text: str = CASE_MAP) -> str:
    path = tmp_path / "topics.yaml"
    path.write_text(text)
    return str(path)


def _checks(result: dict) -> dict:
    return {(c["name"], c["agent"]): c for c in result["checks"]}


@needs_rosbags
@pytest.mark.parametrize(("storage", "name", "pose_kind"), [
    ("mcap", "bag", "pose"), ("sqlite", "bag", "odom"), ("mcap-file", "log.mcap", "odom"), ("ros1", "log.bag", "pose"),
])
def test_every_log_kind_reads_the_same(tmp_path: Path, capsys, storage: str, name: str, pose_kind: str) -> None:
    bag = write_bag(tmp_path / name, _case(pose_kind=pose_kind if storage != "ros1" else "pose"), storage)
    code, result, err = _verify(capsys, str(bag), "--topics", _write_map(tmp_path), "--spec", str(SPEC))
    assert code == 0, err
    checks = _checks(result)
    assert checks[("validity", "A")]["ok"] is True and checks[("contact.force", None)]["ok"] is True
    assert [a["word"] for a in result["agents"]] == [["pA1"], []]
    assert result["samples"] == pytest.approx(3.0 * PAPER.simulation.sample_rate, abs=2)


@needs_rosbags
def test_a_provide_outside_its_region_fails_validity(tmp_path: Path, capsys) -> None:
    bag = write_bag(tmp_path / "bag", _case(a_at=(2.0, 2.0)))
    code, result, _ = _verify(capsys, str(bag), "--topics", _write_map(tmp_path), "--spec", str(SPEC))
    validity = _checks(result)[("validity", "A")]
    assert code == 1 and validity["ok"] is False and validity["count"] == 1
    assert "A is not in P1" in validity["detail"]


@needs_rosbags
def test_a_provide_by_the_follower_fails_validity(tmp_path: Path, capsys) -> None:
    events = [{"t": 0.0, "event": "lead", "agent": "G", "region": "P2"},
              {"t": 1.0, "event": "provide", "agent": "A", "region": "P1", "service": "pA1"}]
    bag = write_bag(tmp_path / "bag", _case(events=events))
    code, result, _ = _verify(capsys, str(bag), "--topics", _write_map(tmp_path), "--spec", str(SPEC))
    assert code == 1 and "A is not the leader" in _checks(result)[("validity", "A")]["detail"]


@needs_rosbags
def test_data_the_log_lacks_is_not_checked_never_passed(tmp_path: Path, capsys) -> None:
    no_wrench = "agents:\n  A: {pose: /A/pose}\n  G: {pose: /G/pose}\nevents: /mission/events\n"
    bag = write_bag(tmp_path / "bag", _case(wrench=False))
    code, result, _ = _verify(capsys, str(bag), "--topics", _write_map(tmp_path, no_wrench), "--spec", str(SPEC))
    checks = _checks(result)
    assert code == 0 and checks[("contact.force", None)]["ok"] is None
    assert "not recorded: F" in checks[("contact.force", None)]["detail"]
    assert checks[("validity", "A")]["ok"] is True

    no_leads = [{"t": 1.0, "event": "provide", "agent": "A", "region": "P1", "service": "pA1"}]
    bag = write_bag(tmp_path / "bag2", _case(events=no_leads))
    code, result, _ = _verify(capsys, str(bag), "--topics", _write_map(tmp_path), "--spec", str(SPEC))
    checks = _checks(result)
    assert code == 0 and checks[("validity", "A")]["ok"] is None  # inside P1 and offered, leader unknown
    assert all(checks[(n, None)]["ok"] is None for n in ("protocol.one_leader", "protocol.fairness", "contact.force"))

    no_events = "agents:\n  A: {pose: /A/pose}\n  G: {pose: /G/pose}\n"
    code, result, _ = _verify(capsys, str(bag), "--topics", _write_map(tmp_path, no_events), "--spec", str(SPEC))
    assert code == 0 and all(c["ok"] is None for c in result["checks"] if not _physical(c["name"]))
    assert all(c["ok"] is not False for c in result["checks"] if _physical(c["name"]))   # the poses: a pair at rest
    assert all(a["verdict"] == "inconclusive" and "not recorded: events" in a["reason"] for a in result["agents"])
    assert main(["verify", str(bag), "--topics", _write_map(tmp_path, no_events), "--spec", str(SPEC),
                 "--strict", "--infer"]) == 1
    assert "not checked" in capsys.readouterr().out


def _cut(path: Path, keep: float) -> Path:
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * keep)])
    return path


@needs_rosbags
@pytest.mark.parametrize(("make", "fragments"), [
    (lambda d: write_bag(d / "bag", [m for m in _case() if m.topic != "/G/ft"]),
     ["topic /G/ft (G's wrench in", "is not in the log"]),
    (lambda d: write_bag(d / "bag", [Message("/A/pose", "raw", m.stamp, "x") if m.topic == "/A/pose" else m
                                     for m in _case()]),
     ["topic /A/pose (A's pose) has message type std_msgs/msg/String", "PoseStamped"]),
    (lambda d: _cut(write_bag(d / "log.mcap", _case(), "mcap-file"), 0.6), ["log.mcap: unreadable log"]),
    (lambda d: _cut(write_bag(d / "log.bag", _case(), "ros1"), 0.5), ["log.bag: unreadable log"]),
    (lambda d: write_bag(d / "bag", [*_case(), Message("/mission/events", "raw", 2.0, "{not json")]),
     ["topic /mission/events message 4 (t = 2.004 s): the event is not JSON"]),
    (lambda d: write_bag(d / "bag", [*_case(), Message("/mission/events", "event", 2.0, {"t": 2.0, "event": "jump"})]),
     ["topic /mission/events message 4", "unknown event kind \"jump\""]),
    (lambda d: write_bag(d / "bag", [*_case(), Message("/A/pose", "pose", 0.5, (*P1, 0.0), latency=2.6)]),
     ["topic /A/pose message 151 (t = 0.500 s): the clock goes backwards"]),
    (lambda d: write_bag(d / "bag", [*_case(), Message("/mission/events", "event", 2.0,
                                                       {"t": 0.5, "event": "arrive", "agent": "A"})]),
     ["topic /mission/events message 4 (t = 0.500 s): the clock goes backwards"]),
    (lambda d: d / "nothing.mcap", ["nothing.mcap: no such log"]),
])
def test_bad_logs_exit_2_naming_topic_message_and_time(tmp_path: Path, capsys, make, fragments) -> None:
    log = make(tmp_path)
    code, _, err = _verify(capsys, str(log), "--topics", _write_map(tmp_path), "--spec", str(SPEC))
    assert code == 2 and "Traceback" not in err
    for fragment in fragments:
        assert fragment in err


@pytest.mark.parametrize(("text", "fragment"), [
    ("agents:\n  A: {pose: /A/pose}\n", "topics.yaml:2:3: agents: missing agent 'G' of the mission"),
    ("agents:\n  A: {pose: /A/pose}\n  G: {pose: /G/pose}\n  Z: {pose: /Z/pose}\n",
     "topics.yaml:4:3: agents.Z: no agent 'Z' in the mission"),
    ("agents:\n  A: {pose: /A/pose, wrnech: /A/ft}\n  G: {pose: /G/pose}\n",
     "topics.yaml:2:22: agents.A.wrnech: unknown key 'wrnech'; did you mean 'wrench'?"),
    ("agents:\n  A: {pose: /A/pose}\n  G: {pose: /A/pose}\n",
     "topics.yaml:3:13: agents.G.pose: topic /A/pose is already the agents.A.pose"),
    ("time: wall\nagents:\n  A: {pose: /A/pose}\n  G: {pose: /G/pose}\n",
     "topics.yaml:1:7: time: expected `header` or `log`"),
    ("agents:\n  A: {pose: A/pose}\n  G: {pose: /G/pose}\n", "topics.yaml:2:13: agents.A.pose: expected a topic name"),
    ("version: 2\nagents: {}\n", "topics.yaml:1:10: version: unsupported topic map version 2"),
    ("agents: [\n", "topics.yaml:2:1: YAML syntax error"),
])
def test_topic_map_errors_name_file_line_and_column(tmp_path: Path, capsys, text: str, fragment: str) -> None:
    code, _, err = _verify(capsys, str(tmp_path / "bag"), "--topics", _write_map(tmp_path, text), "--spec", str(SPEC))
    assert code == 2 and fragment in err


def test_a_log_needs_a_spec(tmp_path: Path, capsys) -> None:
    code, _, err = _verify(capsys, str(tmp_path / "bag"), "--topics", _write_map(tmp_path))
    assert code == 2 and "a robot log holds no mission: give the mission file with --spec SPEC" in err


def test_without_the_extra_the_message_says_what_to_install(tmp_path: Path, capsys, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "rosbags", None)  # import rosbags now raises ImportError
    code, _, err = _verify(capsys, str(tmp_path / "bag"), "--topics", _write_map(tmp_path), "--spec", str(SPEC))
    assert code == 2 and "pip install 'ltlcraft[ros]'" in err
    assert main(["export", str(tmp_path / "t.jsonl"), str(tmp_path / "t.mcap")]) == 2
    assert "pip install 'ltlcraft[ros]'" in capsys.readouterr().err


def test_the_topic_map_schema_lists_exactly_the_keys_the_loader_accepts(capsys) -> None:
    assert main(["schema", "--topics"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert set(schema["properties"]) == set(_TOP_KEYS) and schema["required"] == ["agents"]
    assert set(schema["properties"]["agents"]["additionalProperties"]["properties"]) == {"pose", "wrench"}


# -- resampling ---------------------------------------------------------------------------------------

def test_resampling_interpolates_linearly_and_yaw_the_short_way() -> None:
    t = np.array([0.0, 0.021, 0.039, 0.061])
    yaw = np.array([3.0, 3.1, -3.1, -3.0])  # turning left through ±π
    s = Series("/x", t, np.column_stack([2 * t, 1 - t, yaw]))
    grid_t = grid([s], 100.0, "log")
    assert grid_t.tolist() == pytest.approx([0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06])
    out = resample(s, grid_t, angle=2)
    assert out[:, 0] == pytest.approx(2 * grid_t) and out[:, 1] == pytest.approx(1 - grid_t)
    assert np.all(np.diff(out[:, 2]) > 0) and out[-1, 2] == pytest.approx(-3.0 + 2 * math.pi, abs=0.01)


def test_the_grid_spans_only_where_every_topic_has_data() -> None:
    a = Series("/a", np.array([0.0, 1.0]), np.zeros((2, 3)))
    b = Series("/b", np.array([0.5, 2.0]), np.zeros((2, 3)))
    assert grid([a, b], 10.0, "log")[[0, -1]].tolist() == pytest.approx([0.5, 1.0])
    late = Series("/late", np.array([3.0, 4.0]), np.zeros((2, 3)))
    with pytest.raises(Exception, match="do not overlap in time: /a ends at 1.000 s, before /late starts"):
        grid([a, late], 10.0, "log")




@needs_rosbags
def test_junit_reports_not_checked_as_skipped_or_with_strict_as_failed(tmp_path: Path, capsys) -> None:
    import xml.etree.ElementTree as ET

    no_wrench = "agents:\n  A: {pose: /A/pose}\n  G: {pose: /G/pose}\nevents: /mission/events\n"
    bag = write_bag(tmp_path / "bag", _case(wrench=False))
    args = [str(bag), "--topics", _write_map(tmp_path, no_wrench), "--spec", str(SPEC)]
    cases = (([], "skipped"), (["--strict"], "failure"), (["--strict", "--allow-unchecked", "contact"], "skipped"))
    for extra, tag in cases:
        main(["verify", *args, "--junit", str(tmp_path / "j.xml"), *extra])
        capsys.readouterr()
        case = next(c for c in ET.parse(tmp_path / "j.xml").iter("testcase") if c.get("name") == "contact.force")
        assert [child.tag for child in case] == [tag], extra
