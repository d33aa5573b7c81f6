"""How a run ended, as every backend reports it (the co-simulation's world builds it)."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from ltlcraft.vocab import EndReason

if TYPE_CHECKING:
    from ltlcraft.trace import Trace


@dataclass(frozen=True, slots=True)
class Outcome:
    """How a run ended: the reason, the end time (s), the legs arrived, the PPC steps with
    |ξ| ≥ 1 (funnel violations: the guarantee was lost there), the samples and events the trace
    holds (counted by the backend as it writes), and the trace as written when the backend was
    asked to keep it in memory (`RunOptions.keep`)."""

    reason: EndReason
    t: float
    legs: int
    violations: int = 0
    samples: int = 0
    events: int = 0
    trace: Trace | None = field(default=None, compare=False, repr=False)
