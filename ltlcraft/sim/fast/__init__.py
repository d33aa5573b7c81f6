"""The co-simulation's compiled fast path (optional: `pip install ltlcraft[fast]`, numba).

Each module mirrors one per-step component of the reference path (`ltlcraft.sim`), operation
for operation, as numba-compiled functions over plain float64 state vectors (named index
constants) so that the whole loop can run compiled. The reference classes stay the definition:
tests drive both with the same inputs and require equal bits.
"""
