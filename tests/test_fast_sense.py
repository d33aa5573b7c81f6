"""The compiled sensing components (`ltlcraft.sim.fast.tone`, `.claim`, `.rival`) against the
reference `ToneDetector`, `ClaimDetector` and `RivalWatch`: the same outputs and the same state,
bit for bit, over long seeded runs with tones, noise, stale samples, resets and thresholds crossed."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ltlcraft.mission.model import Gains, ObjectParams
from ltlcraft.sim.leader import axial_slope, rod_length
from ltlcraft.sim.racing import ClaimDetector, RivalWatch, partner_torque_limit
from ltlcraft.sim.sync import REFRESH_WINDOWS, ToneDetector

numba = pytest.importorskip("numba")

from ltlcraft.sim.fast import claim as fc  # noqa: E402
from ltlcraft.sim.fast import rival as fr  # noqa: E402
from ltlcraft.sim.fast import spring  # noqa: E402
from ltlcraft.sim.fast import tone as ft  # noqa: E402
from ltlcraft.sim.fast.pymath import square  # noqa: E402

G = Gains()


def _same(a: float, b: float) -> bool:
    """Equal, NaN equal to NaN."""
    return a == b or (a != a and b != b)


def _ring(ring: np.ndarray, head: float, length: float) -> list:
    """A ring buffer's rows, oldest first."""
    n = ring.shape[0]
    return [ring[(int(head) + i) % n].tolist() for i in range(int(length))]


def test_square_is_cpythons_power_not_the_product() -> None:
    """`square` gives `x ** 2`'s bits (libm pow), also where that differs from x * x."""
    rng = np.random.default_rng(0)
    xs = (rng.standard_normal(100_000) * np.exp2(rng.integers(-40, 40, 100_000))).tolist()
    assert sum(x * x != x ** 2 for x in xs) > 10              # the sample holds inputs where they differ
    assert all(square(x) == x ** 2 for x in xs)
    for x in (0.0, -0.0, math.inf, -math.inf, math.nan, 1e154, 5e-324):
        assert _same(square(x), x ** 2)


# --- the tone detector -------------------------------------------------------------------------


def _tone_same(det: ToneDetector, s: np.ndarray, win: np.ndarray, hist: np.ndarray) -> None:
    """Every state field equal (the rings compared oldest first)."""
    ref, _, _ = ft.tone_state(det)
    for i in range(ft.SIZE):
        if i not in (ft.WHEAD, ft.HHEAD):
            assert _same(s[i], ref[i]), i
    assert _ring(win, s[ft.WHEAD], s[ft.WLEN]) == list(det._win)
    assert _ring(hist, s[ft.HHEAD], s[ft.HLEN]) == [list(h) for h in det._hist]


