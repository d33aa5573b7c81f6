"""Direct-simulation reduction of TGBAs: quotient by simulation equivalence, and drop edges to
states simulated by a sibling edge on the same letter with at least the same marks.

r simulates q when every edge of q (letter, marks m, target q') is matched by an edge of r
(same letter, marks ⊇ m, target simulating q'); such a quotient keeps the language. The relation
is the greatest fixpoint, found pairwise over bitmasks of simulators (`_pairwise`); automata
where most pairs of states stay related long (`Fp1 & ... & Fp8`: the subset order) would cost
too much and are left as they are. (Signature refinement, as in Spot, was tried instead for
those: on every benchmark and random formula it either gave up too or cost as much.) Labels
are handled as truth tables over the letters (see `letters`).
"""
from __future__ import annotations

import functools
import operator
from collections.abc import Sequence

from ltlcraft.logic.buchi import Buchi, Edge, normalize
from ltlcraft.logic.letters import Letters, bit_indices

MAX_EDGES = 20000   # larger automata are left as they are
MAX_STATES = 300
MAX_WORK = 400000   # (simulator, edge) pairs of `_pairwise`'s first pass: beyond, no reduction
SMALL = 200         # automata with at most this many edges are matched edge by edge

Element = tuple[int, int]               # (marks, target class)


def _grouped_edges(out: Sequence[Sequence[tuple[int, int, int]]],
                   ) -> list[list[tuple[int, int, dict[int, int]]]]:
    """Each state's edges (letters, marks, target) as (marks, bitmask of targets, letters per
    target) groups, one per distinct marks value."""
    result = []
    for edges in out:
        groups: dict[int, tuple[int, dict[int, int]]] = {}
        for tt, m, d in edges:
            targets, tables = groups.setdefault(m, (0, {}))
            tables[d] = tables.get(d, 0) | tt
            groups[m] = (targets | 1 << d, tables)
        result.append([(m, targets, tables) for m, (targets, tables) in groups.items()])
    return result


def _merged(edges: Sequence[tuple[int, int, int]]) -> list[tuple[int, int, int]]:
    """The edges (letters, marks, target), one per (marks, target) with the union of letters."""
    merged: dict[tuple[int, int], int] = {}
    for tt, m, d in edges:
        merged[m, d] = merged.get((m, d), 0) | tt
    return [(tt, m, d) for (m, d), tt in merged.items()]


def _lost(mine: Sequence[tuple[int, int, int]], out: Sequence[Sequence[tuple[int, int, int]]],
          groups: Sequence[list[tuple[int, int, dict[int, int]]]] | None,
          sim: Sequence[int], q: int) -> int:
    """The states of `sim[q]` that fail to match some edge (letters, marks, target) of q.

    r matches an edge when its edges with more marks to targets in `sim[target]` read all its
    letters. Without `groups` (automata with few edges), r's edges `out[r]` are scanned one
    by one; with them, the matches are found through r's targets in that set, one by one
    when they are few, else by a scan of r's targets with those marks.
    """
    lost = 0
    for r in bit_indices(sim[q] & ~(1 << q)):
        for tt, m, d in mine:
            above = sim[d]
            if groups is None:
                for tt2, m2, d2 in out[r]:
                    if tt & tt2 and not m & ~m2 and above >> d2 & 1:
                        tt &= ~tt2
                        if not tt:
                            break
            else:
                for m2, targets, tables in groups[r]:
                    if m & ~m2:
                        continue
                    same = tables.get(d)  # an edge to d itself: most matches end here
                    if same is not None:
                        tt &= ~same
                        if not tt:
                            break
                    hit = above & targets & ~(1 << d)
                    if not hit:
                        continue
                    if hit.bit_count() * 3 > len(tables):
                        for d2, tt2 in tables.items():
                            if tt & tt2 and above >> d2 & 1:
                                tt &= ~tt2
                                if not tt:
                                    break
                    else:
                        while hit:
                            low = hit & -hit
                            tt &= ~tables[low.bit_length() - 1]
                            if not tt:
                                break
                            hit ^= low
                    if not tt:
                        break
            if tt:
                lost |= 1 << r
                break
    return lost


