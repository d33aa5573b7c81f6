"""Minimal weak deterministic Büchi automata for obligation-like goals (Dax, Eisinger, Klaedtke).

The subset construction of a (small) TGBA is made weak by declaring each of its SCCs accepting
when one cycle in it is accepted by the original automaton, coloured (Löding) and minimised
(Moore partition refinement). This is only right when the language is an obligation: unless the formula is a
syntactic obligation, the result is checked against the automaton of its negation.
"""
from __future__ import annotations

import functools
import operator
from collections.abc import Callable

from ltlcraft.logic.buchi import Buchi, Edge, accepts_masks, intersect, is_empty, normalize, scc_map
from ltlcraft.logic.formula import Formula, Op
from ltlcraft.logic.letters import Letters, bit_indices, regions

MAX_SUBSETS = 256
MAX_PROBES = 12  # cycles tried per SCC of the subset automaton


def _subsets(aut: Buchi, letters: Letters,
             ) -> tuple[list[list[tuple[int, int]]], list[int]] | None:
    """Transitions (letters, successor) of the complete subset automaton and each state's
    subset (a bitmask of `aut`'s states), or None if too big.

    State 0 is the initial subset; the empty subset, if reached, is the rejecting sink.
    """
    merged = []  # per state: its targets, each with the letters leading there
    for edges in aut.edges:
        into: dict[int, int] = {}
        for e in edges:
            into[e.dst] = into.get(e.dst, 0) | letters.table(e)
        merged.append(into)
    alone = [_by_label(into) for into in merged]  # the same per state for one-state subsets
    start = 1 << aut.initial  # subsets are bitmasks of states
    index = {start: 0}
    subsets = [start]
    delta: list[list[tuple[int, int]]] = []
    for subset in subsets:
        # The successor on a letter is the set of targets whose letters hold it: regions are
        # split by targets, not by edges, and a region's set of targets is the successor.
        members = bit_indices(subset)
        if len(members) == 1:
            by_label = alone[members[0]]
        else:
            into = {}
            for s in members:
                for d, tt in merged[s].items():
                    into[d] = into.get(d, 0) | tt
            by_label = _by_label(into)
        out = []
        parts = regions(by_label)
        missing = letters.full & ~functools.reduce(operator.or_, by_label, 0)
        if missing:
            parts.append((missing, 0))  # to the empty subset: the rejecting sink
        for region, succ in parts:
            k = index.get(succ)
            if k is None:
                if len(subsets) >= MAX_SUBSETS:
                    return None
                k = index[succ] = len(subsets)
                subsets.append(succ)
            out.append((region, k))
        delta.append(out)
    return delta, subsets


def _by_label(into: dict[int, int]) -> dict[int, int]:
    """Targets (letters per target) regrouped as: each distinct label -> the targets it leads
    to, a bitmask, in the order of the labels' first targets."""
    by_label: dict[int, int] = {}
    for d, tt in into.items():
        by_label[tt] = by_label.get(tt, 0) | 1 << d
    return by_label


def _parents(delta: list[list[tuple[int, int]]], start: int, inside: set[int],
             goal: int) -> dict[int, tuple[int, int]]:
    """BFS from start through `inside`: each state reached by a non-empty path, with its
    predecessor and the letters of the edge taken; stops at `goal`."""
    parent: dict[int, tuple[int, int]] = {}
    queue = [start]
    for s in queue:
        for region, d in delta[s]:
            if d in parent or d not in inside:
                continue
            parent[d] = (s, region)
            if d == goal:
                return parent
            queue.append(d)
    return parent


def _word(parent: dict[int, tuple[int, int]], start: int, goal: int,
          letters: Letters) -> list[int]:
    """Letters (bitmasks over the atoms) of the BFS path from start to goal in `parent` (`_parents`; empty if none)."""
    if goal not in parent:
        return []
    path = []
    node = goal
    while True:
        node, tt = parent[node]
        path.append(letters.letter(tt))
        if node == start:
            return path[::-1]


