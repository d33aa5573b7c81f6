"""The fairness bound of leadership racing (sim-notes §5), a pure formula.

Kept apart from `ltlcraft.sim.racing` (which imports the leader's and the manoeuvre's models) so
that the verifier's protocol check uses the same formula without importing the simulator.
"""
from __future__ import annotations

import math


def fairness_bound(w1: float, w2: float, diameter: float) -> int | None:
    """n* = ⌊W1·D/W2⌋ + 1, the most consecutive legs one robot leads in a fair race, D the
    workspace diameter (sim-notes §5): after n* leads C_i ≥ W2·n* > W1·D ≥ C_j. None if W2 = 0."""
    return None if w2 <= 0 else math.floor(w1 * diameter / w2) + 1
