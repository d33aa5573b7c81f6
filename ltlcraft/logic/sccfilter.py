"""SCC-based pruning: drop states with an empty language and acceptance marks that cannot matter.

Marks only count on cycles: edges between SCCs (taken at most once) and edges inside SCCs that
hold no accepting cycle lose them, so that equal behaviours look equal to simulation; an
acceptance set implied by another one on every accepting cycle is removed.
"""
from __future__ import annotations

from ltlcraft.logic.buchi import Buchi, Edge, accepting_components, live_components, normalize


def empty_automaton(atoms: tuple[str, ...], n_acc: int, state_acc: bool, name: str) -> Buchi:
    """The automaton of the empty language: one state and no edge."""
    return Buchi(atoms, ((),), n_acc, state_acc, name, 0)


def _useless_sets(aut: Buchi, internal: list[int]) -> int:
    """Mask of acceptance sets implied by another (lower-numbered on ties) on accepting cycles."""
    drop = 0
    for i in range(aut.n_acc):
        for j in range(aut.n_acc):
            if i == j or drop >> j & 1:
                continue
            # Every accepting-SCC edge in set j is also in set i: Inf(j) implies Inf(i).
            implied = all(m >> i & 1 for m in internal if m >> j & 1)
            reverse = all(m >> j & 1 for m in internal if m >> i & 1)
            if implied and (not reverse or j < i):
                drop |= 1 << i
                break
    return drop


def _compress(marks: int, keep: list[int]) -> int:
    return sum(1 << k for k, i in enumerate(keep) if marks >> i & 1)


def scc_filter(aut: Buchi) -> Buchi:
    """An equivalent automaton without useless states, marks or acceptance sets (normalized)."""
    comps, comp_of, good = accepting_components(aut)
    live = live_components(aut, comps, comp_of, good)
    if not live[comp_of[aut.initial]]:
        return empty_automaton(aut.atoms, aut.n_acc, aut.state_acc, aut.name)
    internal = [e.marks for s, out in enumerate(aut.edges) if good[comp_of[s]]
                for e in out if comp_of[e.dst] == comp_of[s]]
    drop = _useless_sets(aut, internal)
    keep = [i for i in range(aut.n_acc) if not drop >> i & 1]
    edges = []
    for s, out in enumerate(aut.edges):
        c = comp_of[s]
        new = []
        for e in out:
            if not live[comp_of[e.dst]]:
                continue
            if aut.state_acc:
                marks = _compress(e.marks, keep) if good[c] else 0
            else:
                marks = _compress(e.marks, keep) if good[c] and comp_of[e.dst] == c else 0
            new.append(Edge(e.dst, e.pos, e.neg, marks))
        edges.append(tuple(new))
    return normalize(Buchi(aut.atoms, tuple(edges), len(keep), aut.state_acc, aut.name,
                           aut.initial))