def _verdict(aut: Buchi, delta: list[list[tuple[int, int]]], subsets: list[int],
             members: list[int], letters: Letters, most: int) -> bool | None:
    """Whether `aut` accepts the cycles of the SCC `members` of the subset automaton, judged
    on one cycle through each of its first `most` edges; None when these cycles disagree.

    A cycle from subset state q is accepted after the words reaching q exactly when some run
    of `aut` from a state of q's subset accepts the cycle repeated: the prefix is not needed.
    Disagreeing cycles mean no weak DBA of this shape has the language: the language checks
    in `minimal_wdba` would refute it, at the price of the negation's tableau and products.
    """
    inside = set(members)
    verdicts = set()
    probes = 0
    for q in members:
        starts = bit_indices(subsets[q])
        for region, d in delta[q]:
            if d not in inside:
                continue
            back = [] if d == q else _word(_parents(delta, d, inside, q), d, q, letters)
            verdicts.add(accepts_masks(aut, starts, [letters.letter(region), *back], 0))
            probes += 1
            if len(verdicts) > 1:
                return None
            if probes >= most:
                return verdicts.pop()
    return verdicts.pop()


def _colors(aut: Buchi, delta: list[list[tuple[int, int]]], subsets: list[int],
            letters: Letters, probes: int) -> list[int] | None:
    """Löding's colouring: even on accepting SCCs, odd on rejecting ones, non-increasing along
    transitions and as small as possible, so that transient states merge freely; None when
    some SCC is found both accepting and rejecting (`_verdict`).

    An SCC is accepting when its cycles (with a prefix reaching them) are accepted by `aut`.
    """
    comps, comp_of = scc_map([[d for _, d in out] for out in delta])
    color = [0] * len(delta)
    for c, members in enumerate(comps):  # successors' components come first
        below = [color[d] for q in members for _, d in delta[q] if comp_of[d] != c]
        top = max(below) if below else None
        s = members[0]
        if len(members) == 1 and not any(d == s for _, d in delta[s]):
            value = top if top is not None else 1
        else:
            good = _verdict(aut, delta, subsets, members, letters, probes)
            if good is None:
                return None
            if top is None:
                value = 0 if good else 1
            else:
                value = top if (top % 2 == 0) == good else top + 1
        for q in members:
            color[q] = value
    return color


def _minimize(delta: list[list[tuple[int, int]]], color: list[int]) -> tuple[list[int], int]:
    """Moore refinement: class of each state, starting from the colour partition."""
    cls = list(color)
    count = len(set(cls))
    while True:
        sigs = []
        for s, out in enumerate(delta):
            by_class: dict[int, int] = {}
            for region, d in out:
                by_class[cls[d]] = by_class.get(cls[d], 0) | region
            sigs.append((cls[s], frozenset(by_class.items())))
        ids: dict[object, int] = {}
        cls = [ids.setdefault(sig, len(ids)) for sig in sigs]
        if len(ids) == count:
            return cls, count
        count = len(ids)


def _build(aut: Buchi, letters: Letters, delta: list[list[tuple[int, int]]], cls: list[int],
           count: int, color: list[int], flip: bool) -> Buchi:
    """The quotient DBA, state-based (accepting: even colour); complemented with `flip`, else
    without the rejecting sink."""
    edges: list[list[Edge]] = [[] for _ in range(count)]
    acc = [False] * count
    sink = {c for s, c in enumerate(cls) if not delta[s] or all(
        cls[d] == c for _, d in delta[s]) and color[s] % 2}
    done = set()
    for s, out in enumerate(delta):
        c = cls[s]
        if c in done:
            continue
        done.add(c)
        acc[c] = (color[s] % 2 == 0) != flip
        by_class: dict[int, int] = {}
        for region, d in out:
            by_class[cls[d]] = by_class.get(cls[d], 0) | region
        for d, tt in sorted(by_class.items()):
            if flip or d not in sink:
                edges[c] += [Edge(d, p, n) for p, n in letters.cubes(tt)]
    marked = tuple(tuple(Edge(e.dst, e.pos, e.neg, int(acc[s])) for e in out)
                   for s, out in enumerate(edges))
    return normalize(Buchi(aut.atoms, marked, 1, True, aut.name, cls[0]))


