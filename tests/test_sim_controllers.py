"""Leader steering, follower PPC, tone detector and claim detector, each on its own."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ltlcraft.mission.model import Gains, ObjectParams, RobotLimits
from ltlcraft.sim.follower import PPC
from ltlcraft.sim.leader import CONTROL_PERIOD, Driver, JointBarrier, joint_angle, rod_length
from ltlcraft.sim.physics import axial_force, joint_torque
from ltlcraft.sim.racing import TIE_OFFSET, ClaimDetector, claim_time, criterion
from ltlcraft.sim.sync import ToneDetector

G = Gains()
DT = 1e-3


@pytest.mark.parametrize("phi", [-1.4, -0.6, -1e-3, 0.0, 0.2, 1.0, 1.5])
def test_own_sensor_estimates_invert_the_spring_models(phi):
    obj = ObjectParams()
    assert joint_angle(obj, joint_torque(obj, phi)) == pytest.approx(phi, abs=1e-12)
    for length in (0.9, 0.97, 0.999):
        assert rod_length(obj, axial_force(obj, length)) == pytest.approx(length, abs=1e-12)


@pytest.mark.parametrize("ue", [-0.3, 0.0, 0.3])
def test_joint_barrier_holds_the_joint_against_any_turn_command(ue):
    """φ̇ = r − ue sin φ / L under adversarial r (bang-bang towards the limit): |φ| never passes the bound."""
    barrier = JointBarrier(0.9, 3.0)
    rng = np.random.default_rng(1)
    phi, length = 0.0, 0.97
    worst = 0.0
    for k in range(20000):
        want = 5.0 * (1 if (k // 3000) % 2 == 0 else -1) + rng.normal()
        r = barrier.clip(want, ue, phi, length)
        phi += (r - ue * math.sin(phi) / length) * DT
        worst = max(worst, abs(phi))
    assert worst <= 0.9 + 1e-9
    assert worst > 0.85                                       # and it does let the joint use its range


def test_ppc_is_eq9_and_its_funnel_decays_exponentially():
    ppc = PPC(G, DT)
    ppc.start(8.0, 0.3, G.rho_f0, G.rho_tau0)
    ppc._a = 1.0                                            # no filter: compare the bare law
    for k in range(1, 2000):
        rho_f, rho_tau = ppc.rho_f, ppc.rho_tau
        f, tq = 8.0 + 0.5 * math.sin(k / 50), 0.3 * math.cos(k / 70)
        u, r = ppc.command(f, tq)
        e_f = f - G.f_d - rho_f / 2
        u9 = -G.k_f * math.log((1 + 2 * e_f / rho_f) / (1 - 2 * e_f / rho_f))
        r9 = G.k_tau * math.log((1 + tq / rho_tau) / (1 - tq / rho_tau))
        assert u == pytest.approx(max(-G.uf_max, min(G.uf_max, u9)), abs=1e-12)
        assert r == pytest.approx(max(-G.rf_max, min(G.rf_max, r9)), abs=1e-12)
    t = 1999 * DT
    assert ppc.rho_f == pytest.approx((G.rho_f0 - G.rho_f_inf) * math.exp(-G.funnel_rate * t) + G.rho_f_inf)
    assert ppc.violations == 0


def test_ppc_counts_violations_and_keeps_outputs_bounded():
    ppc = PPC(G, DT)
    ppc.start(7.0, 0.0, G.rho_f0, G.rho_tau0)
    for _ in range(50):
        u, r = ppc.command(4.0, 5.0)                        # F ≤ F_d and |T| > ρ_τ: outside both funnels
        assert math.isfinite(u) and abs(u) <= G.uf_max and abs(r) <= G.rf_max
    assert ppc.violations > 0 and ppc.xi_max >= 1.0


def test_warm_start_fits_the_error_and_never_shrinks_the_funnel():
    ppc = PPC(G, DT)
    g = dataclasses.replace(G, rho_f_inf=3.0, rho_tau_inf=0.2)   # funnels narrow enough to be widened
    ppc = PPC(g, DT)
    ppc.warm_start(g.f_d + 4.0, -0.4)
    assert ppc.rho_f == pytest.approx(5.0) and ppc.rho_tau == pytest.approx(0.5)
    ppc.warm_start(g.f_d + 0.5, 0.01)
    assert ppc.rho_f == pytest.approx(5.0) and ppc.rho_tau == pytest.approx(0.5)


def _c_ml_paper(f: np.ndarray, omega: float) -> float:
    """C_ML(ω) as printed in the paper, window-relative i = 0..N-1."""
    i = np.arange(len(f))
    c, s = np.cos(i * omega), np.sin(i * omega)
    big_i, q = f @ c, f @ s
    a11, a12, a22 = c @ c, s @ c, s @ s
    return (a22 * big_i ** 2 - 2 * a12 * big_i * q + a11 * q ** 2) / (a11 * a22 - a12 ** 2)


def test_sliding_index_equals_the_paper_formula_on_the_window():
    det = ToneDetector(1.0, 3.0, DT, G.detect_a_min, G.detect_ratio, G.detect_confirm)
    rng = np.random.default_rng(3)
    blocks = rng.normal(0.3, 1.0, 9 * det.n)                # crosses the exact refresh at 8N
    omega = 2 * math.pi * 1.0 / det.rate
    for k, f in enumerate(blocks):
        det._update(k * 0.01, float(f))
        if k + 1 >= det.n and k % 97 == 0:
            assert det.c == pytest.approx(_c_ml_paper(blocks[k + 1 - det.n:k + 1], omega), rel=1e-9)


def _tone_run(amplitude: float, sigma: float, seed: int, drift: float = 0.0) -> list[float]:
    """Feed 1 kHz samples: noise, a spin tone over [5, 8] s, noise again; return the estimates."""
    det = ToneDetector(1.0, 3.0, DT, G.detect_a_min, G.detect_ratio, G.detect_confirm)
    rng = np.random.default_rng(seed)
    found = []
    for k in range(12000):
        t = k * DT
        v = sigma * rng.standard_normal() + drift * t
        if 5.0 <= t < 8.0:
            v += amplitude * math.sin(2 * math.pi * (t - 5.0))
        est = det.push(t, v)
        if est is not None:
            found.append(est)
    return found


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_tone_end_is_found_within_20_ms(seed):
    found = _tone_run(0.5, 0.1, seed)
    assert len(found) == 1 and abs(found[0] - 8.0) < 0.02


@pytest.mark.parametrize("drift", [0.0, 0.5])
def test_noise_and_drift_alone_never_look_like_a_spin(drift):
    assert _tone_run(0.0, 0.1, 11, drift) == []


def _claim_run(ramp_start: float, slope: float, arm: float, seed: int = 0) -> float | None:
    det = ClaimDetector(DT, (G.claim_force, G.claim_torque, G.claim_lateral), G.claim_hold)
    det.reset(arm)
    rng = np.random.default_rng(seed)
    for k in range(8000):
        t = k * DT
        f = 6.5 + 0.1 * rng.standard_normal() + (slope * (t - ramp_start) if t > ramp_start else 0.0)
        if det.push(t, f, 0.01 * rng.standard_normal(), 0.1 * rng.standard_normal()):
            return t
    return None


def test_claim_is_felt_quickly_and_not_from_noise_or_before_arming():
    felt = _claim_run(4.0, -75.0, arm=1.3)
    assert felt is not None and 4.0 < felt < 4.2
    assert _claim_run(math.inf, 0.0, arm=1.3, seed=4) is None
    assert _claim_run(0.5, -75.0, arm=math.inf) is None


def test_claim_slots_offset_and_tie_rule():
    c = criterion(2.0, 2.4, 1.4, 1)
    assert c == pytest.approx(5.2)
    assert claim_time(10.0, c, 1.5, 1.0, led_last=False) == pytest.approx(17.5)
    assert claim_time(10.0, c, 1.5, 1.0, led_last=True) == pytest.approx(17.5 + TIE_OFFSET)
    # Within one slot the agent that did not lead last claims first, whatever the exact C.
    assert claim_time(0.0, 5.9, 1.5, 1.0, False) < claim_time(0.0, 5.1, 1.5, 1.0, True)
    # A slot apart, the smaller criterion wins even against the offset.
    assert claim_time(0.0, 4.9, 1.5, 1.0, True) < claim_time(0.0, 5.9, 1.5, 1.0, False)


def _pulling_driver(speed: float, force: float) -> Driver:
    """A leader with the paper's gains and limits driving at `speed`, its F filtered from `force`."""
    drive = Driver(G, RobotLimits(), 0.2, ObjectParams(), 0.0, ((0.0, 0.0), (5.0, 5.0)), DT)
    drive._v = speed
    drive.filter(force, 0.0)
    return drive


