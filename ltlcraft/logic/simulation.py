"""Direct-simulation reduction of TGBAs: quotient by simulation equivalence, and drop edges to
states simulated by a sibling edge on the same letter with at least the same marks.

r simulates q when every edge of q (letter, marks m, target q') is matched by an edge of r
(same letter, marks ⊇ m, target simulating q'); such a quotient keeps the language. The relation
is the greatest fixpoint computed by signature refinement (as in Spot): per letter, a state's
signature is the antichain of its maximal (marks, target class) pairs under the current order.
Labels are handled as truth tables over the letters (Python ints, one bit per letter).
"""
from __future__ import annotations

from collections.abc import Sequence
import functools
import operator
from functools import lru_cache

from ltlcraft.logic.buchi import Buchi, Edge, normalize

MAX_ATOMS = 12      # truth tables over 2^12 letters at most
MAX_ORDERED = 400   # above this many classes, only equal signatures are related (no order)

Element = tuple[int, int]               # (marks, target class)
Signature = frozenset[tuple[frozenset[Element], int]]   # (antichain, letters) pairs


@lru_cache(maxsize=None)
def _var_tables(k: int) -> tuple[int, ...]:
    """Truth table of each of k variables over the 2^k letters (bit ℓ set iff ℓ has var j)."""
    return tuple(sum(1 << letter for letter in range(1 << k) if letter >> j & 1)
                 for j in range(k))


class Letters:
    """The letter universe of an automaton and conversions between cubes and truth tables."""

    def __init__(self, aut: Buchi, exclusive: bool) -> None:
        self.exclusive = exclusive
        if exclusive:
            self.bits = [1 << i for i in range(len(aut.atoms))]
            self.size = len(self.bits)
        else:
            used = 0
            for out in aut.edges:
                for e in out:
                    used |= e.pos | e.neg
            self.bits = [1 << i for i in range(len(aut.atoms)) if used >> i & 1]
            self.size = 1 << len(self.bits)
            self.vars = _var_tables(len(self.bits)) if len(self.bits) <= MAX_ATOMS else ()
        self.full = (1 << self.size) - 1

    @property
    def feasible(self) -> bool:
        return self.exclusive or len(self.bits) <= MAX_ATOMS

    def table(self, e: Edge) -> int:
        """The set of letters read by the edge's cube."""
        if self.exclusive:
            return sum(1 << i for i, b in enumerate(self.bits) if e.matches(b))
        tt = self.full
        for j, b in enumerate(self.bits):
            if e.pos & b:
                tt &= self.vars[j]
            elif e.neg & b:
                tt &= ~self.vars[j]
        return tt

    def cubes(self, tt: int) -> list[tuple[int, int]]:
        """Cubes (pos, neg) whose union is exactly the letters of `tt` (an irredundant cover)."""
        if self.exclusive:
            return [(b, 0) for i, b in enumerate(self.bits) if tt >> i & 1]
        return [self._lift(c) for c in self._isop(tt, tt, len(self.bits))[0]]

    def _lift(self, cube: tuple[int, int]) -> tuple[int, int]:
        pos, neg = cube
        return (sum(b for j, b in enumerate(self.bits) if pos >> j & 1),
                sum(b for j, b in enumerate(self.bits) if neg >> j & 1))

    def _isop(self, lo: int, hi: int, k: int) -> tuple[list[tuple[int, int]], int]:
        """Minato–Morreale irredundant sum of products of some f with lo ⊆ f ⊆ hi, and f."""
        if lo == 0:
            return [], 0
        if hi == self.full:
            return [(0, 0)], self.full
        v = k - 1
        while v >= 0:
            var, shift = self.vars[v], 1 << v
            if any(((t & var) >> shift) != (t & ~var & self.full) for t in (lo, hi)):
                break
            v -= 1
        var, shift = self.vars[v], 1 << v

        def cof(t: int, value: int) -> int:
            if value:
                half = t & var
                return half | half >> shift
            half = t & ~var & self.full
            return half | half << shift

        lo0, lo1, hi0, hi1 = cof(lo, 0), cof(lo, 1), cof(hi, 0), cof(hi, 1)
        c0, r0 = self._isop(lo0 & ~hi1, hi0, v)
        c1, r1 = self._isop(lo1 & ~hi0, hi1, v)
        rest = (lo0 & ~r0) | (lo1 & ~r1)
        cs, rs = self._isop(rest, hi0 & hi1, v)
        bit = 1 << v
        cubes = [(p, n | bit) for p, n in c0] + [(p | bit, n) for p, n in c1] + cs
        return cubes, (r0 & ~var) | (r1 & var) | rs


