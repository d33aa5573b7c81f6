"""The plant: eqs. (5) and corrected (6) against finite differences, exact unicycle step, springs."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hypothesis import example, given, settings
from hypothesis import strategies as st

from ltlcraft.mission.model import Noise, ObjectParams, RobotLimits
from ltlcraft.sim.actuator import Actuator
from ltlcraft.sim import physics as ph

OBJ = ObjectParams()


def _configs(n: int, seed: int):
    """Random leader/follower configurations near the carrying pose, in both mount conventions."""
    rng = np.random.default_rng(seed)
    for k in range(n):
        beta_l, beta_f = (math.pi, 0.0) if k % 2 == 0 else (0.0, math.pi)
        fx, fy, ft = rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-math.pi, math.pi)
        length = rng.uniform(0.9, 0.99)
        rod = ft + beta_f + rng.uniform(-0.6, 0.6)                 # φ_f within ±0.6 rad
        lx, ly = fx + length * math.cos(rod), fy + length * math.sin(rod)
        lt = rod - beta_l - math.pi + rng.uniform(-1.2, 1.2)        # φ_l within ±1.2 rad
        yield (lx, ly, lt), beta_l, (fx, fy, ft), beta_f, rng.uniform(-0.3, 0.3, size=4)


def _state(leader, beta_l, follower, beta_f):
    g = ph.geometry(leader, beta_l, follower, beta_f)
    return g, ph.axial_force(OBJ, g.length), ph.joint_torque(OBJ, g.phi_f)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_force_and_torque_rates_match_finite_differences(seed):
    h = 1e-6
    for leader, beta_l, follower, beta_f, (u_l, r_l, u_f, r_f) in _configs(40, seed):
        g, _, _ = _state(leader, beta_l, follower, beta_f)
        ue_l, ue_f = ph.effective_speeds(u_l, beta_l, u_f, beta_f)
        ends = []
        for s in (-h, h):
            lp = ph.unicycle_step(*leader, u_l, r_l, s)
            fp = ph.unicycle_step(*follower, u_f, r_f, s)
            ends.append(_state(lp, beta_l, fp, beta_f))
        (_, f0, t0), (_, f1, t1) = ends
        assert (f1 - f0) / (2 * h) == pytest.approx(ph.force_rate(OBJ, g, ue_l, ue_f), rel=1e-5, abs=1e-5)
        assert (t1 - t0) / (2 * h) == pytest.approx(ph.torque_rate(OBJ, g, ue_l, ue_f, r_f), rel=1e-5, abs=1e-5)


def test_plant_geometry_is_eq2_in_the_mount_angle_convention():
    """The simulated plant's ψ, F and T are the φ_l, φ_f, F, T that eqs. (5)–(6) are about."""
    for leader, beta_l, follower, beta_f, _ in _configs(40, 5):
        plant = ph.Plant(OBJ, (leader, follower), 1e-3)
        assert plant.betas == (beta_l, beta_f)
        g, force, torque = _state(leader, beta_l, follower, beta_f)
        st = plant.read()
        assert (st.length, st.force, st.tq1) == pytest.approx((g.length, force, torque), abs=1e-12)
        assert (-st.psi0, st.psi1) == pytest.approx((g.phi_l, g.phi_f), abs=1e-12)


def test_printed_eq6_with_cos_phi_l_is_wrong():
    """The paper prints u_l cos φ_l in (6); the simulated geometry follows sin φ_l."""
    worst = 0.0
    for leader, beta_l, follower, beta_f, (u_l, _, u_f, r_f) in _configs(40, 7):
        g, _, _ = _state(leader, beta_l, follower, beta_f)
        ue_l, ue_f = ph.effective_speeds(u_l, beta_l, u_f, beta_f)
        printed = ph.joint_torque_slope(OBJ, g.phi_f) * (-r_f + (ue_l * math.cos(g.phi_l) + ue_f * math.sin(g.phi_f)) / g.length)
        worst = max(worst, abs(printed - ph.torque_rate(OBJ, g, ue_l, ue_f, r_f)))
    assert worst > 0.1


def test_rod_turning_leader_does_not_change_follower_force_or_torque():
    """(5)–(6) hold no r_l: a leader spinning in place is invisible in F and T (joints at the axles)."""
    for leader, beta_l, follower, beta_f, _ in _configs(10, 4):
        _, f0, t0 = _state(leader, beta_l, follower, beta_f)
        _, f1, t1 = _state(ph.unicycle_step(*leader, 0.0, 1.3, 0.2), beta_l, follower, beta_f)
        assert (f1, t1) == pytest.approx((f0, t0), abs=1e-12)


