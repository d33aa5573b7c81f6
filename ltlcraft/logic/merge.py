"""State merging checked against the negation: merges that simulation alone cannot justify.

Merging states p and q (one state with the edges of both; edges into either go to it) only
adds words: every run of the automaton is still a run. It keeps the language exactly when
the merged automaton accepts no word of ¬f, i.e. when its product with an automaton of ¬f
is empty. The simulation quotient merges equivalent states only; here a pair where one state
simulates the other is merged whenever that product is empty (`G((p0 & Fp1) -> (((p2 &
X(!p1 U p3)) -> X(!p1 U (p3 & Fp4))) U p1))`: 12 states → 8, where Spot has 10). The
product of the automaton with ¬f's is built once per automaton; merging p and q maps its
states (q, n) to (p, n), so each candidate costs one search of that graph.
"""
from __future__ import annotations

from collections.abc import Callable

from ltlcraft.logic.buchi import Buchi, Edge, normalize
from ltlcraft.logic.expand import Alphabet
from ltlcraft.logic.letters import bit_indices
from ltlcraft.logic.simreduce import simulation_order

MAX_STATES = 24  # larger automata are left as they are
MAX_PRODUCT_EDGES = 20000  # nor those whose product with the negation has more edges

Product = list[list[list[tuple[int, int, int]]]]  # [a][n] -> (a', n', marks)


def _product(aut: Buchi, negation: Buchi, alphabet: Alphabet) -> Product | None:
    """Every state pair's product edges (both automata's marks, the negation's shifted past
    aut's), reachable or not: a merge makes other pairs reachable; None when too large."""
    shift = aut.n_acc
    out: Product = []
    count = 0
    for a_edges in aut.edges:
        row = []
        for n_edges in negation.edges:
            pairs = [(e.dst, g.dst, e.marks | g.marks << shift) for e in a_edges for g in n_edges
                     if alphabet.cube(e.pos | g.pos, e.neg | g.neg) is not None]
            count += len(pairs)
            row.append(pairs)
        out.append(row)
        if count > MAX_PRODUCT_EDGES:
            return None
    return out


def _nonempty(product: Product, start: tuple[int, int], full: int, p: int, q: int) -> bool:
    """Whether the product, with its pairs (q, n) merged into (p, n), has a reachable
    accepting cycle: Couvreur's on-the-fly SCC search, which stops as soon as the edges
    closing cycles in one component carry every mark."""
    width = len(product[0])
    rank: dict[int, int] = {}  # node -> DFS rank, 0 once its component is done
    roots: list[list[int]] = []  # [rank, marks inside] of each open component
    arcs: list[int] = []  # marks of the edge entering each open component's root
    active: list[int] = []
    first = start[0] * width + start[1]
    rank[first] = 1
    roots.append([1, 0])
    arcs.append(0)
    active.append(first)
    todo = [(first, iter(_edges(product, first, width, p, q)))]
    while todo:
        v, it = todo[-1]
        for w, m in it:
            r = rank.get(w)
            if r is None:
                r = rank[w] = len(rank) + 1
                roots.append([r, 0])
                arcs.append(m)
                active.append(w)
                todo.append((w, iter(_edges(product, w, width, p, q))))
                break
            if r:
                while r < roots[-1][0]:
                    m |= roots.pop()[1] | arcs.pop()
                roots[-1][1] |= m
                if roots[-1][1] & full == full:
                    return True
        else:
            todo.pop()
            if roots[-1][0] == rank[v]:
                roots.pop()
                arcs.pop()
                while True:
                    w = active.pop()
                    rank[w] = 0
                    if w == v:
                        break
    return False


def _edges(product: Product, v: int, width: int, p: int, q: int) -> list[tuple[int, int]]:
    """The merged product's edges (target node, marks) from node v = a * width + n."""
    a, n = divmod(v, width)
    edges = product[a][n] if a != p else product[p][n] + product[q][n]
    return [((p if a2 == q else a2) * width + n2, m) for a2, n2, m in edges]


def _merged(aut: Buchi, p: int, q: int) -> Buchi:
    """`aut` with q merged into p."""
    def to(s: int) -> int:
        return p if s == q else s
    edges = [tuple(Edge(to(e.dst), e.pos, e.neg, e.marks) for e in out) for out in aut.edges]
    edges[p] += edges[q]
    edges[q] = ()
    return normalize(Buchi(aut.atoms, tuple(edges), aut.n_acc, aut.state_acc, aut.name,
                           to(aut.initial)))


def _candidates(aut: Buchi, exclusive: bool) -> list[tuple[int, int]]:
    """Pairs (p, q) where p simulates q, both state-based alike for a state-based automaton."""
    order = simulation_order(aut, exclusive)
    if order is None:
        return []
    return [(p, q) for q, above in enumerate(order) for p in bit_indices(above)
            if p != q and (not aut.state_acc or aut.state_marks(p) == aut.state_marks(q))]


def merge_states(aut: Buchi, negation: Callable[[], Buchi | None], exclusive: bool,
                 reduce: Callable[[Buchi], Buchi]) -> Buchi:
    """`aut` with pairs of states in the simulation order merged while its product with the
    negation's automaton (`negation()`, asked for only when some pair is a candidate; None
    gives up) stays empty, each merge followed by `reduce`; the language is kept."""
    neg: Buchi | None = None
    alphabet = Alphabet(aut.atoms, exclusive)
    while 2 <= aut.n_states <= MAX_STATES:
        pairs = _candidates(aut, exclusive)
        if not pairs:
            break
        if neg is None:
            neg = negation()
            if neg is None:
                break
        product = _product(aut, neg, alphabet)
        if product is None:
            break
        full = (1 << (aut.n_acc + neg.n_acc)) - 1
        for p, q in pairs:
            start = (p if aut.initial == q else aut.initial, neg.initial)
            if not _nonempty(product, start, full, p, q):
                aut = reduce(_merged(aut, p, q))
                break
        else:
            break
    return aut