def _feel(drive: Driver, start: float, rate: float, seconds: float) -> None:
    """Feed the driver its own F changing at `rate` (N/s) from `start` for `seconds`, advancing its
    filter every step and its dF/dt every control period, as `Driver.command` does."""
    every = round(CONTROL_PERIOD / DT)
    for k in range(round(seconds / DT)):
        drive.filter(start + rate * k * DT, 0.0)
        if k % every == 0:
            drive._slope(k * DT)


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_force_guard_brakes_for_where_f_is_going_not_only_where_it_is(direction):
    """Issue 14, combined run 571: the follower, blind for 0.1 s, fell behind a leader accelerating
    to 0.24 m/s; F fell at ~25 N/s, and a guard on F alone kept full speed until F was 1.4 N from the
    edge, then stopped in 0.3 s (lag and acceleration limit) while F went on falling, through the
    edge; a growing stop-go cycle followed until the object fell. Now the leader brakes while F is
    still 4 N from the edge when it moves towards it that fast, and keeps full speed when F holds."""
    low, high = G.f_d, G.f_d + G.rho_f_inf
    start = low + 4.0 if direction > 0 else high - 4.0            # 4 N from the edge its motion nears
    toward = -25.0 * direction                                     # N/s, towards that edge

    def guard(speed: float, rate: float) -> float:
        """The guard's share after F came to `start` at `rate` for 0.1 s."""
        drive = _pulling_driver(speed, start - rate * 0.1)
        _feel(drive, start - rate * 0.1, rate, 0.1)
        return drive.force_guard(direction)

    assert guard(0.24, 0.0) == 1.0         # F holds: the follower keeps pace, full speed
    assert guard(0.24, toward) == 0.0      # F heads for the edge fast: stop now
    assert guard(0.24, -toward) == 1.0     # F moves away from the edge: no brake
    assert guard(0.02, toward) > 0.0       # a slow leader stops in time: it brakes later


def test_a_coast_repeats_the_recent_average_of_fresh_commands_not_the_last_noisy_one() -> None:
    """Fresh torque readings of pure noise (±0.05 N·m, alternating each step) make the law's last
    turn command large, but their recent average is ~0: a coast on stale data repeats the average,
    so a follower standing still keeps standing still instead of turning on one noisy sample."""
    g = Gains()
    ppc = PPC(g, 0.001)
    centre = g.f_d + g.rho_f_inf / 2.0
    ppc.start(centre, 0.0, g.rho_f_inf, g.rho_tau_inf)
    last = (0.0, 0.0)
    for k in range(400):
        last = ppc.command(centre, 0.05 if k % 20 < 10 else -0.05)
    u, r = ppc.coast(0.05)
    assert abs(last[1]) > 0.1                  # the last single command is noise-driven
    assert abs(r) < 0.25 * abs(last[1])       # the coast repeats far less of it
    assert abs(u) < 1e-9                       # no force error: no speed either
