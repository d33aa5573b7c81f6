"""State merging checked against the negation: merges that simulation alone cannot justify.

Merging states p and q (one state with the edges of both; edges into either go to it) only
adds words: every run of the automaton is still a run. It keeps the language exactly when
the merged automaton accepts no word of ¬f, i.e. when its product with an automaton of ¬f
is empty. The simulation quotient merges equivalent states only; here a pair where one state
simulates the other is merged whenever that product is empty (`G((p0 & Fp1) -> (((p2 &
X(!p1 U p3)) -> X(!p1 U (p3 & Fp4))) U p1))`: 12 states → 8, where Spot has 10). Merging
p and q maps the product's pairs (q, n) to (p, n), so every candidate searches one product,
whose edges are found once, on demand.
"""
from __future__ import annotations

from collections.abc import Callable

from ltlcraft.logic.buchi import Buchi, Edge, normalize
from ltlcraft.logic.expand import Alphabet
from ltlcraft.logic.letters import bit_indices
from ltlcraft.logic.properties import is_deterministic
from ltlcraft.logic.simreduce import simulation_order

MIN_STATES = 7  # smaller automata are left as they are: merges seldom pay there
MAX_STATES = 24  # nor larger ones
MAX_PRODUCT_EDGES = 20000  # a product explored beyond this many edges gives up


class _Product:
    """The product of an automaton with the negation's, its nodes a * width + n (a state of the
    automaton, n one of the negation), edges found on demand for any pair: a merge makes pairs
    reachable that were not. An edge carries both automata's marks (the negation's shifted
    past the automaton's)."""

    def __init__(self, aut: Buchi, negation: Buchi, alphabet: Alphabet) -> None:
        self.aut, self.negation, self.alphabet = aut, negation, alphabet
        self.width = negation.n_states
        self.full = (1 << (aut.n_acc + negation.n_acc)) - 1
        self.memo: dict[int, list[tuple[int, int]]] = {}
        self.size = 0

    def edges(self, v: int) -> list[tuple[int, int]]:
        """The (target node, marks) pairs leaving node v."""
        got = self.memo.get(v)
        if got is None:
            a, n = divmod(v, self.width)
            shift, width, cube = self.aut.n_acc, self.width, self.alphabet.cube
            got = self.memo[v] = [
                (e.dst * width + g.dst, e.marks | g.marks << shift)
                for e in self.aut.edges[a] for g in self.negation.edges[n]
                if cube(e.pos | g.pos, e.neg | g.neg) is not None]
            self.size += len(got)
        return got

    def nonempty(self, p: int, q: int) -> bool | None:
        """Whether the product, with its nodes (q, n) merged into (p, n), has a reachable
        accepting cycle (None: it grew too large to tell): Couvreur's on-the-fly SCC search,
        which stops as soon as the edges closing cycles in one component carry every mark."""
        width, full = self.width, self.full
        low, high, shift = q * width, (q + 1) * width, (q - p) * width  # q's nodes: low .. high - 1

        def successors(v: int) -> list[tuple[int, int]]:
            out = self.edges(v)
            if low <= v + shift < high:  # one of p's nodes: q's edges as well
                out = out + self.edges(v + shift)
            return [(w - shift, m) if low <= w < high else (w, m) for w, m in out]

        initial = self.aut.initial
        first = (p if initial == q else initial) * width + self.negation.initial
        rank = {first: 1}  # node -> DFS rank, 0 once its component is done
        roots = [[1, 0]]  # [rank, marks inside] of each open component
        arcs = [0]  # marks of the edge entering each open component's root
        active = [first]
        todo = [(first, iter(successors(first)))]
        while todo:
            if self.size > MAX_PRODUCT_EDGES:
                return None
            v, it = todo[-1]
            for w, m in it:
                r = rank.get(w)
                if r is None:
                    r = rank[w] = len(rank) + 1
                    roots.append([r, 0])
                    arcs.append(m)
                    active.append(w)
                    todo.append((w, iter(successors(w))))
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
    gives up) stays empty, each merge followed by `reduce`; the language is kept.

    Automata of fewer than MIN_STATES or more than MAX_STATES states are left as they are, and
    so are deterministic ones: after a word u leading to q, the merged state accepts p's
    words, which a deterministic automaton accepts after u only if L(p) ⊆ L(q); with p
    simulating q that means equal languages, which the simulation quotient has merged
    already but for their marks (over the 484 benchmark and 1,000 random formulas, with a
    bound of 4 states, skipping them lost one merge)."""
    if not MIN_STATES <= aut.n_states <= MAX_STATES or is_deterministic(aut):
        return aut
    neg: Buchi | None = None
    alphabet = Alphabet(aut.atoms, exclusive)
    while aut.n_states >= 2:
        pairs = _candidates(aut, exclusive)
        if not pairs:
            break
        if neg is None:
            neg = negation()
            if neg is None:
                break
        product = _Product(aut, neg, alphabet)
        for p, q in pairs:
            verdict = product.nonempty(p, q)
            if verdict is None:
                return aut
            if not verdict:
                aut = reduce(_merged(aut, p, q))
                break
        else:
            break
    return aut
