"""The sweep's default deadlock horizon follows the mission: one leg and its election, at least 60 s."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from ltlcraft.mission.product import synthesize
from ltlcraft.mission.spec import load_mission
from ltlcraft.sim.agent import criterion_cap, stall_horizon
from ltlcraft.sweep.measure import DEADLOCK_AFTER, deadlock_horizon

SPECS = Path(__file__).resolve().parents[1] / "specs"


@pytest.mark.parametrize("name", ["paper", "office"])
def test_the_horizon_covers_a_leg_and_its_election(name: str) -> None:
    m = load_mission(SPECS / f"{name}.yaml")
    plans = synthesize(m)
    h = deadlock_horizon(m, plans)
    election = stall_horizon(criterion_cap(m.workspace.diameter, m.protocol), m.protocol, m.controllers)
    assert h >= DEADLOCK_AFTER and h > election
    # a slower leader needs longer legs: the horizon grows (office's legs round its core are long)
    slow = replace(m, controllers=replace(m.controllers, u_max=m.controllers.u_max / 2))
    assert deadlock_horizon(slow, plans) > h or h == DEADLOCK_AFTER


def test_office_legs_are_longer_than_the_old_fixed_horizon() -> None:
    """Office's longest leg runs round its core through via-points: at half the top speed it alone
    takes over 60 s, so a fixed 60 s called every healthy office run a deadlock."""
    m = load_mission(SPECS / "office.yaml")
    assert deadlock_horizon(m, synthesize(m)) > DEADLOCK_AFTER + stall_horizon(
        criterion_cap(m.workspace.diameter, m.protocol), m.protocol, m.controllers)