def _meet(a: Buchi, b: Buchi, exclusive: bool) -> bool:
    """Whether a and b accept a common word (of one-atom letters under exclusivity, where the
    product's cubes are cut to those letters: `a`'s and `b`'s cubes also read others)."""
    from ltlcraft.logic.exclusive import restrict  # exclusive imports expand, which imports us

    product = intersect(a, b)
    return not is_empty(restrict(product) if exclusive else product)


_LITERAL = frozenset({Op.TRUE, Op.FALSE, Op.AP, Op.NOT})
_CLASS_OPS = {"safety": frozenset({Op.G, Op.R, Op.W}), "guarantee": frozenset({Op.F, Op.U, Op.M})}


@functools.lru_cache(maxsize=1 << 14)
def _syntactic(f: Formula, kind: str) -> bool:
    if f.op in _LITERAL:
        return True
    if f.op in (Op.AND, Op.OR, Op.X) or f.op in _CLASS_OPS[kind]:
        return all(_syntactic(x, kind) for x in f.args)
    return False


def is_safety(f: Formula) -> bool:
    """Syntactic safety (NNF): Boolean operators, X, G, R and W only over literals."""
    return _syntactic(f, "safety")


def is_guarantee(f: Formula) -> bool:
    """Syntactic guarantee (NNF): Boolean operators, X, F, U and M only over literals."""
    return _syntactic(f, "guarantee")


@functools.lru_cache(maxsize=1 << 14)
def is_obligation(f: Formula) -> bool:
    """Syntactic obligation (Černá & Pelánek): an and/or/X combination of syntactic safety and
    syntactic guarantee formulas (input in NNF). Its language is recognised by a weak DBA."""
    if is_safety(f) or is_guarantee(f):
        return True
    return f.op in (Op.AND, Op.OR, Op.X) and all(is_obligation(x) for x in f.args)


def minimal_wdba(aut: Buchi, negation: Callable[[], Buchi] | None,
                 exclusive: bool, at_most: int = MAX_SUBSETS) -> Buchi | None:
    """The minimal weak DBA equivalent to `aut`, or None when the subset construction is too
    large, the language is no obligation, or the DBA has more than `at_most` states (checked
    before the costly language checks).

    Words of `aut` the DBA would miss are searched for directly; words it would accept wrongly
    are searched for with `negation()` (the automaton of the complement language). `negation`
    is None when the language is known to be an obligation: then the DBA is right by
    construction (Dax, Eisinger, Klaedtke; Spot's `minimize_obligation` skips both checks for
    syntactic obligations too).
    """
    letters = Letters(aut, exclusive)
    if not letters.feasible:
        return None
    subset_automaton = _subsets(aut, letters)
    if subset_automaton is None:
        return None
    delta, subsets = subset_automaton
    # A known obligation cannot disagree: one cycle per SCC decides.
    color = _colors(aut, delta, subsets, letters, MAX_PROBES if negation is not None else 1)
    if color is None:
        return None
    cls, count = _minimize(delta, color)
    result = _build(aut, letters, delta, cls, count, color, flip=False)
    if result.n_states > at_most:
        return None
    if negation is None:
        return result  # an obligation's weak DBA is right by construction (as in Spot)
    complement = _build(aut, letters, delta, cls, count, color, flip=True)
    # Weak, deterministic and complete, so flipping acceptance complements exactly.
    if _meet(complement, aut, exclusive) or _meet(result, negation(), exclusive):
        return None
    return result
