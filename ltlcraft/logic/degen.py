"""Degeneralisation: TGBA → state-based Büchi automaton, with level skipping and SCC awareness.

A BA state is a TGBA state with a level: the number of acceptance sets already seen in order
on the current round. An edge advances the level past every set it carries in a row; a round
completed lands in the accepting level. Levels only matter inside SCCs with an accepting cycle,
and entering such an SCC may start at any level: an existing copy of the target is reused, else
the level the target's internal in-edges all lead to. An automaton with at most one set whose
marks sit on states already is one: its marked states accept.
"""
from __future__ import annotations

from ltlcraft.logic.buchi import Buchi, Edge, accepting_components, normalize


def degeneralize(aut: Buchi) -> Buchi:
    """A state-based Büchi automaton (`n_acc == 1`, `state_acc`) with the language of `aut`."""
    n = aut.n_acc
    if n <= 1 and aut.marks_on_states:
        return _state_based(aut)
    comps, comp_of, good = accepting_components(aut)
    cyclic = [False] * len(comps)
    for s, out in enumerate(aut.edges):
        if any(comp_of[e.dst] == comp_of[s] for e in out):
            cyclic[comp_of[s]] = True

    # Marks shared by every edge entering q from inside its SCC: a good level to enter q at.
    common = [-1] * aut.n_states
    for s, out in enumerate(aut.edges):
        for e in out:
            if comp_of[e.dst] == comp_of[s]:
                common[e.dst] &= e.marks
    index: dict[tuple[int, int], int] = {}
    states: list[tuple[int, int]] = []
    first_copy: dict[int, int] = {}

    def state(q: int, level: int) -> int:
        k = index.get((q, level))
        if k is None:
            k = index[(q, level)] = len(states)
            states.append((q, level))
            first_copy.setdefault(q, k)
        return k

    def advance(level: int, marks: int) -> int:
        level = 0 if level == n else level
        while level < n and marks >> level & 1:
            level += 1
        return level

    def entry_level(q: int) -> int:
        # Outside accepting SCCs a single copy suffices: accepting iff on no cycle at all.
        if good[comp_of[q]]:
            return advance(0, common[q])
        return 0 if cyclic[comp_of[q]] else n

    state(aut.initial, entry_level(aut.initial) if n else 0)
    rows: list[list[tuple[int, Edge]]] = []  # (target, edge read): built once marks are known
    for q, level in states:
        row: list[tuple[int, Edge]] = []
        for e in aut.edges[q]:
            if not n:
                dst = state(e.dst, 0)
            elif comp_of[e.dst] == comp_of[q] and good[comp_of[q]]:
                dst = state(e.dst, advance(level, e.marks))
            elif e.dst in first_copy:
                dst = first_copy[e.dst]
            else:
                dst = state(e.dst, entry_level(e.dst))
            row.append((dst, e))
        rows.append(row)
    accepting = [not n or level == n for _, level in states]
    marked = tuple(tuple(Edge(dst, e.pos, e.neg, 1 if accepting[k] else 0) for dst, e in row)
                   for k, row in enumerate(rows))
    return normalize(Buchi(aut.atoms, marked, 1, True, aut.name, 0))


def _state_based(aut: Buchi) -> Buchi:
    """`aut` (at most one acceptance set, marks on states) as a BA with the same states: a run
    takes marked edges infinitely often iff it visits their sources infinitely often (without
    sets every run accepts, so every state does)."""
    if aut.n_acc == 1 and aut.state_acc:
        return aut
    edges = aut.edges if aut.n_acc == 1 else tuple(
        tuple(Edge(e.dst, e.pos, e.neg, 1) for e in out) for out in aut.edges)
    return normalize(Buchi(aut.atoms, edges, 1, True, aut.name, aut.initial))
