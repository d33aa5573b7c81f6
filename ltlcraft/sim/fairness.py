"""The fairness bound of leadership racing (sim-notes §5), a pure formula.

Kept apart from `ltlcraft.sim.racing` (which imports the leader's and the manoeuvre's models) so
that the verifier's protocol check uses the same formula without importing the simulator.
"""
from __future__ import annotations

import math


def fairness_bound(w1: float, w2: float, diameter: float) -> int | None:
    """n* = ⌊W1·D/W2⌋ + 1, the most consecutive legs one robot leads in a fair race, D the
    workspace diameter (sim-notes §5): after n* leads C_i ≥ W2·n* > W1·D ≥ C_j. None if W2 = 0,
    or if W1·D/W2 is beyond float range: no finite number of legs then bounds the race."""
    if w2 <= 0:
        return None
    share = w1 * diameter / w2
    return math.floor(share) + 1 if math.isfinite(share) else None
