"""The compiled leader driving (`ltlcraft.sim.fast.drive`) gives the reference Driver's bits: every
command (or None), every state field after every call, every planned run and the route, through
whole legs of the co-simulation (via-points among obstacles, stale readings) and of a kinematic
trailer loop that forces what the missions rarely do (nudges, failed plans and their retries,
leaving the path, paths that end short, a takeover from a reference state mid-leg)."""
from __future__ import annotations

import math
from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from test_stuck import room

from ltlcraft.mission.model import Mission, Obstacle
from ltlcraft.mission.plan import Plan
from ltlcraft.mission.product import synthesize
from ltlcraft.mission.spec import load_mission
from ltlcraft.sim import agent as agent_module
from ltlcraft.sim import leader
from ltlcraft.sim.faults import Dropout, resolve
from ltlcraft.sim.leader import Driver, JointBarrier
from ltlcraft.sim.world import simulate
from ltlcraft.trace.write import TraceWriter

numba = pytest.importorskip("numba")

from ltlcraft.sim.fast import drive as k  # noqa: E402  (after the skip: the kernels need numba)
from ltlcraft.sim.fast import spring  # noqa: E402
from ltlcraft.sim.fast.pymath import pmax, pmin  # noqa: E402

SPECS = Path(__file__).resolve().parents[1] / "specs"


