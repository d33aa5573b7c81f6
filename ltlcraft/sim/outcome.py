"""How a run ended, as every backend reports it (the co-simulation's world builds it)."""
from __future__ import annotations

from dataclasses import dataclass

from ltlcraft.vocab import EndReason


@dataclass(frozen=True, slots=True)
class Outcome:
    """How a run ended: the reason, the end time (s), the legs arrived, and the PPC steps with
    |ξ| ≥ 1 (funnel violations: the guarantee was lost there)."""

    reason: EndReason
    t: float
    legs: int
    violations: int = 0
