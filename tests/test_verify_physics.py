"""The verifier's physical checks on a physically valid trace (`physical.py`): it passes every check,
and each kind of tampering fails the check it should (teleport, separation, sideways slide, out of
the arena, speed, joint, time backwards, gap); random pose edits beyond the tolerances never leave
the trace certified with every check passing; tolerances come from the spec, --tolerance, a profile."""
from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from ltlcraft.cli import main
from ltlcraft.mission.model import REAL_LOG_TOLERANCES, Tolerances
from ltlcraft.verify import VerifyResult, verify_trace

Records = list[dict]
PHYSICAL = {"geometry.recorded", "geometry.joint", "geometry.lateral", "kinematics.speed", "kinematics.turn_rate",
            "kinematics.accel", "kinematics.turn_accel", "kinematics.sideways", "kinematics.velocity", "workspace",
            "time.order", "time.rate", "time.gap"}


def records(path: Path) -> Records:
    return [json.loads(line) for line in path.read_text().splitlines()]


def tamper(src: Path, dst: Path, edit: Callable[[Records], None]) -> Path:
    """Apply `edit` to the records of `src`, recount the end record, write `dst`."""
    recs = records(src)
    edit(recs)
    body = recs[1:-1]
    recs[-1].update(samples=sum("agents" in r for r in body), events=sum("event" in r for r in body))
    dst.write_text("".join(json.dumps(r) + "\n" for r in recs))
    return dst


def samples(recs: Records) -> list[dict]:
    return [r for r in recs if "agents" in r]


def failed(result: VerifyResult) -> dict[tuple[str, str | None], object]:
    return {(c.name, c.agent): c for c in result.checks if not c.ok}


def test_the_valid_trace_is_certified_with_every_check_passing(physical_trace_path: Path, capsys) -> None:
    r = verify_trace(physical_trace_path)
    assert r.certified and not failed(r)
    assert {c.name for c in r.checks} >= PHYSICAL
    assert main(["verify", str(physical_trace_path), "--strict"]) == 0
    out = capsys.readouterr().out
    assert "tolerances: position=1e-05 m, length=1e-05 m" in out and "window=0 s" in out
    joint = next(line for line in out.splitlines() if line.startswith("geometry.joint"))
    assert joint.split()[2:4] == ["ok", "0"] and "1.047 rad" in joint and "+0.0001" in joint


def test_every_check_states_its_tolerance_and_limit(physical_trace_path: Path) -> None:
    r = verify_trace(physical_trace_path)
    for c in r.checks:
        if c.name in PHYSICAL:
            assert c.tolerance is not None and c.unit, c
    speed = next(c for c in r.checks if c.name == "kinematics.speed" and c.agent == "A")
    assert (speed.limit, speed.tolerance) == (0.6, 1e-3) and 0.2 < speed.worst <= 0.6


# -- tampering: each fails for the right check ----------------------------------------------------------

def shift(recs: Records, first: int, count: int, agents: tuple[str, ...], dx: float = 0.0, dy: float = 0.0,
          dtheta: float = 0.0) -> None:
    for r in samples(recs)[first:first + count]:
        for a in agents:
            r["agents"][a]["x"] += dx
            r["agents"][a]["y"] += dy
            r["agents"][a]["theta"] += dtheta


def test_teleport_of_both_robots_fails_the_speed(physical_trace_path: Path, tmp_path: Path) -> None:
    bad = tamper(physical_trace_path, tmp_path / "t.jsonl", lambda rs: shift(rs, 1000, 50, ("A", "G"), dx=3.0))
    r = verify_trace(bad)
    t = [s["t"] for s in samples(records(bad))]
    for agent in ("A", "G"):
        speed = failed(r)[("kinematics.speed", agent)]
        assert (speed.count, speed.first, speed.last) == (2, t[999], t[1049])
        assert speed.worst > 250 and "|u|" in speed.detail   # 3 m in 10 ms (its forward part)
    assert ("geometry.recorded", None) not in failed(r)   # the pair kept its shape: only the motion is wrong