def same(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal values, NaN equal to NaN."""
    return a.shape == b.shape and bool(np.all((a == b) | (np.isnan(a) & np.isnan(b))))


def cause(st: k.DriveState) -> str:
    """Why a step asks for a plan: a via-point passed, no manoeuvre yet (a retry), off the path,
    or at the end of the path short of the goal."""
    s = st.s
    if s[k.SITE] == k.VIA:
        return "via"
    if s[k.N_RUNS] == 0:
        return "retry"
    left = st.paths[5, st.offsets[int(s[k.RUN])] + int(s[k.SAMPLE])]
    return "path_end" if left <= leader.CUSP_LEFT else "off_path"


class Twin(Driver):
    """The reference Driver with the kernels driven beside it on the same calls: each output and
    the whole state are compared after every call (the kernels' loop written out, so that each
    plan a step asks for is counted by where it resumes)."""

    __slots__ = ("plans", "planning", "runs_seen", "st", "stats")

    def __init__(self, *args: object) -> None:
        super().__init__(*args)  # type: ignore[arg-type]
        self.st = k.drive_state(self)
        self.planning = k.drive_planning(self)
        self.stats: Counter[str] = Counter()
        self.runs_seen: object = None
        self.check()

    def begin(self, t: float, x: float, y: float, theta: float, force: float, torque: float,
              goal: tuple[float, float]) -> None:
        super().begin(t, x, y, theta, force, torque, goal)
        self.st = k.drive_begin(self.st, self.planning, t, x, y, theta, force, torque, goal)
        self.stats["begin"] += 1
        self.stats["nudge"] += self._nudge is not None
        self.stats["failed"] += self._fails > 0
        self.check()

    def command(self, t: float, x: float, y: float, theta: float, force: float, torque: float,
                stale: bool = False) -> tuple[float, float] | None:
        ref = super().command(t, x, y, theta, force, torque, stale)
        st = self.st
        status, u, r = k.drive_command(st.s, st.paths, st.offsets, st.route, t, x, y, theta, force, torque, stale)
        while status == k.PLAN:
            self.stats[cause(st)] += 1
            st = self.st = k.drive_plan(st, self.planning, t)
            self.stats["failed"] += st.s[k.FAILS] > 0
            status, u, r = k.drive_resume(st.s, st.paths, st.offsets, st.route, t, x, y, theta)
        self.stats["steps"] += 1
        self.stats["stale"] += stale
        if ref is None:
            assert status == k.ARRIVED, (t, status, u, r)
            self.stats["arrived"] += 1
        else:
            assert status == k.OK and (u, r) == ref, (t, status, u, r, ref)
        self.check()
        return ref

    def check(self) -> None:
        """The kernels' state equals this Driver's: scalars, route and the planned runs."""
        want, got = k.drive_scalars(self), self.st.s.copy()
        got[k.SCRATCH] = want[k.SCRATCH]
        assert same(want, got), [(i, want[i], got[i]) for i in range(k.SIZE) if not same(want[i:i + 1], got[i:i + 1])]
        assert k.drive_planned(self.st.s) == self.planned and k.drive_stuck(self.st.s) == self.stuck
        n = len(self._route)
        assert same(self.st.route[:n], np.array(self._route, dtype=float).reshape(n, 2))
        if self._runs is not self.runs_seen:               # a new plan: its runs, sample by sample
            self.runs_seen = self._runs
            offsets = self.st.offsets
            for i, run in enumerate(self._runs):
                assert same(self.st.paths[:, offsets[i]:offsets[i + 1]], np.array(run))


def run_twins(monkeypatch: pytest.MonkeyPatch, tmp_path: Path, mission: Mission, duration: float,
              faults: tuple = (), plans: dict[str, Plan] | None = None) -> list[Twin]:
    """The reference co-simulation (of `plans`, else the mission's own) with each agent's Driver a
    `Twin`; the twins."""
    made: list[Twin] = []

    class Made(Twin):
        __slots__ = ()

        def __init__(self, *args: object) -> None:
            super().__init__(*args)
            made.append(self)

    monkeypatch.setattr(agent_module, "Driver", Made)
    plans = synthesize(mission) if plans is None else plans
    with TraceWriter(tmp_path / "trace.jsonl", {}) as writer:
        outcome = simulate(mission, plans, writer, seed=0, cycles=1, duration=duration, faults=faults)
        writer.close(outcome.reason)
    return made


def total(twins: list[Twin]) -> Counter[str]:
    return sum((t.stats for t in twins), Counter())


@pytest.mark.slow
@pytest.mark.parametrize(("spec", "duration"), [("paper.yaml", 100.0), ("office.yaml", 120.0)])
def test_whole_legs_of_a_mission_drive_as_the_reference(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                                        spec: str, duration: float) -> None:
    twins = run_twins(monkeypatch, tmp_path, load_mission(SPECS / spec), duration)
    seen = total(twins)
    assert seen["begin"] >= 2 and seen["arrived"] >= 2 and seen["steps"] > 20_000, seen
    mission = load_mission(SPECS / spec)
    if mission.obstacles:                                  # a via-point passed re-plans mid-step
        assert seen["via"] >= 1, seen


@pytest.mark.slow
def test_stale_readings_are_held_out_as_the_reference_holds_them(monkeypatch: pytest.MonkeyPatch,
                                                                 tmp_path: Path) -> None:
    mission = load_mission(SPECS / "paper.yaml")
    names = [a.name for a in mission.agents]
    faults = resolve([Dropout(name, rate=3.0, length=0.1) for name in names], names, 5)
    seen = total(run_twins(monkeypatch, tmp_path, mission, 40.0, faults))
    assert seen["stale"] > 500 and seen["steps"] > 10_000, seen


@pytest.mark.slow
def test_a_leader_with_no_manoeuvre_retries_as_the_reference(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    # test_stuck's room: A's only target 0.1 m from a post that compile would refuse
    text = room("  P2: {center: [4.0, 1.5], radius: 0.15}\n  P3: {center: [1.0, 0.8], radius: 0.15}\n",
                "{P2: [a2]}", "GF a2", 2.4)
    (tmp_path / "m.yaml").write_text(text, encoding="utf-8")
    valid = load_mission(tmp_path / "m.yaml")
    mission = replace(valid, obstacles=(Obstacle("post", ((4.0, 1.8),), 0.2),))
    seen = total(run_twins(monkeypatch, tmp_path, mission, 8.0, plans=synthesize(valid)))
    assert seen["retry"] >= 2 and seen["failed"] >= 3, seen


def trailer_leader(mission: Mission) -> Twin:
    """A Twin for the first agent of `mission` leading from in front (β = π), no roadmap."""
    a, b = mission.agents
    return Twin(mission.controllers, a.robot, b.robot.radius, mission.object, math.pi,
                mission.workspace.bounds, mission.simulation.dt, None)


def torque_of(mission: Mission, phi: float) -> float:
    """The torque the leader senses at joint angle φ (T(−φ) of the object's cubic spring)."""
    o = mission.object
    return o.torsion * -phi * (1.0 + o.kappa * phi * phi)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_kinematic_trailer_loop_drives_as_the_reference(seed: int) -> None:
    """The leader pulls or pushes a passive trailer (the follower's point) with noisy F and T,
    kicks of the rod angle that throw it off its path, stale bursts, goals at the leader (a
    nudge), beyond the arena (no manoeuvre: the backed-off retries) and anywhere; once a leg the
    kernels take over from the reference's state (`drive_state`)."""
    rng = np.random.default_rng(seed)
    mission = load_mission(SPECS / "paper.yaml")
    d = trailer_leader(mission)
    dt, f_d, rod = mission.simulation.dt, mission.controllers.f_d, mission.object.length - 0.05
    (x0, y0), (x1, y1) = mission.workspace.bounds
    x, y, theta, th_rod = 0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.0, 0.0
    t = 0.0
    stale_until = -1.0
    for leg in range(6):
        kind = leg % 3
        if kind == 0:
            a = float(rng.uniform(-math.pi, math.pi))                   # at the goal: a nudge
            goal = (x + 0.05 * math.cos(a), y + 0.05 * math.sin(a))
        elif kind == 1 and leg < 3:
            goal = (x1 + 3.0, y1 + 3.0)                                 # outside: no manoeuvre
        else:
            goal = (float(rng.uniform(x0 + 1.0, x1 - 1.0)), float(rng.uniform(y0 + 1.0, y1 - 1.0)))
        d.begin(t, x, y, theta, f_d, torque_of(mission, 0.0), goal)
        takeover = int(rng.integers(100, 3000))
        for step in range(int((8.0 if kind == 1 and leg < 3 else 25.0) / dt)):
            if step == takeover:                                        # the kernels go on from here
                d.st = k.drive_state(d)
                d.check()
            phi = math.remainder(theta + math.pi + math.pi - th_rod, 2.0 * math.pi)
            if rng.random() < 2e-3:
                stale_until = t + float(rng.uniform(0.005, 0.1))
            force = f_d + 0.3 * float(rng.standard_normal())
            torque = torque_of(mission, phi) + 0.02 * float(rng.standard_normal())
            cmd = d.command(t, x, y, theta, force, torque, t < stale_until)
            if cmd is None:
                break
            u, r = cmd
            vx, vy = u * math.cos(theta), u * math.sin(theta)
            x, y, theta = x + vx * dt, y + vy * dt, theta + r * dt
            th_rod += (-vx * math.sin(th_rod) + vy * math.cos(th_rod)) / rod * dt
            if rng.random() < 2e-4:
                th_rod += float(rng.choice([-0.8, 0.8]))               # knocked off the path
            t += dt
    seen = d.stats
    assert seen["nudge"] >= 1 and seen["failed"] >= 2 and seen["retry"] >= 1 and seen["off_path"] >= 1, seen
    assert seen["stale"] > 100, seen


def test_the_estimates_and_the_barrier_are_the_reference_functions() -> None:
    rng = np.random.default_rng(3)
    mission = load_mission(SPECS / "paper.yaml")
    for kappa in (0.0, 0.5, 2.0):
        obj = replace(mission.object, kappa=kappa)
        for _ in range(3000):
            torque = float(rng.standard_normal() * 10.0 ** rng.uniform(-6, 1))
            force = float(rng.uniform(-2.0, 2.0) * obj.max_force)
            assert spring.joint_angle(obj.kappa, obj.torsion, torque) == leader.joint_angle(obj, torque)
            assert spring.rod_length(obj.length, obj.max_force, obj.stiffness, force) == leader.rod_length(obj, force)
            assert spring.axial_slope(obj.max_force, obj.stiffness, force) == leader.axial_slope(obj, force)
    assert math.isnan(spring.joint_angle(0.5, 2.0, math.nan)) and math.isnan(leader.joint_angle(mission.object, math.nan))
    assert spring.rod_length(1.0, 30.0, 250.0, math.nan) == leader.rod_length(mission.object, math.nan)
    for _ in range(3000):
        bound, rate, r, ue, phi, length = (float(v) for v in rng.uniform([0.1, 0.5, -3, -1, -1.2, 0.5],
                                                                          [1.0, 5.0, 3, 1, 1.2, 1.5]))
        assert k.barrier_clip(bound, rate, r, ue, phi, length) == JointBarrier(bound, rate).clip(r, ue, phi, length)


def test_python_min_and_max_keep_pythons_nan_order() -> None:
    for a, b in ((1.0, math.nan), (math.nan, 1.0), (1.0, 2.0), (2.0, 1.0), (0.0, -0.0), (-0.0, 0.0)):
        assert same(np.array([pmin(a, b), pmax(a, b)]), np.array([min(a, b), max(a, b)]))
        assert math.copysign(1.0, pmin(a, b)) == math.copysign(1.0, min(a, b))


def test_the_nearest_sample_compares_squares_as_cpython_computes_them() -> None:
    """CPython's `d ** 2` is libm's pow(d, 2.0), which is not always d * d: a run whose first two
    samples lie where the two disagree on which is nearer the rear point walks as the reference."""
    mission = load_mission(SPECS / "paper.yaml")
    d = trailer_leader(mission)
    x, y, theta = 4.0, 3.0, 0.0
    d.begin(0.0, x, y, theta, mission.controllers.f_d, torque_of(mission, 0.05), (8.0, 6.0))
    rx, ry, rth = d.rear(x, y, theta, *d.sense())
    unit = math.ulp(rx)
    assert math.ulp(ry) == unit                 # offsets of whole units from the rear point are exact
    rng = np.random.default_rng(0)
    for _ in range(100_000):                    # a² + b² = c² + d² in two ways: (pr ∓ qs, ps ± qr)
        p, q, r, s = (int(v) for v in rng.integers(1 << 13, 1 << 14, 4))
        xs = [rx + (p * r - q * s) * unit, rx + (p * r + q * s) * unit]
        ys = [ry + (p * s + q * r) * unit, ry + (p * s - q * r) * unit]
        dx, dy = [v - rx for v in xs], [v - ry for v in ys]
        by_pow = dx[1] ** 2 + dy[1] ** 2 >= dx[0] ** 2 + dy[0] ** 2
        if by_pow != (dx[1] * dx[1] + dy[1] * dy[1] >= dx[0] * dx[0] + dy[0] * dy[0]):
            break
    else:
        pytest.fail("no pair of samples where pow and the product disagree")
    d._runs = [(xs, ys, [rth, rth], [0.0, 0.0], [1.0, 1.0], [0.5, 0.49])]
    d._run = d._i = 0
    d.st = k.drive_state(d)
    d.command(0.0, x, y, theta, 0.0, 0.0, stale=True)    # stale: the rear point stays where it was
    assert d._i == (0 if by_pow else 1) and d.st.s[k.SAMPLE] == d._i
