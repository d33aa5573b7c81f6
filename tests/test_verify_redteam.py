"""The holes an adversarial review found in `ltlcraft verify` (issue 13), each closed: a tampered
copy of a real `ltlcraft run` trace that the verifier certified before must now fail for the
right reason (or be refused as bad input), and the untampered trace must still pass."""
from __future__ import annotations

import copy
import dataclasses
import math
from collections.abc import Callable
from pathlib import Path

from test_verify_tamper import SPEC, Records, check_line, provides, records, tamper, verify

from ltlcraft.cli import main
from ltlcraft.mission.model import Tolerances
from ltlcraft.mission.spec import load_mission
from ltlcraft.trace.columnar import read_npz, write_npz
from ltlcraft.verify import verify_trace


def samples(recs: Records) -> list[dict]:
    return [r for r in recs if "agents" in r]


def failed(path: Path, *, spec: bool = True) -> dict[tuple[str, str | None], object]:
    """The failing checks of verifying `path` (against the paper spec unless `spec` is False)."""
    result = verify_trace(path, load_mission(SPEC) if spec else None, min_cycles=1)
    return {(c.name, c.agent): c for c in result.checks if c.ok is False}


# -- F1: events outside the samples' span ---------------------------------------------------------------

def test_provides_before_the_first_or_after_the_last_sample_are_invalid(trace: Path, tmp_path: Path,
                                                                       capsys) -> None:
    recs = records(trace)
    a_event = recs[provides(recs, "A")[0]]
    g_event = recs[provides(recs, "G")[0]]
    t_last = samples(recs)[-1]["t"]
    before = {**a_event, "t": -1000.0}
    after = {**g_event, "t": t_last + 100.0}

    def pad(rs: Records) -> None:
        rs.insert(1, before)
        rs.insert(len(rs) - 1, after)

    bad = tamper(trace, tmp_path / "t.jsonl", pad)
    fails = failed(bad)
    assert "-1000.000 s lies outside the samples" in fails[("validity", "A")].detail
    assert f"{t_last + 100.0:.3f} s lies outside the samples" in fails[("validity", "G")].detail
    code, out = verify(capsys, str(bad), "--strict", "--min-cycles", "1", "--spec", str(SPEC))
    assert code == 1 and "FAIL" in check_line(out, "validity", "A")


# -- F2: a check that cannot run is `not checked`, never dropped -------------------------------------------

def check_set(path: Path, *args: str) -> dict[tuple[str, str | None], bool | None]:
    tol = Tolerances(**dict((k, float(v)) for k, v in (a.split("=") for a in args)))
    result = verify_trace(path, load_mission(SPEC), min_cycles=1, tolerances=tol)
    return {(c.name, c.agent): c.ok for c in result.checks}


def test_checks_that_cannot_run_are_not_checked_and_the_set_of_checks_is_fixed(trace: Path, tmp_path: Path,
                                                                             capsys) -> None:
    whole = check_set(trace)
    assert all(whole.values()), whole

    def cut(rs: Records) -> None:   # the first two samples and what happens up to the second
        t1 = samples(rs)[1]["t"]
        rs[1:-1] = [r for r in rs[1:-1] if r["t"] <= t1]

    short = tamper(trace, tmp_path / "short.jsonl", cut)
    two = check_set(short)
    assert two.keys() == whole.keys()
    assert two[("kinematics.speed", "A")] is True and two[("time.order", None)] is True
    wide = check_set(trace, "window=1000000")
    assert wide.keys() == whole.keys()
    assert {k for k, ok in wide.items() if ok is None} == {(n, a) for n in (
        "kinematics.speed", "kinematics.turn_rate", "kinematics.accel", "kinematics.turn_accel",
        "kinematics.sideways", "kinematics.velocity") for a in ("A", "G")}

    def one(rs: Records) -> None:
        rs[1:-1] = [r for r in rs[1:-1] if r["t"] <= samples(rs)[0]["t"]]

    single = check_set(tamper(trace, tmp_path / "one.jsonl", one))
    assert single.keys() == whole.keys()
    assert single[("time.gap", None)] is None and single[("kinematics.velocity", "G")] is None
    code, out = verify(capsys, str(tmp_path / "one.jsonl"), "--strict", "--min-cycles", "1")
    assert code == 1 and "not checked" in check_line(out, "kinematics.accel", "A")


