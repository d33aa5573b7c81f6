"""Automaton properties that writers declare (HOA `properties:`), after Spot's `isdet`."""
from __future__ import annotations

from ltlcraft.logic.buchi import Buchi
from ltlcraft.logic.cubes import covers


def is_deterministic(aut: Buchi) -> bool:
    """Are the cubes leaving each state pairwise disjoint? (Conservative: overlapping edges to one target count.)"""
    return all(
        a.pos & b.neg or a.neg & b.pos
        for out in aut.edges
        for i, a in enumerate(out)
        for b in out[i + 1:]
    )


def is_complete(aut: Buchi) -> bool:
    """Does every state read every letter (and is there a state)?"""
    return aut.n_states > 0 and all(covers([(e.pos, e.neg) for e in out]) for out in aut.edges)