def _one_step(out: Sequence[Sequence[tuple[int, int, int]]], sim: list[int]) -> None:
    """Keep in `sim[q]` only the states r that match each edge of q (letters, marks m) by
    edges with marks ⊇ m, whatever their targets: the simulation's first step, found by
    comparing one letter set per distinct marks value instead of scanning edges and targets
    (`Fp1 & ... & Fp7`: about 7 in 8 candidates fail it)."""
    needs = []  # per state: marks -> the letters q reads with exactly these marks
    for edges in out:
        need: dict[int, int] = {}
        for tt, m, _ in edges:
            need[m] = need.get(m, 0) | tt
        needs.append(need)
    covers: list[dict[int, int]] = [{} for _ in out]  # r -> marks m -> letters with marks ⊇ m
    for q, need in enumerate(needs):
        lost = 0
        for r in bit_indices(sim[q] & ~(1 << q)):
            cover, theirs = covers[r], needs[r]
            for m, tt in need.items():
                got = cover.get(m)
                if got is None:
                    got = cover[m] = functools.reduce(
                        operator.or_, (t2 for m2, t2 in theirs.items() if not m & ~m2), 0)
                if tt & ~got:
                    lost |= 1 << r
                    break
        sim[q] &= ~lost


def _pairwise(aut: Buchi, letters: Letters) -> tuple[list[int], list[int]] | None:
    """The greatest direct simulation by a pairwise fixpoint on bitmasks: each state's class
    (equivalence classes numbered by their first state) and, for each class, the bitmask of
    the classes simulating it; None when the first pass alone would compare more than
    MAX_WORK (candidate simulator, edge) pairs.

    `sim[q]` holds the states that may still simulate q; r loses q when an edge of q (letters
    tt, marks m, target d) has letters that no edge of r with marks ⊇ m and a target in
    `sim[d]` reads; then the states with an edge to q are rechecked, until none loses any.
    """
    n = aut.n_states
    out = [[(letters.table(e), e.marks, e.dst) for e in edges] for edges in aut.edges]
    support = [functools.reduce(operator.or_, (tt for tt, _, _ in edges), 0) for edges in out]
    having: dict[int, int] = {}  # each distinct support -> the states with it
    for r, sup in enumerate(support):
        having[sup] = having.get(sup, 0) | 1 << r
    wider = {sup: functools.reduce(operator.or_, (m for s2, m in having.items() if not sup & ~s2), 0)
             for sup in having}
    sim = [wider[sup] for sup in support]  # r may simulate q only if it reads q's letters
    groups = None  # small automata are matched edge by edge
    if aut.n_edges <= SMALL:  # indexing would cost more than it saves
        mine = out
    else:
        mine = [_merged(edges) for edges in out]
        if sum(sim[q].bit_count() * len(mine[q]) for q in range(n)) > MAX_WORK:
            return None
        groups = _grouped_edges(out)
        _one_step(out, sim)
    # Most candidates fail some edge: try first the edges hardest to match (targets with the
    # fewest simulators, then the most marks), so that failing candidates fail early.
    fewest = [sim[d].bit_count() for d in range(n)]
    mine = [sorted(edges, key=lambda e: (fewest[e[2]], -e[1].bit_count())) for edges in mine]
    preds: list[set[int]] = [set() for _ in range(n)]
    for q, edges in enumerate(out):
        for _, _, d in edges:
            preds[d].add(q)
    pending = [True] * n  # states whose simulators must be rechecked
    while any(pending):
        for q in range(n):
            if pending[q]:
                pending[q] = False
                lost = _lost(mine[q], out, groups, sim, q)
                if lost:
                    sim[q] &= ~lost
                    for p in preds[q]:
                        pending[p] = True
    cls = [-1] * n
    first: list[int] = []  # each class's first state
    for q in range(n):
        if cls[q] < 0:
            for r in bit_indices(sim[q]):
                if cls[r] < 0 and sim[r] >> q & 1:
                    cls[r] = len(first)
            first.append(q)
    up = [functools.reduce(operator.or_, (1 << cls[r] for r in bit_indices(sim[q])), 0)
          for q in first]
    return cls, up