# -- F3/F6: what the header widens or leaves out ----------------------------------------------------------

def test_a_simulated_trace_may_not_widen_or_skip_and_another_backend_says_so(trace: Path, tmp_path: Path,
                                                                           capsys) -> None:
    for key, value in (("position_tolerance", 100.0), ("unrecorded", ["L", "phi_l"])):
        bad = tamper(trace, tmp_path / "t.jsonl", lambda rs, k=key, v=value: rs[0].update({k: v}))
        code, out = verify(capsys, str(bad), "--spec", str(SPEC))
        assert code == 2 and f"co-simulation trace (backend 'cosim') has {key}" in out, out
    bad = tamper(trace, tmp_path / "t.jsonl", lambda rs: rs[0].update(unrecorded=["Z.x"], backend="bridge"))
    code, out = verify(capsys, str(bad))
    assert code == 2 and "header unrecorded: 'Z.x' is no recorded quantity" in out

    def other(rs: Records) -> None:
        rs[0].update(backend="bridge", position_tolerance=0.5, unrecorded=["L", "phi_l"])
        for s in samples(rs):
            s["L"] = 1.9

    code, out = verify(capsys, str(tamper(trace, tmp_path / "t.jsonl", other)), "--min-cycles", "1")
    assert "header position_tolerance: 0.5 m" in out and "header unrecorded: L, phi_l" in out
    recorded = check_line(out, "geometry.recorded", "run")
    assert " ok " in recorded and "not compared (not recorded): L, phi_l" in recorded
    assert "widened by the header's position_tolerance 0.5 m" in check_line(out, "validity", "A")


# -- F4: the crushed object and overlapping robots ------------------------------------------------------

def squeeze(rs: Records, at: int, length: float) -> None:
    """Move G along the rod towards A on one sample until the poses are `length` apart."""
    s = samples(rs)[at]
    a, g = s["agents"]["A"], s["agents"]["G"]
    d = ((g["x"] - a["x"]) ** 2 + (g["y"] - a["y"]) ** 2) ** 0.5
    g["x"] = round(a["x"] + (g["x"] - a["x"]) * length / d, 6)
    g["y"] = round(a["y"] + (g["y"] - a["y"]) * length / d, 6)


def test_crush_threshold_and_robot_clearance(trace: Path, tmp_path: Path) -> None:
    crushed = failed(tamper(trace, tmp_path / "c.jsonl", lambda rs: squeeze(rs, 500, 0.45)))
    force = crushed[("contact.force", None)]
    assert force.count == 1 and "from the poses (L = 0.45 m)" in force.detail and "crushed from 0.999" in force.detail
    assert ("geometry.clearance", None) not in crushed   # 0.45 m > 0.2 + 0.2 m
    overlap = failed(tamper(trace, tmp_path / "o.jsonl", lambda rs: squeeze(rs, 500, 0.3)))
    clearance = overlap[("geometry.clearance", None)]
    assert clearance.count == 1 and abs(clearance.worst - 0.1) < 1e-5 and "radii 0.2 + 0.2 m" in clearance.detail
    assert ("contact.force", None) in overlap


# -- F5: the funnel from the mission, the modes held to the protocol ------------------------------------

def test_recorded_funnel_values_are_held_to_the_missions_controllers(trace: Path, tmp_path: Path) -> None:
    def loosen(rs: Records) -> None:
        for s in samples(rs):
            s.update(F_d=-1000.0, rho_f=1e6, rho_tau=1e6)

    fails = failed(tamper(trace, tmp_path / "t.jsonl", loosen))
    assert "recorded F_d = -1000 N" in fails[("contact.funnel_force", None)].detail
    assert "the mission's f_d is 5 N" in fails[("contact.funnel_force", None)].detail
    assert "recorded rho_tau = 1e+06 N·m" in fails[("contact.funnel_torque", None)].detail

    def widen_f(rs: Records) -> None:
        for s in samples(rs):
            s["rho_f"] = 1e6

    assert "wider than the 32 N the mission" in failed(tamper(trace, tmp_path / "t.jsonl", widen_f))[
        ("contact.funnel_force", None)].detail