def _tone_inputs(rng: np.random.Generator, steps: int, dt: float, f_syn: float, t_syn: float
                 ) -> tuple[list[float], list[bool], list[bool]]:
    """Samples of a follower's lateral force: a drifting level with steps, noise of varying power,
    and spins (a tone of F_syn for T_syn, as the partner's joint gives it) every few seconds;
    stale stretches (a held reading) and rare resets."""
    t = np.arange(steps) * dt
    level = np.cumsum(rng.normal(0.0, 0.002, steps)) + np.repeat(rng.normal(0.0, 0.3, steps // 2000 + 1), 2000)[:steps]
    sigma = np.repeat(rng.uniform(0.01, 0.4, steps // 3000 + 1), 3000)[:steps]
    v = level + sigma * rng.standard_normal(steps)
    start = rng.uniform(0.5, 3.0)
    while start + t_syn < t[-1]:
        on = (t >= start) & (t < start + t_syn)
        v[on] += rng.uniform(0.15, 1.0) * np.sin(2.0 * math.pi * f_syn * (t[on] - start))
        start += t_syn + rng.uniform(0.5, 6.0)
    fresh = np.ones(steps, dtype=bool)
    for k in np.flatnonzero(rng.random(steps) < 2e-4):
        fresh[k:k + int(rng.integers(1, 300))] = False
    reset = rng.random(steps) < 3e-5
    reset[int(rng.integers(steps // 2, steps))] = True
    return v.tolist(), fresh.tolist(), reset.tolist()


@pytest.mark.parametrize(("seed", "f_syn", "t_syn", "dt"), [
    (0, 1.0, 3.0, 1e-3), (1, 1.0, 3.0, 1e-3), (2, 2.0, 1.5, 1e-3), (3, 1.0, 0.5, 2e-3), (4, 1.0, 3.0, 2.5e-3)])
def test_tone_detector_matches_reference(seed: int, f_syn: float, t_syn: float, dt: float) -> None:
    """Tones in noise, stale stretches, resets and runs past REFRESH_WINDOWS windows: the same
    estimates (None as NaN), C, share, noise and state; the kernel takes over mid-run."""
    rng = np.random.default_rng(seed)
    det = ToneDetector(f_syn, t_syn, dt, G.detect_a_min, G.detect_ratio, G.detect_confirm)
    steps = int(60.0 / dt)
    values, fresh, reset = _tone_inputs(rng, steps, dt, f_syn, t_syn)
    takeover = int(rng.integers(det.n * det.block, 3 * det.n * det.block))
    for k in range(takeover):                       # the reference alone up to a full window and more
        det.push(k * dt, values[k], fresh[k])
    s, win, hist = ft.tone_state(det)
    _tone_same(det, s, win, hist)
    found, refreshed, stale_blocks, resets = 0, 0, 0, 0
    for k in range(takeover, steps):
        t = k * dt
        if reset[k]:
            det.reset()
            ft.tone_reset(s)
            resets += 1
        est = det.push(t, values[k], fresh[k])
        got = ft.tone_push(s, win, hist, t, values[k], fresh[k])
        assert _same(got, math.nan if est is None else est), k
        assert (s[ft.C], s[ft.SHARE], s[ft.NOISE]) == (det.c, det.share, det.noise), k
        found += est is not None
        refreshed += det._m == 0 and det._k > 0 and det._k % (REFRESH_WINDOWS * det.n) == 0
        stale_blocks += not fresh[k]
        if k % 211 == 0:
            _tone_same(det, s, win, hist)
    _tone_same(det, s, win, hist)
    assert found >= 2 and refreshed >= 1 and stale_blocks > 0 and resets >= 1


def test_tone_state_takes_over_at_any_moment() -> None:
    """`tone_state` of the reference at many moments of a run with spins (mid-block, with a
    candidate peak pending, disarmed after a detection): the kernel goes on with the same bits."""
    rng = np.random.default_rng(12)
    dt = 1e-3
    det = ToneDetector(1.0, 3.0, dt, G.detect_a_min, G.detect_ratio, G.detect_confirm)
    steps = int(40.0 / dt)
    values, fresh, _ = _tone_inputs(rng, steps, dt, 1.0, 3.0)
    kinds = set()
    for k in range(steps):
        t = k * dt
        if k % 397 == 0:
            s, win, hist = ft.tone_state(det)
            kinds.add((det._cand_c > 0.0, det._armed, det._m > 0))
        est = det.push(t, values[k], fresh[k])
        got = ft.tone_push(s, win, hist, t, values[k], fresh[k])
        assert _same(got, math.nan if est is None else est), k
        if k % 397 == 396:
            _tone_same(det, s, win, hist)
    assert {(True, True, True), (False, False, True), (False, True, True)} <= kinds


def test_tone_update_matches_reference_on_raw_blocks() -> None:
    """Block averages straight into `_update` (as the sliding-index test feeds them): the same C
    and state over 20 windows, through two refreshes."""
    det = ToneDetector(1.0, 3.0, 1e-3, G.detect_a_min, G.detect_ratio, G.detect_confirm)
    s, win, hist = ft.tone_state(det)
    rng = np.random.default_rng(7)
    blocks = (rng.normal(0.3, 1.0, 20 * det.n) + np.sin(np.arange(20 * det.n) * 2 * math.pi / 100)).tolist()
    for k, f in enumerate(blocks):
        est = det._update(k * 0.01, f)
        got = ft.tone_update(s, win, hist, k * 0.01, f)
        assert _same(got, math.nan if est is None else est)
        assert s[ft.C] == det.c
    _tone_same(det, s, win, hist)


def _unlike_product(rng: np.random.Generator, scale: float) -> float:
    """A random number of about `scale` whose `x ** 2` is not `x * x` (~0.1 % of them)."""
    while True:
        for x in (scale * rng.uniform(0.5, 1.0, 4000)).tolist():
            if x ** 2 != x * x:
                return x


def test_tone_sums_keep_each_squares_bits() -> None:
    """Blocks 0, x1, 0, x2, ... with each x's square unlike x * x and |x| sweeping up and down 40
    orders (a factor 1.3 a block), so that the newest (Δf)² dominates Σ(Δf)² on the way up, the
    one leaving the window on the way down, the first one in the refresh: each square's bits show."""
    det = ToneDetector(1.0, 3.0, 1e-3, G.detect_a_min, G.detect_ratio, G.detect_confirm)
    s, win, hist = ft.tone_state(det)
    rng = np.random.default_rng(9)
    count = REFRESH_WINDOWS * det.n + 2 * det.n
    span = 40 * math.log(10)
    step = math.log(1.3)
    blocks = [0.0 if k % 2 == 0 else
              _unlike_product(rng, math.exp(abs((k * step) % (2 * span) - span) - span / 2)) for k in range(count)]
    for k, f in enumerate(blocks):
        det._update(k * 0.01, f)
        ft.tone_update(s, win, hist, k * 0.01, f)
        assert (s[ft.D2], s[ft.C], s[ft.NOISE]) == (det._d2, det.c, det.noise), k
    _tone_same(det, s, win, hist)


def test_one_ulp_in_a_tone_constant_shows() -> None:
    """The comparison is sharp: e^{−iω} one ulp off changes C within a few windows."""
    det = ToneDetector(1.0, 3.0, 1e-3, G.detect_a_min, G.detect_ratio, G.detect_confirm)
    s, win, hist = ft.tone_state(det)
    s[ft.ROT_RE] = np.nextafter(s[ft.ROT_RE], 2.0)
    rng = np.random.default_rng(8)
    differ = 0
    for k, f in enumerate(rng.normal(0.0, 1.0, 5 * det.n).tolist()):
        det._update(k * 0.01, f)
        ft.tone_update(s, win, hist, k * 0.01, f)
        differ += s[ft.C] != det.c
    assert differ > 0


# --- the claim detector ------------------------------------------------------------------------


def _claim_same(det: ClaimDetector, s: np.ndarray) -> None:
    ref = fc.claim_state(det)
    assert all(_same(a, b) for a, b in zip(s.tolist(), ref.tolist(), strict=True))
    assert fc.claim_level(s) == det.level and bool(s[fc.BUILDING]) == det.building


@pytest.mark.parametrize(("seed", "dt"), [(0, 1e-3), (1, 1e-3), (2, 2e-3), (3, 3e-3)])
def test_claim_detector_matches_reference(seed: int, dt: float) -> None:
    """Waits with noisy (F, T, lateral) readings, level steps and claim-like ramps on any channel,
    re-armed at random times (some never): the same answers, level, building and state."""
    rng = np.random.default_rng(seed)
    det = ClaimDetector(dt, (G.claim_force, G.claim_torque, G.claim_lateral), G.claim_hold)
    steps = int(60.0 / dt)
    base = np.array([6.5, 0.0, 0.0])
    noise = np.array([0.1, 0.01, 0.1])
    ramp_at, ramp, slope, arm = math.inf, 0, 0.0, math.inf
    for k in range(int(rng.integers(0, 500))):       # the reference alone before the takeover
        det.push(k * dt, 6.5, 0.0, 0.0)
    s = fc.claim_state(det)
    felt = built = 0
    for k in range(steps):
        t = k * dt
        if rng.random() < 4e-4:                       # a new wait
            arm = t + rng.uniform(0.0, 2.0) if rng.random() < 0.8 else math.inf
            det.reset(arm)
            fc.claim_reset(s, arm)
            ramp_at, ramp, slope = t + rng.uniform(0.0, 4.0), int(rng.integers(0, 3)), rng.normal(0.0, 40.0)
            base = base + rng.normal(0.0, [1.0, 0.05, 0.3])
        r = base + noise * rng.standard_normal(3)
        if t > ramp_at:
            r[ramp] += slope * (t - ramp_at) * (0.01 if ramp == 1 else 1.0)
        force, torque, lateral = r.tolist()
        got = fc.claim_push(s, t, force, torque, lateral)
        assert got == det.push(t, force, torque, lateral), k
        felt += got
        built += det.building and not got
        if k % 7 == 0:
            _claim_same(det, s)
    _claim_same(det, s)
    assert felt > 0 and built > 0


def test_one_ulp_in_a_claim_constant_shows() -> None:
    """The comparison is sharp: the fast filter's gain one ulp off changes the state."""
    det = ClaimDetector(1e-3, (G.claim_force, G.claim_torque, G.claim_lateral), G.claim_hold)
    s = fc.claim_state(det)
    s[fc.AF] = np.nextafter(s[fc.AF], 1.0)
    rng = np.random.default_rng(5)
    for k, (force, torque, lateral) in enumerate(rng.normal(0.0, 1.0, (2000, 3)).tolist()):
        det.push(k * 1e-3, force, torque, lateral)
        fc.claim_push(s, k * 1e-3, force, torque, lateral)
    with pytest.raises(AssertionError):
        _claim_same(det, s)


# --- the rival watch ---------------------------------------------------------------------------


def _rival_same(watch: RivalWatch, s: np.ndarray) -> None:
    assert all(_same(a, b) for a, b in zip(s.tolist(), fr.rival_state(watch).tolist(), strict=True))


def _watch(beta: float, dt: float) -> RivalWatch:
    limit = partner_torque_limit(G.rho_tau0, G.rho_tau_inf, G.funnel_rate, G.claim_c0)
    return RivalWatch(ObjectParams(), beta, dt, limit, (G.f_d, G.f_d + G.rho_f_inf), G.claim_hold)


@pytest.mark.parametrize(("seed", "beta", "dt"), [(0, 0.0, 1e-3), (1, math.pi, 1e-3), (2, 0.3, 2e-3)])
def test_rival_watch_matches_reference(seed: int, beta: float, dt: float) -> None:
    """Watches started at random times with random baselines (some ended early as the agent ends
    them), readings with gaps, the own pose driving towards and away from the partner, F leaving
    the funnel (beyond its clip range too) and partner torques over the limit: the same answers
    and state."""
    rng = np.random.default_rng(seed)
    watch = _watch(beta, dt)
    s = fr.rival_state(watch)                        # the NaN start of a fresh watch
    x = y = theta = 0.0
    u, force, torque, lateral = 0.0, G.f_d + 5.0, 0.0, 0.0
    alarms = pushes = 0
    for k in range(int(60.0 / dt)):
        t = k * dt
        if rng.random() < 5e-4:
            until, baseline = t + rng.uniform(0.5, 3.0), rng.normal(0.0, 0.3)
            watch.start(until, baseline)
            fr.rival_start(s, until, baseline)
        if rng.random() < 1e-3:                       # a new regime of own motion and readings
            u = rng.choice([0.0, rng.normal(0.0, 0.3)])
            force = rng.choice([G.f_d + 5.0, rng.uniform(-5.0, 40.0)])
            torque, lateral = rng.normal(0.0, 0.5), rng.normal(0.0, 1.5)
        theta += 0.01 * rng.standard_normal()
        x += u * dt * math.cos(theta)
        y += u * dt * math.sin(theta)
        if t >= watch.until or rng.random() < 0.05:   # the agent pushes fresh readings while watching
            continue
        f = force + 0.3 * rng.standard_normal()
        tq, lat = torque + 0.02 * rng.standard_normal(), lateral + 0.1 * rng.standard_normal()
        got = fr.rival_push(s, t, x, y, theta, f, tq, lat)
        assert got == watch.push(t, x, y, theta, f, tq, lat), k
        pushes += 1
        if got:
            alarms += 1
            watch.until = -math.inf
            s[fr.UNTIL] = -math.inf
        _rival_same(watch, s)
    assert alarms > 0 and pushes > 1000


def test_spring_estimates_match_the_leaders() -> None:
    """`rod_length` and `axial_slope` against `ltlcraft.sim.leader`'s, across and beyond the clip."""
    o = ObjectParams()
    for f in np.linspace(-2.0 * o.max_force, 2.0 * o.max_force, 4001).tolist() + [math.nan, math.inf, -math.inf]:
        assert _same(spring.rod_length(o.length, o.max_force, o.stiffness, f), rod_length(o, f))
        assert _same(spring.axial_slope(o.max_force, o.stiffness, f), axial_slope(o, f))


def test_one_ulp_in_a_rival_constant_shows() -> None:
    """The comparison is sharp: the low-pass gain one ulp off changes the state."""
    watch = _watch(0.0, 1e-3)
    watch.start(math.inf)
    s = fr.rival_state(watch)
    s[fr.A] = np.nextafter(s[fr.A], 1.0)
    rng = np.random.default_rng(6)
    for k, (f, tq, lat) in enumerate(rng.normal(10.0, 1.0, (2000, 3)).tolist()):
        watch.push(k * 1e-3, 0.0, 0.0, 0.0, f, tq, lat)
        fr.rival_push(s, k * 1e-3, 0.0, 0.0, 0.0, f, tq, lat)
    with pytest.raises(AssertionError):
        _rival_same(watch, s)