def test_separation_with_L_edited_fails_the_contact_force(physical_trace_path: Path, tmp_path: Path) -> None:
    def pull(rs: Records) -> None:   # G 0.93 m further back (the rod lies near the x axis), L edited to match
        for r in samples(rs)[2000:2001]:
            a, g = r["agents"]["A"], r["agents"]["G"]
            g["x"] -= 0.93
            r["L"] = round(math.hypot(a["x"] - g["x"], a["y"] - g["y"]), 6)

    r = verify_trace(tamper(physical_trace_path, tmp_path / "t.jsonl", pull))
    force = failed(r)[("contact.force", None)]
    assert force.count == 1 and "F = -30 N from the poses (L = 1.8" in force.detail
    assert "recorded F = " in failed(r)[("geometry.recorded", None)].detail   # F no longer fits L


def test_sideways_slide_fails_sideways(physical_trace_path: Path, tmp_path: Path) -> None:
    def slide(rs: Records) -> None:   # both drift 2 mm a sample (0.2 m/s) across their heading, then stay
        for k, r in enumerate(samples(rs)[600:]):
            for a in ("A", "G"):
                th = r["agents"][a]["theta"]
                step = 0.002 * min(k, 20)
                r["agents"][a]["x"] -= step * math.sin(th)
                r["agents"][a]["y"] += step * math.cos(th)

    r = verify_trace(tamper(physical_trace_path, tmp_path / "t.jsonl", slide))
    for agent in ("A", "G"):
        side = failed(r)[("kinematics.sideways", agent)]
        assert side.count == 20 and side.worst == pytest.approx(0.2, rel=0.05)


def test_out_of_the_arena_fails_workspace(physical_trace_path: Path, tmp_path: Path) -> None:
    def shrink(rs: Records) -> None:   # the arena's right wall just beyond R1 (A's footprint is 0.2 m)
        mission = rs[0]["mission"]
        r1 = next(g for g in mission["regions"] if g["name"] == "R1")
        mission["workspace"]["bounds"][1][0] = r1["center"][0] + 0.16

    r = verify_trace(tamper(physical_trace_path, tmp_path / "t.jsonl", shrink))
    assert set(failed(r)) == {("workspace", "A")}
    ws = failed(r)[("workspace", "A")]
    assert ws.worst == pytest.approx(0.04, abs=2e-3) and "outside the bounds by" in ws.detail


def test_speed_beyond_the_limit_fails_speed(physical_trace_path: Path, tmp_path: Path) -> None:
    def rush(rs: Records) -> None:   # the pair 7 mm a sample further along the heading: +0.7 m/s
        for k, r in enumerate(samples(rs)[300:]):
            for a in ("A", "G"):
                th = r["agents"][a]["theta"]
                r["agents"][a]["x"] += 0.007 * min(k, 40) * math.cos(th)
                r["agents"][a]["y"] += 0.007 * min(k, 40) * math.sin(th)

    r = verify_trace(tamper(physical_trace_path, tmp_path / "t.jsonl", rush))
    for agent in ("A", "G"):
        speed = failed(r)[("kinematics.speed", agent)]
        assert speed.worst > 0.9 and speed.limit == 0.6


def test_joint_beyond_its_limit_fails_the_joint(physical_trace_path: Path, tmp_path: Path) -> None:
    def turn(rs: Records) -> None:   # G turns smoothly by 1.2 rad (within its rates), recorded r to match
        ss = samples(rs)
        for k, r in enumerate(ss[3000:]):
            tau = min(k * 0.01, 2.0)
            r["agents"]["G"]["theta"] += 0.6 * (1 - math.cos(math.pi * tau / 2))
            if tau < 2.0:
                r["agents"]["G"]["r"] += 0.6 * math.pi / 2 * math.sin(math.pi * tau / 2)

    r = verify_trace(tamper(physical_trace_path, tmp_path / "t.jsonl", turn))
    joint = failed(r)[("geometry.joint", "G")]
    assert joint.worst > 1.1 and joint.limit == pytest.approx(1.0472)
    assert ("kinematics.turn_rate", "G") not in failed(r) and ("kinematics.turn_accel", "G") not in failed(r)