def test_a_follower_relabelled_to_wait_or_a_start_in_wait_fails_the_modes(trace: Path, tmp_path: Path) -> None:
    recs = records(trace)
    following = [k for k, s in enumerate(samples(recs)) if s["agents"]["A"]["mode"] == "follow"]
    start = following[len(following) // 2]

    def relabel(rs: Records) -> None:   # one second of A's following relabelled as waiting
        for s in samples(rs)[start:start + 100]:
            s["agents"]["A"]["mode"] = "wait"

    modes = failed(tamper(trace, tmp_path / "t.jsonl", relabel))[("protocol.modes", None)]
    at = samples(recs)[start]["t"]
    assert modes.first == at
    assert f"A goes from follow to wait at t = {at:.3f} s without its sync_detected" in modes.detail

    def all_wait(rs: Records) -> None:
        for s in samples(rs):
            for a in ("A", "G"):
                s["agents"][a]["mode"] = "wait"

    modes = failed(tamper(trace, tmp_path / "t.jsonl", all_wait))[("protocol.modes", None)]
    assert "the first sample has A in wait, G in wait (a run starts with A in lead, G in follow)" in modes.detail


def test_unknown_modes_and_codes_out_of_range_are_bad_input(trace: Path, tmp_path: Path, capsys) -> None:
    def dance(rs: Records) -> None:
        samples(rs)[3]["agents"]["G"]["mode"] = "dancing"

    bad = tamper(trace, tmp_path / "t.jsonl", dance)
    line = next(k for k, text in enumerate(bad.read_text().splitlines(), 1) if '"dancing"' in text)
    code, out = verify(capsys, str(bad))
    assert code == 2 and f"t.jsonl:{line}: sample 4: agents.G.mode is 'dancing', not one of lead," in out
    packed = tmp_path / "t.npz"
    assert main(["convert", str(trace), str(packed)]) == 0
    stored = read_npz(packed)
    for field, value, words in (("leader", 5, "leader code 5 is out of range (-1 .. 1)"),
                                ("mode", -4, "mode code [-4, 4] is out of range (0 .. 4)")):
        columns = dataclasses.replace(stored.columns, **{field: getattr(stored.columns, field).copy()})
        getattr(columns, field)[7] = value if field == "leader" else [value, 4]
        with (tmp_path / "bad.npz").open("wb") as fh:
            write_npz(fh, dataclasses.replace(stored, columns=columns))
        code, out = verify(capsys, str(tmp_path / "bad.npz"))
        assert code == 2 and f"sample 8 (t = {stored.columns.t[7]:.6g} s): {words}" in out, out


# -- F9: an output path through a missing folder back to the input ---------------------------------------

def test_no_command_overwrites_its_input_through_a_missing_folder(trace: Path, tmp_path: Path, capsys) -> None:
    """(`export` writes only *.mcap, never a trace: the suffix keeps it off its input.)"""
    src = tmp_path / "trace.jsonl"
    src.write_bytes(trace.read_bytes())
    spec = tmp_path / "paper.yaml"
    spec.write_bytes(SPEC.read_bytes())
    formulas = tmp_path / "formulas.txt"
    formulas.write_text("G F a\n")
    for argv, victim in (
            (["verify", str(src), "--junit", str(tmp_path / "new" / ".." / "trace.jsonl")], src),
            (["convert", str(src), str(tmp_path / "a" / "b" / ".." / ".." / "trace.jsonl")], src),
            (["compile", str(spec), "--out", str(tmp_path / "new" / ".." / "paper.yaml")], spec),
            (["cross", "-F", str(formulas), "--csv", str(tmp_path / "new" / ".." / "formulas.txt")], formulas)):
        before = victim.read_bytes()
        code = main(argv)
        err = capsys.readouterr().err
        assert code == 2 and "refusing to overwrite the input file" in err, (argv, err)
        assert victim.read_bytes() == before and not (tmp_path / "new").exists() and not (tmp_path / "a").exists()


# -- F10: inputs that crashed the verifier ---------------------------------------------------------------

def test_numbers_beyond_float_range_and_a_missing_agent_are_bad_input(trace: Path, tmp_path: Path, capsys) -> None:
    def header(path: tuple, value: object):
        def edit(rs: Records) -> None:
            node = rs[0]["mission"]
            for key in path[:-1]:
                node = node[key]
            node[path[-1]] = value
        return edit

    def rename(rs: Records) -> None:
        s = samples(rs)[5]
        s["agents"] = {"A": s["agents"]["A"], "Z": s["agents"]["G"]}

    for edit, fragment in (
            (header(("protocol", "f_syn"), 1e308), "t_syn * f_syn must be a whole number of spin cycles"),
            (rename, "sample 6 lacks field 'agents.G'")):
        code, out = verify(capsys, str(tamper(trace, tmp_path / "t.jsonl", edit)))
        assert code == 2 and fragment in out and "internal error" not in out, out
    for edit in (header(("protocol", "w1"), 1e308), header(("workspace", "bounds"), [[-1e308, 0.0], [4.6, 4.0]])):
        code, out = verify(capsys, str(tamper(trace, tmp_path / "t.jsonl", edit)))   # no finite fairness bound
        assert code in (0, 1) and "internal error" not in out, out
    code, out = verify(capsys, str(trace), "--tolerance", "window=1e308")
    assert code == 0 and "internal error" not in out and "not checked" in check_line(out, "kinematics.speed", "A")

    text = tamper(trace, tmp_path / "t.jsonl", lambda rs: None).read_text().splitlines()
    sample = next(k for k, line in enumerate(text) if '"agents"' in line and k > 10)
    event = next(k for k, line in enumerate(text) if '"event"' in line and k > 10)
    for k, old, new, fragment in (
            (sample, '{"t": ', '{"t": 1' + "0" * 400 + ", \"was\": ", "time 't' = 1000"),
            (event, '{"t": ', '{"t": 1' + "0" * 400 + ", \"was\": ", "time 't' = 1000"),
            (sample, '"x": ', '"x": 1e999, "was": ', "'1e999' is beyond float range")):
        lines = list(text)
        lines[k] = lines[k].replace(old, new, 1)
        bad = tmp_path / "big.jsonl"
        bad.write_text("\n".join(lines) + "\n")
        code, out = verify(capsys, str(bad))
        assert code == 2 and f"big.jsonl:{k + 1}: " in out and fragment in out, out


# -- F11: every sample rate the spec validator accepts verifies -----------------------------------------

def test_sample_rates_off_the_step_grid_are_refused_and_1khz_traces_pass(tmp_path: Path, capsys) -> None:
    text = SPEC.read_text()
    assert "sample_rate: 100," in text
    (tmp_path / "r30.yaml").write_text(text.replace("sample_rate: 100,", "sample_rate: 30,"))
    assert main(["run", str(tmp_path / "r30.yaml"), "-o", str(tmp_path / "r30"), "--no-report"]) == 2
    line = next(k for k, row in enumerate(text.splitlines(), 1) if "sample_rate: 100," in row)
    err = capsys.readouterr().err
    assert f"r30.yaml:{line}:" in err and "is not a whole number of simulation steps" in err
    (tmp_path / "r1000.yaml").write_text(text.replace("sample_rate: 100,", "sample_rate: 1000,"))
    assert main(["run", str(tmp_path / "r1000.yaml"), "-o", str(tmp_path / "r1000"), "--no-report",
                 "--duration", "4"]) == 0
    result = verify_trace(tmp_path / "r1000" / "trace.jsonl", min_cycles=1)
    assert result.samples > 3900 and all(c.ok for c in result.checks if c.name != "validity"), [
        c for c in result.checks if not c.ok]


# -- F8: the trace's rate, start and lead events against the mission and the samples ----------------------

def test_rate_start_and_lead_events_are_held_to_the_mission_and_the_samples(trace: Path, tmp_path: Path,
                                                                          capsys) -> None:
    def half_rate(rs: Records) -> None:
        rs[0]["sample_rate"] = 50.0
        rs[0]["mission"]["simulation"]["sample_rate"] = 50.0
        every = [r for r in rs[1:-1] if "agents" in r]
        rs[1:-1] = [r for r in rs[1:-1] if "agents" not in r or every.index(r) % 2 == 0]

    code, out = verify(capsys, str(tamper(trace, tmp_path / "t.jsonl", half_rate)), "--spec", str(SPEC))
    assert code == 2 and "header sample_rate 50 Hz differs from the spec's simulation.sample_rate 100 Hz" in out

    def late(rs: Records) -> None:
        rs[1:-1] = [r for r in rs[1:-1] if r["t"] >= 1.5]

    start = failed(tamper(trace, tmp_path / "t.jsonl", late))[("time.start", None)]
    assert "the first sample is at t = 1.5 s, not within one period (0.01 s)" in start.detail

    def no_leads(rs: Records) -> None:
        rs[1:-1] = [r for r in rs[1:-1] if r.get("event") != "lead"]

    fails = failed(tamper(trace, tmp_path / "t.jsonl", no_leads))
    assert "without its lead event" in fails[("protocol.leads", None)].detail
    assert "to lead at t = " in fails[("protocol.modes", None)].detail

    def atlantis(rs: Records) -> None:
        next(r for r in rs if r.get("event") == "lead")["region"] = "Atlantis"

    leads = failed(tamper(trace, tmp_path / "t.jsonl", atlantis))[("protocol.leads", None)]
    assert leads.count == 1 and "names region 'Atlantis', not one of the mission's" in leads.detail


# -- F7: without --spec the trace's own header is the yardstick, and verify says so --------------------

def test_verify_warns_when_no_spec_makes_the_limits_independent_of_the_trace(trace: Path, capsys) -> None:
    assert main(["verify", str(trace), "--min-cycles", "1"]) == 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "warning: no --spec" in err and "give the mission file with --spec" in err
    assert main(["verify", str(trace), "--min-cycles", "1", "--spec", str(SPEC)]) == 0
    assert capsys.readouterr().err == ""


def test_sample_times_jittering_within_the_time_tolerance_still_pass(trace: Path, tmp_path: Path) -> None:
    """The event checks (protocol.modes, protocol.leads) allow a sample time off by the `time`
    tolerance, as the time checks do: an event and a sample may swap by that much."""
    slack = 1e-3 * 0.01   # the default `time` tolerance's share of the 100 Hz period

    def jitter(rs: Records) -> None:
        for k, s in enumerate(samples(rs)[1:-1]):
            s["t"] = round(s["t"] + (0.49 if k % 2 else -0.49) * slack, 9)

    result = verify_trace(tamper(trace, tmp_path / "t.jsonl", jitter), load_mission(SPEC), min_cycles=1)
    assert result.certified, [c for c in result.checks if not c.ok]


# -- leftovers: a turning arc sampled slowly, and a slide at that rate ---------------------------------------

def decimate(every: int) -> Callable[[Records], None]:
    """Keep every `every`-th sample (all events), the header's and the mission's rate divided by it."""
    def edit(rs: Records) -> None:
        rate = rs[0]["sample_rate"] / every
        rs[0]["sample_rate"] = rate
        rs[0]["mission"]["simulation"]["sample_rate"] = rate
        kept = {id(s) for s in samples(rs)[::every]}
        rs[1:-1] = [r for r in rs[1:-1] if "agents" not in r or id(r) in kept]
    return edit


def test_a_real_run_sampled_at_5_hz_passes_and_a_slide_at_5_hz_still_fails(trace: Path, tmp_path: Path) -> None:
    """At 5 Hz the chord of an interval on which (u, r) change lies off the mid heading by up to
    (u_max turn_accel + accel |r|) dt²/12 of velocity (4 mm/s here): allowed, and said; a slide of
    0.1 m/s across the heading is not."""
    slow = tamper(trace, tmp_path / "five.jsonl", decimate(20))
    result = verify_trace(slow, min_cycles=1)
    assert result.samples < 600 and result.certified, [c for c in result.checks if not c.ok]
    side = {c.agent: c for c in result.checks if c.name == "kinematics.sideways"}
    assert all(0.001 < c.worst < 0.02 for c in side.values()), side   # beyond the tolerance alone

    def slide(rs: Records) -> None:   # A drifts 2 cm a sample (0.1 m/s) across its heading, ten samples
        for k, r in enumerate(samples(rs)[100:]):
            a = r["agents"]["A"]
            step = 0.02 * min(k, 10)
            a["x"] -= step * math.sin(a["theta"])
            a["y"] += step * math.cos(a["theta"])

    fails = failed(tamper(slow, tmp_path / "slide.jsonl", slide), spec=False)
    assert fails[("kinematics.sideways", "A")].count == 10, fails
    assert "(u_max turn_accel + accel |r|) dt²/12" in fails[("kinematics.sideways", "A")].detail


# -- leftovers: messages on missing values, a repeated time, a byte-order mark --------------------------------

def test_a_missing_pose_or_time_is_one_message_naming_the_sample(trace: Path, tmp_path: Path, capsys) -> None:
    def null_x(rs: Records) -> None:
        samples(rs)[500]["agents"]["A"]["x"] = None

    bad = tamper(trace, tmp_path / "t.jsonl", null_x)
    line = next(k for k, text in enumerate(bad.read_text().splitlines(), 1) if '"x": null' in text)
    code, out = verify(capsys, str(bad), "--spec", str(SPEC))
    assert code == 2 and out.count("\n") == 1, out   # one line, no table of failing checks
    assert f"t.jsonl:{line}: sample 501 (t = 5.000 s) has no finite A.x (null, NaN or infinite)" in out, out
    packed = tmp_path / "t.npz"
    assert main(["convert", str(trace), str(packed)]) == 0
    capsys.readouterr()
    stored = read_npz(packed)
    columns = dataclasses.replace(stored.columns, t=stored.columns.t.copy())
    columns.t[7] = float("nan")
    with (tmp_path / "nan.npz").open("wb") as fh:
        write_npz(fh, dataclasses.replace(stored, columns=columns))
    code, out = verify(capsys, str(tmp_path / "nan.npz"), "--spec", str(SPEC))
    assert code == 2 and out.count("\n") == 1 and "nan.npz: sample 8 (after t = 0.060 s) has no finite t" in out, out


def test_a_repeated_time_fails_time_order_alone_without_numpy_warnings(trace: Path, tmp_path: Path, capsys) -> None:
    def repeat(rs: Records) -> None:   # (pytest turns any warning into an error: exit 3, were there one)
        at = rs.index(samples(rs)[300])
        rs.insert(at + 1, copy.deepcopy(rs[at]))   # the same sample twice

    code, out = verify(capsys, str(tamper(trace, tmp_path / "t.jsonl", repeat)), "--spec", str(SPEC),
                       "--min-cycles", "1")
    assert code == 1 and "Warning" not in out
    assert "FAIL" in check_line(out, "time.order", "run") and "1 of 41 checks failed" in out, out


def test_a_byte_order_mark_before_a_json_lines_trace_is_skipped(trace: Path, tmp_path: Path) -> None:
    marked = tmp_path / "bom.jsonl"
    marked.write_bytes(b"\xef\xbb\xbf" + trace.read_bytes())
    assert verify_trace(marked, min_cycles=1).to_json() | {"trace": ""} == verify_trace(
        trace, min_cycles=1).to_json() | {"trace": ""}