@pytest.mark.parametrize(("u", "r"), [(0.3, 0.8), (-0.2, -1.5), (0.25, 0.0), (0.0, 1.0)])
def test_exact_unicycle_step_matches_fine_integration(u, r):
    x, y, th = 0.3, -0.2, 0.7
    n = 20000
    fx, fy, ft = x, y, th
    for _ in range(n):            # midpoint rule, error O(h²) with h = 5e-8
        mid = ft + 0.5 * r * 1e-3 / n
        fx += u * 1e-3 / n * math.cos(mid)
        fy += u * 1e-3 / n * math.sin(mid)
        ft += r * 1e-3 / n
    assert ph.unicycle_step(x, y, th, u, r, 1e-3) == pytest.approx((fx, fy, ft), abs=1e-12)


def test_spring_models_are_monotone_and_bounded():
    lengths = np.linspace(0.2, 1.2, 201)
    forces = [ph.axial_force(OBJ, v) for v in lengths]
    assert all(a > b for a, b in zip(forces, forces[1:]))
    assert all(abs(f) < OBJ.max_force for f in forces)
    assert ph.axial_force(OBJ, 0.97) == pytest.approx(7.3, abs=0.1)
    assert ph.joint_torque(OBJ, 0.0) == 0.0
    assert ph.joint_torque(OBJ, math.pi / 2) == pytest.approx(7.02, abs=0.01)
    phis = np.linspace(-3, 3, 121)
    torques = [ph.joint_torque(OBJ, p) for p in phis]
    assert all(a < b for a, b in zip(torques, torques[1:]))


def test_plant_stops_on_lost_or_crushed_contact():
    for gap, reason in ((1.0, "contact_lost"), (1.02, "contact_lost"), (0.5, "crushed")):
        plant = ph.Plant(OBJ, ((gap, 0.0, math.pi), (0.0, 0.0, 0.0)), 1e-3)
        with pytest.raises(ph.ContactLost) as info:
            plant.read()
        assert info.value.reason == reason
    ok = ph.Plant(OBJ, ((0.97, 0.0, 0.0), (0.0, 0.0, 0.0)), 1e-3).read()
    assert 0 < ok.force < OBJ.max_force


def test_mount_angles_and_lateral_force_from_moment_balance():
    plant = ph.Plant(OBJ, ((0.97, 0.0, 0.0), (0.0, 0.0, 0.0)), 1e-3)
    assert plant.betas == (math.pi, 0.0)                         # front robot π, rear robot 0
    plant.place(0, (0.97, 0.0, 0.25))                             # front robot turned in place
    rd = plant.read()
    assert (rd.psi0, rd.psi1) == pytest.approx((-0.25, 0.0))
    assert rd.lateral == pytest.approx((ph.joint_torque(OBJ, -0.25) + 0.0) / 0.97)


def test_deflection_is_continuous_past_half_a_turn():
    """A robot that turns a full circle in place winds its joint spring by 2π (no wrap jump)."""
    instant = RobotLimits(max_turn_accel=1e3, lag=0.0)        # wheels that turn at once at 1 rad/s
    plant = ph.Plant(OBJ, ((0.97, 0.0, 0.0), (0.0, 0.0, 0.0)), 1e-2, (instant, instant))
    psis = []
    for _ in range(700):
        plant.advance(0.0, 1.0, 0.0, 0.0)
        psis.append(plant.read().psi0)
    assert max(abs(b - a) for a, b in zip(psis, psis[1:])) < 0.011
    assert psis[-1] == pytest.approx(-7.0, abs=1e-9)


_SPEEDS = st.floats(-1.0, 1.0) | st.sampled_from([0.0, -0.0, 1e-10, -1e-10, 5.0])
_RATES = st.floats(-3.0, 3.0) | st.sampled_from([0.0, -0.0, 1e-10, -1e-10, 20.0])


@settings(max_examples=40, deadline=None)
@given(commands=st.lists(st.tuples(_SPEEDS, _RATES, _SPEEDS, _RATES, st.integers(1, 80)), min_size=1, max_size=12),
       lags=st.tuples(st.sampled_from([0.0, 0.02, 0.05]), st.sampled_from([0.0, 0.05, 0.2])),
       headings=st.tuples(st.floats(-4.0, 4.0) | st.just(0.0), st.floats(-4.0, 4.0) | st.just(-0.0)))