def test_time_running_backwards_fails_time_order(physical_trace_path: Path, tmp_path: Path) -> None:
    def back(rs: Records) -> None:
        ss = samples(rs)
        ss[1500]["t"], ss[1501]["t"] = ss[1501]["t"], ss[1500]["t"]

    bad = tamper(physical_trace_path, tmp_path / "t.jsonl", back)
    order = failed(verify_trace(bad))[("time.order", None)]
    assert order.count == 1 and "times must increase strictly" in order.detail
    assert main(["verify", str(bad)]) == 1


def test_gap_in_the_samples_fails_time_gap_and_says_where(physical_trace_path: Path, tmp_path: Path) -> None:
    def drop(rs: Records) -> None:
        ss = samples(rs)
        gone = {id(r) for r in ss[2000:2030]}
        rs[:] = [r for r in rs if id(r) not in gone]

    bad = tamper(physical_trace_path, tmp_path / "t.jsonl", drop)
    ss = samples(records(physical_trace_path))
    gap = failed(verify_trace(bad))[("time.gap", None)]
    assert gap.count == 1 and gap.first == ss[1999]["t"]
    assert f"{ss[1999]['t']:.3f}–{ss[2030]['t']:.3f} s" in gap.detail and gap.worst == pytest.approx(0.31)


# -- random pose edits beyond the tolerances never certify with every check passing --------------------

EDITS = st.lists(st.tuples(st.integers(0, 4480), st.sampled_from(["A", "G"]), st.sampled_from(["x", "y", "theta"]),
                           st.floats(1e-3, 2.0), st.booleans()), min_size=1, max_size=3)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(edits=EDITS)
def test_random_pose_edits_never_certify(physical_trace_path: Path, tmp_path: Path, edits) -> None:
    n = len(samples(records(physical_trace_path)))
    assume(len({(i % n, agent, field) for i, agent, field, _, _ in edits}) == len(edits))  # (two could cancel)

    def edit(rs: Records) -> None:
        ss = samples(rs)
        for i, agent, field, size, negative in edits:
            ss[i % len(ss)]["agents"][agent][field] += -size if negative else size

    r = verify_trace(tamper(physical_trace_path, tmp_path / "edited.jsonl", edit))
    assert not r.certified
    assert {c.name for c in r.checks if not c.ok} & PHYSICAL


# -- tolerances -----------------------------------------------------------------------------------------

def test_tolerance_option_widens_a_check(physical_trace_path: Path, tmp_path: Path, capsys) -> None:
    bad = tamper(physical_trace_path, tmp_path / "t.jsonl", lambda rs: shift(rs, 1000, 1, ("A",), dx=2e-4))
    assert main(["verify", str(bad)]) == 1
    capsys.readouterr()
    assert main(["verify", str(bad), "--tolerance", "length=1e-3", "--tolerance", "accel=5",
                 "--tolerance", "speed=0.05", "--tolerance", "sideways=0.05"]) == 0
    out = capsys.readouterr().out
    assert "length=0.001 m" in out and "accel=5 m/s²" in out and "speed=0.05 m/s" in out


@pytest.mark.parametrize(("arg", "fragment"), [
    ("spd=1", "expected KEY=VALUE with KEY one of position, length"),
    ("speed", "expected KEY=VALUE"),
    ("speed=-1", "tolerance speed: expected a number >= 0, got '-1'"),
    ("speed=nan", "tolerance speed: expected a number >= 0"),
])
def test_bad_tolerance_option_is_bad_input(physical_trace_path: Path, capsys, arg: str, fragment: str) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["verify", str(physical_trace_path), "--tolerance", arg])
    assert exit_.value.code == 2 and fragment in capsys.readouterr().err


def test_real_log_profile_is_wider_than_the_defaults_everywhere() -> None:
    default = Tolerances()
    for name in Tolerances.__dataclass_fields__:
        assert getattr(REAL_LOG_TOLERANCES, name) > getattr(default, name), name


