"""`--vary` parsing, per-run seeds and draws, and overrides along dotted paths (no simulation)."""
from __future__ import annotations

import numpy as np
import pytest

from ltlcraft.mission.model import Agent, Mission, ObjectParams, Region, Workspace
from ltlcraft.sweep.params import (
    Range,
    SweepError,
    apply_overrides,
    check_unique,
    draw,
    get,
    parse_vary,
    run_seed,
    tunable_keys,
)


@pytest.fixture
def mission() -> Mission:
    agents = (Agent("A", (0.5, 0.5, 0.0), True, (("R", ("a",)),), "GF a"),
              Agent("G", (0.0, 0.0, 0.0), False, (("R", ("g",)),), "GF g"))
    return Mission("m", Workspace(), (Region("R", (1.0, 1.0), 0.2),), ObjectParams(), agents)


def test_parse_range_and_fixed_value() -> None:
    assert parse_vary("object.stiffness=150:350") == Range("object.stiffness", 150.0, 350.0)
    assert parse_vary(" protocol.w2 = 1:4".strip()) == Range("protocol.w2", 1.0, 4.0)
    assert parse_vary("simulation.noise.force=0.2") == Range("simulation.noise.force", 0.2, 0.2)
    assert parse_vary("simulation.cycles=1:3") == Range("simulation.cycles", 1, 3, integer=True)


@pytest.mark.parametrize(("text", "fragment"), [
    ("object.stifness=1:2", "did you mean 'object.stiffness'"),
    ("stiffness=1:2", "did you mean 'object.stiffness'"),
    ("nothing.like.it=1:2", "unknown parameter 'nothing.like.it'"),
    ("simulation.seed=1:2", "unknown parameter"),
    ("object.stiffness", "expected KEY=LOW:HIGH"),
    ("object.stiffness=a:b", "must be numbers"),
    ("object.stiffness=3:1", "LOW (3) is above HIGH (1)"),
    ("object.stiffness=-1:1", "cannot be negative"),
    ("object.stiffness=1:inf", "finite"),
    ("simulation.cycles=1:2.5", "whole numbers"),
])
def test_bad_vary_is_a_clear_error(text: str, fragment: str) -> None:
    with pytest.raises(SweepError) as info:
        parse_vary(text)
    assert fragment in str(info.value)


def test_a_key_given_twice_is_rejected() -> None:
    with pytest.raises(SweepError, match="given twice"):
        check_unique([parse_vary("protocol.w2=1:2"), parse_vary("protocol.w2=2:3")])


def test_tunable_keys_are_numeric_leaves_of_the_mission(mission: Mission) -> None:
    keys = tunable_keys()
    assert {"object.stiffness", "protocol.w2", "simulation.noise.force", "controllers.k_f"} <= set(keys)
    assert "simulation.seed" not in keys and "name" not in keys
    for key, tp in keys.items():
        if key != "simulation.noise.scale":
            assert type(get(mission, key)) is tp, key


def test_run_seed_is_the_spawned_child_and_independent_of_the_run_count() -> None:
    children = np.random.SeedSequence(42).spawn(5)
    assert [run_seed(42, i) for i in range(5)] == [int(c.generate_state(1)[0]) for c in children]
    assert len({run_seed(42, i) for i in range(100)}) == 100
    assert run_seed(42, 3) != run_seed(43, 3)


def test_draws_come_from_the_run_seed_alone() -> None:
    ranges = [parse_vary("object.stiffness=150:350"), parse_vary("simulation.cycles=1:3")]
    a, b = draw(ranges, 7), draw(ranges, 7)
    assert a == b
    assert 150 <= a["object.stiffness"] <= 350 and a["simulation.cycles"] in (1, 2, 3)
    assert isinstance(a["simulation.cycles"], int)
    values = [draw(ranges, s)["object.stiffness"] for s in range(200)]
    assert min(values) < 170 and max(values) > 330  # uniform over the whole range


def test_overrides_replace_along_the_path_and_keep_the_rest(mission: Mission) -> None:
    m = apply_overrides(mission, {"object.stiffness": 300.0, "simulation.noise.force": 0.25})
    assert m.object.stiffness == 300.0 and m.simulation.noise.force == 0.25
    assert m.object.max_force == mission.object.max_force
    assert m.simulation.noise.torque == mission.simulation.noise.torque
    assert mission.object.stiffness == 250.0  # the original is untouched


def test_noise_scale_multiplies_all_channels_and_an_explicit_field_wins(mission: Mission) -> None:
    noise = mission.simulation.noise
    m = apply_overrides(mission, {"simulation.noise.scale": 3.0})
    assert m.simulation.noise.force == pytest.approx(3 * noise.force)
    assert m.simulation.noise.torque == pytest.approx(3 * noise.torque)
    assert m.simulation.noise.lateral == pytest.approx(3 * noise.lateral)
    m = apply_overrides(mission, {"simulation.noise.scale": 3.0, "simulation.noise.force": 0.5})
    assert m.simulation.noise.force == 0.5 and m.simulation.noise.lateral == pytest.approx(3 * noise.lateral)


def test_override_of_an_unknown_key_is_an_error(mission: Mission) -> None:
    with pytest.raises(SweepError, match="did you mean 'protocol.w2'"):
        apply_overrides(mission, {"protocol.w3": 1.0})
