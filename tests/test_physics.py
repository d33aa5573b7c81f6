"""Physically credible co-manipulation (issue 12): every run keeps the robots' limits, re-derived
from the recorded poses and velocities (`ltlcraft.sim.envelope`), not from what the sim flagged.

The simulated runs are shared per module: the paper's mission for seeds 0-4 (two cycles), every
other spec in specs/ (one cycle), and a few random missions (Hypothesis; longer sweeps: bench/).
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from ltlcraft.errors import SpecError
from ltlcraft.mission.model import Mission, ObjectParams, RobotLimits
from ltlcraft.mission.product import synthesize
from ltlcraft.mission.spec import load_mission
from ltlcraft.sim.actuator import Actuator
from ltlcraft.sim.backend import RunOptions, run
from ltlcraft.sim.envelope import Envelope, trace_envelope
from ltlcraft.sim.physics import joint_torque
from ltlcraft.sim.sync import ToneDetector, spin_delay, spin_heading, spin_limit
from ltlcraft.trace import read_trace

ROOT = Path(__file__).resolve().parents[1]
SPECS = ROOT / "specs"
PAPER_ORDER = ["A:P1", "A:P4", "G:P2", "G:P3", "A:P5"]
#: Recorded values are rounded to 6 decimals: finite differences over 10 ms carry ±1e-4.
ROUND = 1e-6


def _run(mission: Mission, out: Path, **opts):
    result = run(mission, synthesize(mission), RunOptions(out, **opts))
    trace = read_trace(out)
    return result, trace, trace_envelope(mission, trace.columns)


def assert_within_limits(mission: Mission, env: Envelope) -> None:
    """Every sample: joints, lateral force, speeds, turn rates, accelerations, footprints."""
    for k, name in enumerate(env.agents):
        lim = env.limits[k]
        assert np.abs(env.joint[:, k]).max() <= lim.joint_limit, f"{name}'s joint leaves its range"
        assert np.abs(env.u[:, k]).max() <= lim.max_speed + ROUND, f"{name} too fast"
        assert np.abs(env.r[:, k]).max() <= lim.max_turn_rate + ROUND, f"{name} turns too fast"
        assert np.abs(env.du[:, k]).max() <= lim.max_accel + 1e-3, f"{name} accelerates too hard"
        assert np.abs(env.dr[:, k]).max() <= lim.max_turn_accel + 1e-3, f"{name} turn-accelerates too hard"
        assert env.wall[:, k].min() >= 0.0, f"{name}'s footprint leaves the arena"
    assert np.abs(env.lateral).max() <= env.lateral_bound(mission)


def assert_claims_felt_none_false(events) -> None:
    """Each claim is felt by the partner (a 'felt' yield within 0.5 s) and no yield lacks a claim."""
    claims = [e for e in events if e.kind == "claim"]
    yields = [e for e in events if e.kind == "yield"]
    assert len(yields) == len(claims)
    for c, y in zip(claims, yields, strict=True):
        assert y.agent != c.agent and y.cause == "felt" and 0.0 <= y.t - c.t < 0.5


@pytest.fixture(scope="module")
def paper_runs(tmp_path_factory: pytest.TempPathFactory):
    mission = load_mission(SPECS / "paper.yaml")
    out = tmp_path_factory.mktemp("paper")
    return mission, {seed: _run(mission, out / f"s{seed}.jsonl", seed=seed) for seed in range(5)}


@pytest.mark.parametrize("seed", range(5))
def test_paper_mission_keeps_the_order_the_limits_and_the_protocol(paper_runs, seed: int) -> None:
    mission, runs = paper_runs
    result, trace, env = runs[seed]
    assert result.reason == "cycles_done" and result.violations == 0
    assert result.t <= 300.0
    leads = [f"{e.agent}:{e.region}" for e in trace.events if e.kind == "lead"]
    assert leads[:5] == PAPER_ORDER
    later = [lead.split(":")[0] for lead in leads[5:]]
    assert {"A", "G"} <= set(later[:4])                       # both keep leading ...
    assert max(len(m.group()) for m in re.finditer(r"A+|G+", "".join(later))) <= 2   # ... in short runs
    assert_within_limits(mission, env)
    assert_claims_felt_none_false(trace.events)
    syncs = [e for e in trace.events if e.kind == "sync_detected"]
    assert len(syncs) == len(leads) - 1 and all(abs(e.estimate - e.true_end) <= 0.1 for e in syncs)


def test_a_waypoint_behind_the_leader_is_reached_by_reversing(paper_runs) -> None:
    """P1 lies 0.28 m behind A: A backs up (pushes) there; its heading turns far less than the
    joint range (no spin under the rod)."""
    mission, runs = paper_runs
    _, trace, env = runs[0]
    arrive = next(e.t for e in trace.events if e.kind == "arrive")
    leg = env.t <= arrive
    a = env.agents.index("A")
    theta = np.unwrap(trace.columns.per_agent("theta")[:, trace.columns.agents.index("A")])
    assert env.u[leg, a].min() < -0.05 and env.u[leg, a].max() < 0.02
    assert np.abs(theta[leg] - theta[0]).max() < mission.agents[0].robot.joint_limit


@pytest.fixture(scope="module")
def spec_runs(tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("specs")
    runs = {}
    for path in sorted(SPECS.glob("*.yaml")):
        if path.name != "paper.yaml":
            mission = load_mission(path)
            runs[path.stem] = (mission, *_run(mission, out / f"{path.stem}.jsonl", cycles=1))
    return runs


@pytest.mark.parametrize("name", sorted(p.stem for p in SPECS.glob("*.yaml") if p.name != "paper.yaml"))
def test_every_example_spec_runs_within_the_limits(spec_runs, name: str) -> None:
    mission, result, trace, env = spec_runs[name]
    assert result.reason == "cycles_done" and result.violations == 0
    assert_within_limits(mission, env)
    assert_claims_felt_none_false(trace.events)


# -- random missions ------------------------------------------------------------------------------

@st.composite
def missions(draw: st.DrawFn) -> dict:
    w, h = draw(st.floats(3.0, 6.0)), draw(st.floats(3.0, 6.0))
    n = draw(st.integers(3, 4))
    regions = {f"R{i}": {"center": [round(draw(st.floats(0.15, w - 0.15)), 3),
                                    round(draw(st.floats(0.15, h - 0.15)), 3)], "radius": 0.15}
               for i in range(n)}
    x, y = draw(st.floats(1.2, w - 1.2)), draw(st.floats(1.2, h - 1.2))   # both footprints inside
    th = draw(st.floats(-math.pi, math.pi))
    names = list(regions)
    return {
        "workspace": {"bounds": [[0, 0], [round(w, 3), round(h, 3)]]},
        "regions": regions,
        "agents": {
            "A": {"start": [round(x, 6), round(y, 6), round(th, 6)], "leader": True,
                  "services": {r: [f"a{i}"] for i, r in enumerate(names[: n // 2])},
                  "goal": " & ".join(f"GF a{i}" for i in range(n // 2))},
            "B": {"start": [round(x - 0.97 * math.cos(th), 6), round(y - 0.97 * math.sin(th), 6), round(th, 6)],
                  "services": {r: [f"b{i}"] for i, r in enumerate(names[n // 2:])},
                  "goal": " & ".join(f"GF b{i}" for i in range(n - n // 2))},
        },
        "simulation": {"duration": 120.0, "cycles": 1},
    }


@settings(max_examples=6, deadline=None, phases=(Phase.explicit, Phase.reuse, Phase.generate),   # no shrinking:
          suppress_health_check=[HealthCheck.function_scoped_fixture])                        # runs are seconds each
@given(spec=missions())
def test_random_missions_run_within_the_limits_or_are_refused_located(spec: dict, tmp_path: Path) -> None:
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(spec))
    try:
        mission = load_mission(path)
    except SpecError as err:
        assert re.match(rf"{re.escape(str(path))}:\d+:\d+: ", str(err)), str(err)   # located
        return
    result, trace, env = _run(mission, tmp_path / "t.jsonl")
    assert result.reason in ("cycles_done", "duration") and result.violations == 0
    assert any(e.kind == "provide" for e in trace.events)            # it makes progress
    assert_within_limits(mission, env)


# -- refusals and the spin ------------------------------------------------------------------------

def _paper_text() -> str:
    return (SPECS / "paper.yaml").read_text()


@pytest.mark.parametrize(("edit", "where", "fragment"), [
    (lambda t: t.replace("P2: {center: [3.48, 1.78]", "P2: {center: [4.40, 0.18]"), "regions.P2.center",
     "region P2 cannot be served"),
    (lambda t: t + "robot: {max_turn_accel: 5.0}\n", "controllers.spin_amplitude", "does not fit robot A"),
    (lambda t: t.replace("controllers: {}", "controllers: {arrive_radius: 0.3}"), "regions.P1.radius",
     "smaller than controllers.arrive_radius 0.3 m"),
    (lambda t: t.replace("controllers: {}", "controllers: {rho_tau_inf: 4.0}"), "controllers.rho_tau_inf",
     "T(joint_limit)"),
    (lambda t: t.replace("controllers: {}", "controllers: {rho_f_inf: 26.0}"), "controllers.rho_f_inf", "F̄ − F_d"),
    (lambda t: t.replace("controllers: {}", "controllers: {rho_f0: 2.0}"), "controllers.rho_f0", "start force"),
    (lambda t: t.replace("sample_rate: 100", "sample_rate: 2000"), "simulation.sample_rate", "exceeds"),
    (lambda t: t + "robot: {radius: 0.45}\n", "agents.A.robot.radius", "the footprints (radii 0.45 + 0.45 m) overlap"),
    (lambda t: t.replace("start: [1.53, 3.63, 0.50]", "start: [1.53, 3.63, 2.0]"), "agents.A.start",
     "joint starts deflected 1.5 rad"),
    (lambda t: t.replace("    leader: true\n", "    leader: true\n    robot: {max_accel: 0.3}\n"),
     "agents.A.robot.max_accel", "below the 0.4 m/s² its partner G speeds up at"),
    (lambda t: t.replace("stiffness: 250,", "stiffness: 1000,"), "object.stiffness", "force loop is too fast"),
    (lambda t: t.replace("controllers: {}", "controllers: {arrive_radius: 0.02}"), "controllers.arrive_radius",
     "below 0.05 m"),
    (lambda t: t.replace("controllers: {}", "controllers: {detect_ratio: 1.0}"), "controllers.detect_ratio",
     "must be below 1"),
    (lambda t: t.replace("controllers: {}", "controllers: {u_max: 0}"), "controllers.u_max", "expected a number > 0"),
    (lambda t: t.replace("controllers: {}", "controllers: {k_f: -0.15}"), "controllers.k_f", "expected a number > 0"),
])
def test_infeasible_missions_are_refused_at_compile_located(tmp_path: Path, edit, where: str, fragment: str) -> None:
    path = tmp_path / "m.yaml"
    text = edit(_paper_text())
    path.write_text(text)
    with pytest.raises(SpecError) as err:
        load_mission(path)
    msg = str(err.value)
    m = re.match(rf"{re.escape(str(path))}:(\d+):(\d+): {re.escape(where)}: ", msg)
    assert m and fragment in msg, msg
    key = where.rsplit(".", 1)[-1]
    line = text.splitlines()[int(m.group(1)) - 1]
    assert key in line or where.split(".")[0] in line, (line, msg)


def test_a_robot_override_applies_to_that_robot_only(tmp_path: Path) -> None:
    path = tmp_path / "m.yaml"
    override = "    leader: true\n    robot: {lag: 0.02, radius: 0.25}\n"
    path.write_text(_paper_text().replace("    leader: true\n", override) + "robot: {max_speed: 0.5}\n")
    m = load_mission(path)
    a, g = m.agents
    assert a.robot == RobotLimits(max_speed=0.5, lag=0.02, radius=0.25)
    assert g.robot == m.robot == RobotLimits(max_speed=0.5)


@pytest.mark.parametrize("lag", [0.0, 0.05, 0.1])
def test_a_commanded_spin_gives_the_detector_its_tone_through_the_actuator(lag: float) -> None:
    """The spin's turn rates through saturation, acceleration limit and lag: within the limits,
    the heading swings with ≥ 90 % of A, and the follower's detector (fed the lateral force the
    leader's joint makes, with sensor noise) dates the tone's end — the spinner's declared end,
    T_syn + `spin_delay` — within 20 ms."""
    limits = RobotLimits(lag=lag)
    f_syn, t_syn, dt, amp = 1.0, 3.0, 1e-3, 0.25
    assert amp <= spin_limit(f_syn, limits.max_turn_rate, limits.max_turn_accel)
    wheels = Actuator(limits, dt)
    obj = ObjectParams()
    detector = ToneDetector(f_syn, t_syn, dt, 0.2, 0.85, 0.15)
    rng = np.random.default_rng(0)
    theta, start, found, swing, rates = 0.0, 1.0, None, 0.0, []
    for k in range(int(7.0 / dt)):
        t = k * dt
        tau = t - start
        step = spin_heading(0.0, amp, f_syn, tau + dt) - spin_heading(0.0, amp, f_syn, tau)
        cmd = step / dt if 0 <= tau < t_syn else 0.0
        _, r = wheels.step(0.0, cmd)
        rates.append(r)
        theta += r * dt
        swing = max(swing, abs(theta))
        lateral = joint_torque(obj, theta) / 0.97          # the leader's joint turns with its heading
        est = detector.push(t, lateral + rng.normal(0.0, 0.1))
        found = found if found is not None or est is None else est
    rates_a = np.array(rates)
    assert np.abs(rates_a).max() <= limits.max_turn_rate + 1e-12
    assert np.abs(np.diff(rates_a)).max() / dt <= limits.max_turn_accel + 1e-9
    assert swing >= 0.9 * amp
    assert found is not None and abs(found - (start + t_syn + spin_delay(f_syn, lag))) <= 0.02


@settings(max_examples=30, deadline=None)
@given(commands=st.lists(st.tuples(st.floats(-5, 5), st.floats(-50, 50)), min_size=1, max_size=60),
       hold=st.integers(1, 400), lag=st.sampled_from([0.0, 0.02, 0.05, 0.2]))
def test_the_wheels_keep_every_limit_whatever_they_are_asked(commands, hold: int, lag: float) -> None:
    """Any command sequence (each held `hold` steps, then zero until rest): the actual velocities
    never pass the speed and turn-rate limits nor change faster than the acceleration limits, and
    a robot told to stop comes to rest exactly."""
    lim, dt = RobotLimits(lag=lag), 1e-3
    wheels = Actuator(lim, dt)
    prev = (0.0, 0.0)
    for cmd in [c for c in commands for _ in range(hold)] + [(0.0, 0.0)] * 40000:
        u, r = wheels.step(*cmd)
        assert abs(u) <= lim.max_speed and abs(r) <= lim.max_turn_rate
        assert abs(u - prev[0]) <= lim.max_accel * dt * (1 + 1e-9) + 1e-15
        assert abs(r - prev[1]) <= lim.max_turn_accel * dt * (1 + 1e-9) + 1e-15
        prev = (u, r)
    assert prev == (0.0, 0.0)