def test_real_log_profile_averages_localisation_noise(physical_trace_path: Path, tmp_path: Path, capsys) -> None:
    """1 cm / 1° of noise on every pose breaks the simulation defaults but not the real-log profile."""
    import random

    rng = random.Random(7)

    def noisy(rs: Records) -> None:
        for r in samples(rs):
            for a in ("A", "G"):
                r["agents"][a]["x"] += rng.gauss(0, 0.01)
                r["agents"][a]["y"] += rng.gauss(0, 0.01)
                r["agents"][a]["theta"] += rng.gauss(0, math.radians(1))
            r["L"] = None   # a log records no rod length: only the poses

    bad = tamper(physical_trace_path, tmp_path / "t.jsonl", noisy)
    assert main(["verify", str(bad)]) == 1
    capsys.readouterr()
    r = verify_trace(bad, tolerances=REAL_LOG_TOLERANCES)
    assert set(failed(r)) <= {("geometry.recorded", None)}


def test_verify_section_of_the_spec_is_validated_and_located(tmp_path: Path) -> None:
    from ltlcraft.errors import SpecError
    from ltlcraft.mission.spec import load_mission

    spec = Path(__file__).parents[1] / "specs" / "paper.yaml"
    text = spec.read_text() + "verify:\n  speed: 0.01\n  window: -1\n"
    path = tmp_path / "m.yaml"
    path.write_text(text)
    with pytest.raises(SpecError) as err:
        load_mission(path)
    line = len(text.splitlines())
    assert f"m.yaml:{line}:11: verify.window: expected a number >= 0, got -1" in str(err.value)
    path.write_text(spec.read_text() + "verify:\n  speed: 0.01\n  sped: 1\n")
    with pytest.raises(SpecError, match="unknown key 'sped'; did you mean 'speed'"):
        load_mission(path)
    path.write_text(spec.read_text() + "verify:\n  speed: 0.01\n")
    assert load_mission(path).verify == Tolerances(speed=0.01)


# -- real simulator runs ---------------------------------------------------------------------------------

def test_real_simulator_runs_pass_every_physical_check(tmp_path: Path) -> None:
    spec = Path(__file__).parents[1] / "specs" / "paper.yaml"
    for seed in (0, 1):
        out = tmp_path / f"s{seed}"
        assert main(["run", str(spec), "-o", str(out), "--cycles", "1", "--no-report", "--seed", str(seed)]) == 0
        r = verify_trace(out / "trace.jsonl", min_cycles=1)
        assert not failed(r), failed(r)


@settings(max_examples=60, deadline=None)
@given(steps=st.lists(st.floats(-3.0, 3.0), min_size=1, max_size=40), start=st.floats(-20.0, 20.0))
def test_rod_unwrap_and_wrap_match_numpy(steps: list[float], start: float) -> None:
    """`ltlcraft.sim.rod.unwrap` is `numpy.unwrap` (steps below π, so no tie); `wrap` lands in
    [-π, π] on the same angle."""
    import numpy as np

    from ltlcraft.sim.rod import unwrap, wrap

    a = np.cumsum([start, *steps])
    wrapped = wrap(a)
    assert (np.abs(wrapped) <= math.pi).all()
    assert np.allclose(np.cos(wrapped), np.cos(a)) and np.allclose(np.sin(wrapped), np.sin(a))
    assert np.allclose(unwrap(wrapped), np.unwrap(wrapped), rtol=0, atol=1e-9)


def test_the_envelope_and_the_verifier_derive_the_same_rod(physical_trace_path: Path) -> None:
    """One derivation of the joints and the lateral force from the poses (`ltlcraft.sim.rod`):
    the report's envelope and the verifier's checks read the same numbers, and both stay within
    the one lateral bound."""
    import numpy as np

    from ltlcraft.sim.envelope import trace_envelope
    from ltlcraft.sim.rod import lateral_bound
    from ltlcraft.trace import read_trace
    from ltlcraft.verify_physics import derive

    trace = read_trace(physical_trace_path)
    mission, c = trace.header.mission, trace.columns
    env, state = trace_envelope(mission, c), derive(mission, c)
    order = [c.agents.index(name) for name in env.agents]
    assert np.array_equal(env.joint, state.psi[:, order])
    assert np.array_equal(env.lateral, state.lateral)
    assert env.lateral_bound(mission) == lateral_bound(mission)
    assert np.abs(state.lateral).max() <= lateral_bound(mission)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(block=st.integers(5, 2000), window=st.sampled_from([0.0, 0.03, 0.5]),
       edits=st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 1), st.integers(0, 4),
                                st.sampled_from([math.nan, math.inf, 5.0, -3.0, 0.2])), max_size=6),
       times=st.lists(st.integers(0, 10**6), max_size=2), unrecorded=st.booleans())
