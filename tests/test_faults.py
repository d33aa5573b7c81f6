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
    Saturation,
    describe,
    parse_fault,
    resolve,
)

AGENTS = ("A", "G")
NOISE = (0.1, 0.01, 0.1)


def injector(*faults, agent: str = "A", dt: float = 0.001, duration: float = 100.0) -> Injector:
    return Injector(faults, agent, dt=dt, duration=duration, noise=NOISE, seed=5, index=AGENTS.index(agent))


def test_parse_kinds_and_parameters() -> None:
    assert parse_fault("bias") == Bias()
    assert parse_fault("bias:agent=G,force=0.2,torque=0.01") == Bias("G", 0.2, 0.01)
    assert parse_fault("dropout:rate=2,length=0.05") == Dropout(None, 2.0, 0.05)
    assert parse_fault("burst:factor=4") == Burst(None, 4.0)
    assert parse_fault("saturation:scale=0.4") == Saturation(None, 0.4)
    assert parse_fault("delay:agent=A,delay=0.1") == Delay("A", 0.1)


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
    assert injector(Bias("A", 0.3, 0.02, -0.1)).sense(0.0, reading, False) == pytest.approx((6.3, 0.12, 0.1))
    assert injector(Bias("A", 0.3), agent="G").sense(0.0, reading, False) == reading


def test_dropout_holds_the_last_delivered_value_inside_its_windows() -> None:
    fault = Dropout("A", rate=2.0, length=0.05, seed=3)
    starts, ends = fault.windows(100.0)
    assert len(starts) > 100 and np.all(np.diff(starts) >= 0) and np.allclose(ends - starts, 0.05)
    inj = injector(fault)
    dt = 0.001
    held = None
    for k in range(20000):
        t = k * dt
        value = (float(k), 0.0, 0.0)
        got = inj.sense(t, value, False)
        inside = k > 0 and np.any((starts <= t) & (t < ends))
        if inside:
            assert got == held
        else:
            assert got == value
        held = got


def test_burst_adds_noise_only_while_spinning_with_the_stated_size() -> None:
    inj = injector(Burst(factor=3.0))
    quiet = [inj.sense(0.0, (0.0, 0.0, 0.0), False) for _ in range(100)]
    assert all(q == (0.0, 0.0, 0.0) for q in quiet)
    loud = np.array([inj.sense(0.0, (0.0, 0.0, 0.0), True) for _ in range(20000)])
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
    assert inj.sense(1.0, (1.0, 2.0, 3.0), True) == (1.0, 2.0, 3.0)
    assert inj.act((0.2, 0.3)) == (0.2, 0.3)
