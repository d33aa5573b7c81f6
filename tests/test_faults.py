"""Fault parsing, per-run resolution and the per-robot injector (no simulation)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ltlcraft.sim.faults import (
    Bias,
    Burst,
    Delay,
    Dropout,
    FaultError,
    Injector,
    Lag,
    Quantise,
    Saturation,
    describe,
    parse_fault,
    resolve,
)

AGENTS = ("A", "G")
NOISE = (0.1, 0.01, 0.1)


def injector(*faults, agent: str = "A", dt: float = 0.001) -> Injector:
    return Injector(faults, agent, dt=dt, noise=NOISE, seed=5, index=AGENTS.index(agent))


def sensed(inj: Injector, t: float, reading: tuple[float, float, float], spinning: bool = False):
    return inj.sense(t, reading, spinning)[0]


def test_parse_kinds_and_parameters() -> None:
    assert parse_fault("bias") == Bias()
    assert parse_fault("bias:agent=G,force=0.2,torque=0.01") == Bias("G", 0.2, 0.01)
    assert parse_fault("dropout:rate=2,length=0.05") == Dropout(None, 2.0, 0.05)
    assert parse_fault("burst:factor=4") == Burst(None, 4.0)
    assert parse_fault("saturation:scale=0.4") == Saturation(None, 0.4)
    assert parse_fault("delay:agent=A,delay=0.1") == Delay("A", 0.1)
    assert parse_fault("lag:lag=0.1") == Lag(None, 0.1)
    assert parse_fault("quantise:agent=G,force=0.05") == Quantise("G", 0.05)


@pytest.mark.parametrize(("text", "fragment"), [
    ("bais", "did you mean 'bias'"),
    ("bias:foo=1", "bias takes agent=, force="),
    ("bias:force", "bias takes"),
    ("dropout:seed=3", "dropout takes agent=, rate=, length="),
    ("bias:force=x", "force must be a number"),
    ("bias:force=nan", "finite"),
    ("burst:factor=0.5", "factor must be >= 1"),
    ("saturation:scale=0", "scale must be in (0, 1]"),
    ("delay:delay=-1", "delay must be in"),
    ("dropout:length=0", "length > 0"),
    ("lag:lag=3", "lag must be in"),
    ("quantise:torque=-1", "steps must be >= 0"),
])
def test_bad_fault_is_a_clear_error(text: str, fragment: str) -> None:
    with pytest.raises(FaultError) as info:
        parse_fault(text)
    assert fragment in str(info.value)


def test_resolve_draws_the_robot_from_the_seed_and_keeps_a_named_one() -> None:
    picks = {resolve([Bias()], AGENTS, s)[0].agent for s in range(40)}
    assert picks == set(AGENTS)
    assert resolve([Bias()], AGENTS, 11) == resolve([Bias()], AGENTS, 11)
    assert resolve([Bias("G")], AGENTS, 11)[0].agent == "G"
    assert resolve([Burst()], AGENTS, 11)[0].agent is None  # both robots
    d = [resolve([Dropout()], AGENTS, s)[0].seed for s in range(5)]
    assert len(set(d)) == 5
    sat = resolve([Saturation(scale=0.5)], AGENTS, 1, u_limit=0.8, r_limit=2.0)[0]
    assert (sat.u_limit, sat.r_limit) == (0.8, 2.0)
    with pytest.raises(FaultError, match="unknown agent 'B'"):
        resolve([Delay("B")], AGENTS, 0)


def test_describe_is_json_ready() -> None:
    assert describe(Bias("A", 0.3)) == {"kind": "bias", "agent": "A", "force": 0.3, "torque": 0.0, "lateral": 0.0}


def test_bias_only_on_its_robot() -> None:
    reading = (6.0, 0.1, 0.2)
    assert sensed(injector(Bias("A", 0.3, 0.02, -0.1)), 0.0, reading) == pytest.approx((6.3, 0.12, 0.1))
    assert sensed(injector(Bias("A", 0.3), agent="G"), 0.0, reading) == reading


def dropout_mask(fault: Dropout, agent: str, steps: int, dt: float = 0.001) -> tuple[np.ndarray, bool]:
    """Which steps a robot's dropout held (stamp older than t), and whether each held step
    repeated the last delivered value with that value's stamp."""
    inj = injector(fault, agent=agent)
    mask = np.zeros(steps, dtype=bool)
    held_ok = True
    last: tuple[tuple[float, float, float], float] | None = None
    for k in range(steps):
        t = k * dt
        got = inj.sense(t, (float(k), 0.0, 0.0), False)
        mask[k] = got[1] < t
        if mask[k]:
            held_ok &= last is not None and got == last
        last = got
    return mask, held_ok