def _all_apart(aut: Buchi, letters: Letters) -> bool:
    """Whether no two states can simulate each other for their edges' letters and marks alone:
    if r and q do, then for every marks value m the letters q reads with marks ⊇ m are those
    r reads so (each edge of either is matched by edges of the other with more marks). When
    these letter sets tell every pair of states apart, simulation equivalence is the identity
    (about half of the co-simulations tried on the benchmark's median formulas)."""
    values = sorted({e.marks for out in aut.edges for e in out})
    seen = set()
    for out in aut.edges:
        per: dict[int, int] = {}
        for e in out:
            per[e.marks] = per.get(e.marks, 0) | letters.table(e)
        key = tuple(functools.reduce(operator.or_, (tt for m2, tt in per.items() if not m & ~m2), 0)
                    for m in values)
        if key in seen:
            return False
        seen.add(key)
    return True


def _maximal_edges(aut: Buchi, letters: Letters, first: Sequence[int], cls: Sequence[int],
                   up: Sequence[int]) -> list[dict[Element, int]]:
    """For each class (`first[c]`: one of its states), its (marks, target class) pairs with the
    letters on which no other pair of the state dominates them."""
    result = []
    table = letters.table
    for s in first:
        labels: dict[Element, int] = {}
        for e in aut.edges[s]:
            x = (e.marks, cls[e.dst])
            labels[x] = labels.get(x, 0) | table(e)
        if len(labels) == 1:  # nothing to compare with (many states)
            result.append({x: tt for x, tt in labels.items() if tt})
            continue
        by_target: dict[int, list[tuple[int, int]]] = {}  # target class -> (marks, letters)
        for (m, c), tt in labels.items():
            by_target.setdefault(c, []).append((m, tt))
        present = 0
        for c in by_target:
            present |= 1 << c
        kept = {}
        for (m, c), tt in labels.items():
            above = up[c] & present  # only pairs to classes above c can dominate
            if above != 1 << c or len(by_target[c]) > 1:  # else the pair alone (most pairs)
                for c2 in bit_indices(above):
                    for m2, tt2 in by_target[c2]:
                        if tt & tt2 and not m & ~m2 and (c2 != c or m2 != m):
                            tt &= ~tt2
            if tt:
                kept[(m, c)] = tt
        result.append(kept)
    return result


def _refine(aut: Buchi, letters: Letters) -> tuple[list[int], list[dict[Element, int]]] | None:
    """The greatest simulation (`_pairwise`): each state's class and, for each class, its
    maximal edges (`_maximal_edges`, as (marks, target class) pairs with their letters); None
    when it would cost too much (the fixpoint cannot be cut short soundly, so such automata
    are left as they are)."""
    pairwise = _pairwise(aut, letters)
    if pairwise is None:
        return None
    cls, up = pairwise
    firsts = {c: s for s, c in reversed(list(enumerate(cls)))}
    return cls, _maximal_edges(aut, letters, [firsts[c] for c in range(len(up))], cls, up)


def simulation_order(aut: Buchi, exclusive: bool) -> list[int] | None:
    """For each state, the states directly simulating it (itself among them) as a bitmask;
    None when the simulation would cost too much."""
    letters = Letters(aut, exclusive)
    pairwise = None if _too_big(aut, letters) else _pairwise(aut, letters)
    if pairwise is None:
        return None
    cls, up = pairwise
    members = [0] * len(up)
    for s, c in enumerate(cls):
        members[c] |= 1 << s
    above = [functools.reduce(operator.or_, (members[c] for c in bit_indices(u)), 0) for u in up]
    return [above[c] for c in cls]


def simulators(aut: Buchi, exclusive: bool, q: int) -> int:
    """The states directly simulating state q (q among them), as a bitmask; q alone when the
    simulation would cost too much."""
    order = simulation_order(aut, exclusive)
    return 1 << q if order is None else order[q]


def too_big_to_reduce(aut: Buchi) -> bool:
    """Whether the simulations leave `aut` as it is for its size alone."""
    return aut.n_edges > MAX_EDGES or aut.n_states > MAX_STATES


def _too_big(aut: Buchi, letters: Letters) -> bool:
    return not letters.feasible or aut.n_edges == 0 or too_big_to_reduce(aut)