@example(commands=[(0.3, 0.0, -0.2, 0.0, 50), (0.5, 1e-10, 0.1, -1e-10, 50)], lags=(0.02, 0.05),   # straight lines
         headings=(0.7, -2.0))
def test_the_plants_inlined_wheels_and_steps_are_actuator_step_and_unicycle_step_bit_for_bit(
        commands, lags: tuple[float, float], headings: tuple[float, float]) -> None:
    """`Plant` inlines `Actuator.step` and `unicycle_step` (with sin and cos of the heading kept
    between steps): any command sequence, each held a while and ending at rest, gives exactly
    the poses and actual velocities of the reference path, every step."""
    dt = 1e-3
    robots = (RobotLimits(lag=lags[0]), RobotLimits(max_speed=0.4, max_turn_rate=1.0, lag=lags[1]))
    # Coordinates from 0, so that a step's last bit shows; 2 m apart, each drives < 1 m, and a
    # 20 m rod that takes any force: the contact never fails.
    poses = [(0.0, 0.0, headings[0]), (0.0, -2.0, headings[1])]
    plant = ph.Plant(ObjectParams(length=20.0, max_force=1e6), (poses[0], poses[1]), dt, robots)
    wheels = [Actuator(r, dt) for r in robots]
    plant.read()
    for u0, r0, u1, r1, hold in [*commands, (0.0, 0.0, 0.0, 0.0, 400)]:
        for _ in range(hold):
            st_ = plant.advance(u0, r0, u1, r1)
            velocities = [w.step(u, r) for w, (u, r) in zip(wheels, ((u0, r0), (u1, r1)), strict=True)]
            poses = [ph.unicycle_step(*pose, *v, dt) for pose, v in zip(poses, velocities, strict=True)]
            assert (st_.x0, st_.y0, st_.th0, st_.x1, st_.y1, st_.th1) == (*poses[0], *poses[1])
            assert (st_.u0, st_.r0, st_.u1, st_.r1) == (*velocities[0], *velocities[1])
            assert [math.copysign(1.0, v) for v in (*poses[0], *poses[1])] == [
                math.copysign(1.0, v) for v in (st_.x0, st_.y0, st_.th0, st_.x1, st_.y1, st_.th1)]


def test_the_clock_yields_the_states_fields_in_order():
    """`Plant.ticks` yields plain tuples (the loop's fast path); `read` and `advance` wrap the same
    values as a `State`: a plant driven through each gives the same values, field for field."""
    poses = ((0.97, 0.0, 0.1), (0.0, 0.02, -0.05))
    fast, named = (ph.Plant(OBJ, poses, 1e-3, (RobotLimits(lag=0.05), RobotLimits())) for _ in range(2))
    assert type(next(fast.ticks)) is tuple and named.read() is named.read()
    for k in range(300):
        cmd = (0.2 * math.sin(k / 40), 0.5 * math.cos(k / 30), -0.1, 0.3 if k < 150 else 0.0)
        values, state = fast.ticks.send(cmd), named.advance(*cmd)
        assert type(values) is tuple and type(state) is ph.State
        assert values == tuple(state) and len(values) == len(ph.State._fields)


def test_noise_is_seeded_and_has_the_requested_spread():
    noise = Noise(force=0.1, torque=0.01, lateral=0.2)
    runs = []
    for seeds in ((5, 6), (5, 6), (5, 7)):
        src = ph.NoiseSource([np.random.default_rng(s) for s in seeds], noise)
        runs.append([src.draw() for _ in range(3)])
    assert runs[0] == runs[1]
    assert [d[:3] for d in runs[0]] == [d[:3] for d in runs[2]]      # robot 0's sensor: its own stream
    assert [d[3:] for d in runs[0]] != [d[3:] for d in runs[2]]
    src = ph.NoiseSource([np.random.default_rng(5), np.random.default_rng(6)], noise,
                         biases=[(0.3, 0.0, 0.0), (0.0, 0.0, -0.1)])
    z = np.array([src.draw() for _ in range(3 * ph.NOISE_BLOCK // 2)])
    assert z.mean(axis=0) == pytest.approx((0.3, 0.0, 0.0, 0.0, 0.0, -0.1), abs=0.01)
    assert z.std(axis=0) == pytest.approx((0.1, 0.01, 0.2) * 2, rel=0.05)