def _regions(tables: Sequence[int]) -> list[tuple[int, list[int]]]:
    """Split the letters read by some edge into regions read by the same subset of edges."""
    parts: list[tuple[int, list[int]]] = []
    for i, tt in enumerate(tables):
        new = []
        rest = tt
        for region, members in parts:
            inside = region & tt
            if inside:
                new.append((inside, [*members, i]))
                rest &= ~inside
            if region & ~tt:
                new.append((region & ~tt, members))
        if rest:
            new.append((rest, [i]))
        parts = new
    return parts


def _antichain(elements: set[Element], up: Sequence[frozenset[int]]) -> frozenset[Element]:
    """Maximal elements: (m, c) ≤ (m', c') when m ⊆ m' and c' simulates c."""
    return frozenset(
        (m, c) for m, c in elements
        if not any((m2, c2) != (m, c) and m & ~m2 == 0 and c2 in up[c] for m2, c2 in elements)
    )


def _below(a: frozenset[Element], b: frozenset[Element], up: Sequence[frozenset[int]]) -> bool:
    """Every element of a is dominated by one of b."""
    return all(any(m & ~m2 == 0 and c2 in up[c] for m2, c2 in b) for m, c in a)


def _order(sigs: Sequence[Signature], up: Sequence[frozenset[int]]) -> list[frozenset[int]]:
    """For each new class, the new classes that simulate it (itself included)."""
    n = len(sigs)
    if n > MAX_ORDERED:
        return [frozenset((x,)) for x in range(n)]
    support = [functools.reduce(operator.or_, (letters for _, letters in sig), 0) for sig in sigs]
    result = []
    for x in range(n):
        above = [x]
        for y in range(n):
            if y == x or support[x] & ~support[y]:
                continue
            ok = True
            for chain, letters in sigs[x]:
                covered = 0
                for chain2, letters2 in sigs[y]:
                    if letters2 & letters and _below(chain, chain2, up):
                        covered |= letters2
                if letters & ~covered:
                    ok = False
                    break
            if ok:
                above.append(y)
        result.append(frozenset(above))
    return result


def reduce(aut: Buchi, exclusive: bool = False) -> Buchi:
    """The quotient of `aut` by direct-simulation equivalence, without dominated edges."""
    letters = Letters(aut, exclusive)
    if not letters.feasible or aut.n_edges == 0:
        return aut
    n = aut.n_states
    regions = [_regions([letters.table(e) for e in out]) for out in aut.edges]
    cls = [0] * n
    up: list[frozenset[int]] = [frozenset((0,))]
    while True:
        sigs_of_state = []
        for s, out in enumerate(aut.edges):
            merged: dict[frozenset[Element], int] = {}
            for region, members in regions[s]:
                chain = _antichain({(out[i].marks, cls[out[i].dst]) for i in members}, up)
                merged[chain] = merged.get(chain, 0) | region
            sigs_of_state.append(frozenset(merged.items()))
        ids: dict[Signature, int] = {}
        new_cls = [ids.setdefault(sig, len(ids)) for sig in sigs_of_state]
        sigs = list(ids)
        new_up = _order(sigs, up)
        # Stable: the signatures' class numbers and order are those they were computed with.
        if new_cls == cls and new_up == up:
            break
        cls, up = new_cls, new_up
    edges = []
    for sig in sigs:
        groups: dict[Element, int] = {}
        for chain, region in sig:
            for element in chain:
                groups[element] = groups.get(element, 0) | region
        edges.append(tuple(Edge(c, p, q, m) for (m, c), tt in sorted(groups.items())
                           for p, q in letters.cubes(tt)))
    return normalize(Buchi(aut.atoms, tuple(edges), aut.n_acc, aut.state_acc, aut.name,
                           cls[aut.initial]))