def reduce_direct_sim(aut: Buchi, exclusive: bool = False) -> Buchi:
    """The quotient of `aut` by direct-simulation equivalence, without dominated edges (or
    `aut` itself when it would have as many states and no fewer edges)."""
    letters = Letters(aut, exclusive)
    if _too_big(aut, letters):
        return aut
    refined = _refine(aut, letters)
    if refined is None:
        return aut
    cls, maximal = refined
    rows = [[(c, m, tt) for (m, c), tt in sorted(groups.items())] for groups in maximal]
    return _quotient(aut, letters, rows, cls[aut.initial])


def _quotient(aut: Buchi, letters: Letters, rows: Sequence[Sequence[tuple[int, int, int]]],
              initial: int) -> Buchi:
    """The automaton with, for each class, edges (target class, marks, letters) in `rows`;
    or `aut` itself when it would have as many states and no fewer edges.

    With as many classes as states, all reachable, only fewer edges would pay: the cubes (the
    letters' covers, memoised) are counted before any edge is made.
    """
    if len(rows) == aut.n_states:
        seen, work = {initial}, [initial]
        while work:
            for c, _, _ in rows[work.pop()]:
                if c not in seen:
                    seen.add(c)
                    work.append(c)
        if (len(seen) == aut.n_states
                and sum(len(letters.cubes(tt)) for row in rows for _, _, tt in row) >= aut.n_edges):
            return aut
    edges = [tuple(Edge(c, p, q, m) for c, m, tt in row for p, q in letters.cubes(tt)) for row in rows]
    return normalize(Buchi(aut.atoms, tuple(edges), aut.n_acc, aut.state_acc, aut.name, initial))


def _reversed(aut: Buchi) -> Buchi:
    """Edges turned around, and the initial state given an edge (carrying a fresh mark) to a
    fresh state with a self-loop: a state co-simulates the initial one only if it is initial.

    A turned edge keeps its marks; in a state-based automaton it carries its old target's
    marks instead, so that co-simulation also compares whether the states themselves accept.
    """
    n, fresh = aut.n_states, 1 << aut.n_acc

    def marks(e: Edge) -> int:
        return aut.state_marks(e.dst) if aut.state_acc else e.marks

    incoming: list[list[Edge]] = [[] for _ in range(n + 1)]
    for s, out in enumerate(aut.edges):
        for e in out:
            incoming[e.dst].append(Edge(s, e.pos, e.neg, marks(e)))
    start = aut.state_marks(aut.initial) if aut.state_acc else 0
    incoming[aut.initial].append(Edge(n, 0, 0, fresh | start))
    incoming[n].append(Edge(n, 0, 0, 0))
    return Buchi(aut.atoms, tuple(map(tuple, incoming)), aut.n_acc + 1, False, aut.name, n)


def reduce_direct_cosim(aut: Buchi, exclusive: bool = False) -> Buchi:
    """The quotient of `aut` by co-simulation (reverse simulation) equivalence.

    r co-simulates q when every edge into q (letter, marks m, from p) is matched by an edge
    into r (same letter, marks ⊇ m, from a state co-simulating p), and r is initial if q is;
    merging co-simulation-equivalent states keeps the language (Spot's `reduce_direct_cosim`).
    In a state-based automaton, r must also accept if q does, so merged states agree on it.
    """
    if aut.n_states < 2 or too_big_to_reduce(aut):
        return aut  # nothing to merge, or beyond the budget (the reversal is larger still)
    back = _reversed(aut)
    letters = Letters(back, exclusive)
    if _too_big(back, letters):
        return aut
    if back.n_edges <= SMALL and _all_apart(back, letters):
        cls = list(range(back.n_states))  # what `_pairwise` would find, at a fraction of its cost
    else:
        pairwise = _pairwise(back, letters)  # the classes only: the edges are aut's, merged
        if pairwise is None:
            return aut
        cls = pairwise[0]
    # Merged states' edges to one class with the same marks become one cover of their labels.
    groups: list[dict[tuple[int, int], int]] = [{} for _ in range(max(cls[:aut.n_states], default=-1) + 1)]
    for s, out in enumerate(aut.edges):
        row = groups[cls[s]]
        for e in out:
            key = (cls[e.dst], e.marks)
            row[key] = row.get(key, 0) | letters.table(e)
    rows = [[(d, m, tt) for (d, m), tt in sorted(row.items())] for row in groups]
    return _quotient(aut, letters, rows, cls[aut.initial])
