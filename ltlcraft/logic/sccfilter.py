"""SCC-based pruning: drop states with an empty language and acceptance marks that cannot matter.

Marks only count on cycles: edges between SCCs (taken at most once) and edges inside SCCs that
hold no accepting cycle lose them, so that equal behaviours look equal to simulation; an
acceptance set implied by another one on every accepting cycle is removed; and in an SCC where
every accepting cycle takes an edge carrying all marks, the edges carrying only some lose theirs.
"""
from __future__ import annotations

from ltlcraft.logic.buchi import (
    Buchi,
    Edge,
    accepting_components,
    live_components,
    normalize,
    scc_map,
)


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


def _partial_marks_matter(aut: Buchi, members: list[int], comp_of: list[int]) -> bool:
    """Whether the SCC has an accepting cycle made of edges without every mark, i.e. whether
    its partially marked edges can make a cycle accepting: if not, Inf(0) & ... & Inf(n-1)
    holds on its cycles exactly when they take a fully marked edge, and the partial marks can
    go (`G(p0 -> (!p1 U (p1 U (p1 & p2))))`: one accepting level instead of two after
    degeneralisation)."""
    full = aut.all_marks
    where = {s: i for i, s in enumerate(members)}
    c = comp_of[members[0]]
    succ = [[where[e.dst] for e in aut.edges[s] if comp_of[e.dst] == c and e.marks != full]
            for s in members]
    _, sub = scc_map(succ)
    seen: dict[int, int] = {}
    for i, s in enumerate(members):
        for e in aut.edges[s]:
            if comp_of[e.dst] == c and e.marks != full and sub[where[e.dst]] == sub[i]:
                seen[sub[i]] = seen.get(sub[i], 0) | e.marks
    return any(m == full for m in seen.values())


def _compress(marks: int, keep: list[int]) -> int:
    if not keep or keep[-1] == len(keep) - 1:  # sets 0 .. k-1 kept: no renumbering
        return marks & ((1 << len(keep)) - 1)
    return sum(1 << k for k, i in enumerate(keep) if marks >> i & 1)


def scc_filter(aut: Buchi) -> Buchi:
    """An equivalent automaton without useless states, marks or acceptance sets (normalized)."""
    comps, comp_of, good = accepting_components(aut)
    live = live_components(aut, comps, comp_of, good)
    if not live[comp_of[aut.initial]]:
        return empty_automaton(aut.atoms, aut.n_acc, aut.state_acc, aut.name)
    full = aut.all_marks
    drop = 0
    stripped: list[bool] = []
    if aut.n_acc > 1:  # else no set to drop, none to save
        internal = [(comp_of[s], e.marks) for s, out in enumerate(aut.edges) if good[comp_of[s]]
                    for e in out if comp_of[e.dst] == comp_of[s]]
        drop = _useless_sets(aut, [m for _, m in internal])
        if aut.n_acc - drop.bit_count() > 1 and not aut.state_acc:
            # Only when it saves acceptance sets: stripped edges no longer simulate marked ones.
            strip = [good[c] and not _partial_marks_matter(aut, members, comp_of)
                     for c, members in enumerate(comps)]
            fewer = _useless_sets(aut, [0 if strip[c] and m != full else m for c, m in internal])
            if fewer.bit_count() > drop.bit_count():
                stripped, drop = strip, fewer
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
            elif good[c] and comp_of[e.dst] == c:
                partial = stripped and stripped[c] and e.marks != full
                marks = 0 if partial else _compress(e.marks, keep)
            else:
                marks = 0
            new.append(e if marks == e.marks else Edge(e.dst, e.pos, e.neg, marks))
        edges.append(tuple(new))
    return normalize(Buchi(aut.atoms, tuple(edges), len(keep), aut.state_acc, aut.name,
                           aut.initial))