def test_dropout_holds_the_last_value_and_its_stamp_per_robot_independently() -> None:
    fault = Dropout(None, rate=2.0, length=0.05, seed=3)
    a, held_a = dropout_mask(fault, "A", 60000)
    g, held_g = dropout_mask(fault, "G", 60000)
    assert held_a and held_g                               # a held sample repeats value and stamp
    # both lose about rate·length of the time (windows overlap a little), but not the same samples
    for m in (a, g):
        assert 0.06 < m.mean() < 0.12
        onsets = np.flatnonzero(np.diff(m.astype(int)) == 1)
        assert 80 < len(onsets) < 160                      # ≈ rate × 60 s onsets
    assert (a & g).mean() < 0.3 * a.mean()                 # independent: overlap ≈ share², not share
    # the windows do not depend on how long the run is: a shorter run is a prefix
    short, _ = dropout_mask(fault, "A", 20000)
    assert np.array_equal(short, a[:20000])
    only_g = Dropout("G", rate=2.0, length=0.05, seed=3)
    assert not dropout_mask(only_g, "A", 5000)[0].any() and dropout_mask(only_g, "G", 5000)[0].any()


def test_quantise_rounds_each_channel_and_keeps_readings_fresh() -> None:
    inj = injector(Quantise("A", force=0.5, torque=0.1, lateral=0.0))
    (f, tq, n), stamp = inj.sense(2.0, (6.26, 0.149, 0.123), False)
    assert (f, tq, n) == pytest.approx((6.5, 0.1, 0.123)) and stamp == 2.0


def test_lag_fault_sets_the_wheels_lag_of_its_robots() -> None:
    assert injector(Lag(None, 0.1)).lag == 0.1 and injector(Lag(None, 0.1), agent="G").lag == 0.1
    assert injector(Lag("G", 0.1)).lag is None
    assert resolve([Lag()], AGENTS, 4)[0].agent is None  # both robots


def test_burst_adds_noise_only_while_spinning_with_the_stated_size() -> None:
    inj = injector(Burst(factor=3.0))
    quiet = [sensed(inj, 0.0, (0.0, 0.0, 0.0)) for _ in range(100)]
    assert all(q == (0.0, 0.0, 0.0) for q in quiet)
    loud = np.array([sensed(inj, 0.0, (0.0, 0.0, 0.0), True) for _ in range(20000)])
    want = np.asarray(NOISE) * math.sqrt(3.0**2 - 1.0)
    assert np.allclose(loud.std(axis=0), want, rtol=0.05)
    assert np.allclose(loud.mean(axis=0), 0.0, atol=3 * want / math.sqrt(len(loud)))


def test_saturation_clips_both_inputs() -> None:
    inj = injector(Saturation("A", scale=0.5, u_limit=0.6, r_limit=1.5))
    assert inj.act((0.5, -1.0)) == pytest.approx((0.3, -0.75))
    assert inj.act((0.1, 0.2)) == (0.1, 0.2)
    assert injector(Saturation("G", scale=0.5)).act((0.5, -1.0)) == (0.5, -1.0)


def test_delay_shifts_commands_by_whole_steps_then_saturation_applies() -> None:
    inj = injector(Saturation("A", scale=0.5), Delay("A", delay=0.003))
    out = [inj.act((float(k), 0.0)) for k in range(1, 8)]
    assert out == [(0.0, 0.0)] * 3 + [(0.3, 0.0)] * 4  # 1, 2, 3, 4 delayed by 3 steps, clipped at 0.3
    inj = injector(Delay("A", delay=0.002))
    assert [inj.act((float(k), -float(k)))[0] for k in range(1, 6)] == [0.0, 0.0, 1.0, 2.0, 3.0]


def test_no_fault_is_the_identity() -> None:
    inj = injector(Bias("G"), agent="A")
    assert not inj.active
    assert inj.sense(1.0, (1.0, 2.0, 3.0), True) == ((1.0, 2.0, 3.0), 1.0)
    assert inj.act((0.2, 0.3)) == (0.2, 0.3)