def test_kinematics_in_blocks_are_the_checks_of_the_whole_run(physical_trace_path: Path, block: int, window: float,
                                                               edits, times, unrecorded: bool) -> None:
    """The kinematics checks made block by block of intervals (`verify_physics.BLOCK`) are the
    checks of the whole run at once: counts, first and last times, worst values and detail lines,
    on a trace with NaN, infinite and spiking poses and velocities and time going back."""
    import dataclasses

    import numpy as np

    import ltlcraft.verify_physics as vp
    from ltlcraft.trace import read_trace

    trace = read_trace(physical_trace_path)
    c = trace.columns
    n = len(c)
    agent, t = np.array(c.agent), np.array(c.t)
    for at, col, field, value in edits:
        agent[at % n, col, field] += value
    for at in times:
        t[at % n] = t[(at % n) - 3]
    c = dataclasses.replace(c, agent=np.asfortranarray(agent), t=t)
    tol = Tolerances(window=window)
    skip = frozenset({f"{c.agents[0]}.u", f"{c.agents[1]}.r"}) if unrecorded else frozenset()
    mission, rate = trace.header.mission, trace.header.sample_rate
    assert block < n <= vp.BLOCK   # (the whole run is one block, `block` cuts it in several)
    with np.errstate(all="ignore"):
        whole = vp.kinematics_checks(mission, c, rate, tol, skip)
        saved, vp.BLOCK = vp.BLOCK, block
        try:
            blocks = vp.kinematics_checks(mission, c, rate, tol, skip)
        finally:
            vp.BLOCK = saved
    assert repr(blocks) == repr(whole)   # (repr: NaN worst values compare too)
    assert not all(check.ok for check in whole) or not edits   # (every edit breaks some check)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(block=st.integers(3, 3000),
       edits=st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 8), st.integers(0, 2),
                                st.sampled_from([math.inf, 40.0, -3.0, 0.7, 1e-3])), max_size=8))
def test_rod_geometry_and_contact_checks_in_blocks_are_those_of_the_whole_run(physical_trace_path: Path, block: int,
                                                                             edits) -> None:
    """geometry.*, contact.* and the funnel checks made `BLOCK` samples at a time are the checks of
    the whole run at once, on a trace whose recorded rod values, poses and modes are edited."""
    import dataclasses

    import numpy as np

    import ltlcraft.verify as v
    import ltlcraft.verify_physics as vp
    from ltlcraft.trace import read_trace

    trace = read_trace(physical_trace_path)
    c = trace.columns
    n = len(c)
    run, agent, mode = np.array(c.run), np.array(c.agent), np.array(c.mode)
    for at, field, col, value in edits:
        i = at % n
        if field < 6:
            run[i, field] += value   # L, F, T_f, phi_f, phi_l, F_d
        elif field < 8:
            agent[i, col % 2, field - 6] += value if math.isfinite(value) else 1.0   # x, y (finite: else bad input)
        else:
            mode[i, col % 2] = 4 - mode[i, col % 2] % 5   # another mode
    c = dataclasses.replace(c, run=run, agent=np.asfortranarray(agent), mode=np.asfortranarray(mode))
    edited = dataclasses.replace(trace, columns=c)
    assert block < n <= vp.BLOCK   # (the whole run is one block, `block` cuts it in several)
    with np.errstate(all="ignore"):
        whole = v.verify_trace(edited, min_cycles=1)
        saved, vp.BLOCK, v.BLOCK = vp.BLOCK, block, block
        try:
            blocks = v.verify_trace(edited, min_cycles=1)
        finally:
            vp.BLOCK = v.BLOCK = saved
    assert repr(blocks) == repr(whole)   # (repr: NaN worst values compare too)
