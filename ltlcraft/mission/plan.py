"""A robot's plan: a lasso of waypoints (region, service), prefix then a suffix repeated forever."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Waypoint:
    """Go to `region` and provide `service` there (None: a region with no service, planner benches only)."""

    region: str
    service: str | None


@dataclass(frozen=True, slots=True)
class Cost:
    """prefix + weight * suffix = total, in metres of travel."""

    prefix: float
    suffix: float
    total: float


@dataclass(frozen=True, slots=True)
class Plan:
    """One agent's certified lasso plan and the size of the automaton it was planned on."""

    agent: str
    prefix: tuple[Waypoint, ...]
    suffix: tuple[Waypoint, ...]
    cost: Cost
    certified: bool
    automaton_states: int = 0
    automaton_edges: int = 0
