"""Edge labels as truth tables: Python ints with one bit per letter of an automaton's alphabet.

Non-exclusive letters are the 2^k valuations of the k atoms its edges mention (k ≤ MAX_ATOMS);
exclusive letters are its atoms themselves. Truth tables make union, intersection and
inclusion of labels single integer operations; `cubes` turns one back into edge labels.
"""
from __future__ import annotations

import functools
import operator
from functools import cache

import numpy as np

from ltlcraft.logic.buchi import Buchi, Edge, normalize

MAX_ATOMS = 12  # truth tables over 2^12 letters at most
NUMPY_BITS = 128  # longer bitmasks are unpacked by numpy (3x faster at 1024 bits)


@cache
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
            self.names = list(aut.atoms)
            self.size = len(self.bits)
        else:
            used = 0
            for out in aut.edges:
                for e in out:
                    used |= e.pos | e.neg
            self.bits = [1 << i for i in range(len(aut.atoms)) if used >> i & 1]
            self.names = [aut.atoms[i] for i in range(len(aut.atoms)) if used >> i & 1]
            self.size = 1 << len(self.bits)
            self.vars = _var_tables(len(self.bits)) if len(self.bits) <= MAX_ATOMS else ()
        self.full = (1 << self.size) - 1
        self._tables: dict[tuple[int, int], int] = {}
        self._cubes: dict[int, tuple[tuple[int, int], ...]] = {}

    @property
    def feasible(self) -> bool:
        """Whether the letters can be enumerated (exclusive, or at most MAX_ATOMS atoms)."""
        return self.exclusive or len(self.bits) <= MAX_ATOMS

    def table(self, e: Edge) -> int:
        """The set of letters read by the edge's cube (memoised per cube)."""
        key = (e.pos, e.neg)
        tt = self._tables.get(key)
        if tt is not None:
            return tt
        if self.exclusive:
            tt = sum(1 << i for i, b in enumerate(self.bits) if e.matches(b))
        else:
            tt = self.full
            for j, b in enumerate(self.bits):
                if e.pos & b:
                    tt &= self.vars[j]
                elif e.neg & b:
                    tt &= ~self.vars[j]
        self._tables[key] = tt
        return tt

    def letter(self, tt: int) -> int:
        """The first letter of the non-empty set `tt`, as a bitmask over the automaton's atoms."""
        first = (tt & -tt).bit_length() - 1
        if self.exclusive:
            return self.bits[first]
        return sum(b for j, b in enumerate(self.bits) if first >> j & 1)

    def cubes(self, tt: int) -> tuple[tuple[int, int], ...]:
        """Cubes (pos, neg) whose union is exactly the letters of `tt` (an irredundant cover),
        memoised per table: a reduction asks for the same labels on many states."""
        got = self._cubes.get(tt)
        if got is None:
            if self.exclusive:
                got = tuple((b, 0) for i, b in enumerate(self.bits) if tt >> i & 1)
            elif not self.bits or self.bits[-1] == 1 << len(self.bits) - 1:
                got = _cover(len(self.bits), tt)  # the atoms 0 .. k-1: variable j is atom j
            else:
                got = tuple(self._lift(c) for c in _cover(len(self.bits), tt))
            self._cubes[tt] = got
        return got

    def _lift(self, cube: tuple[int, int]) -> tuple[int, int]:
        pos, neg = cube
        return (sum(b for j, b in enumerate(self.bits) if pos >> j & 1),
                sum(b for j, b in enumerate(self.bits) if neg >> j & 1))



@functools.lru_cache(maxsize=1 << 16)
def _cover(k: int, tt: int) -> tuple[tuple[int, int], ...]:
    """The irredundant cover of truth table `tt` over k variables, as cubes over variable bits
    (memoised: simulation and subset constructions ask for the same labels again and again)."""
    return tuple(_isop(tt, tt, k, _var_tables(k), (1 << (1 << k)) - 1)[0])


def _isop(lo: int, hi: int, k: int, tables: tuple[int, ...],
          full: int) -> tuple[list[tuple[int, int]], int]:
    """Minato–Morreale irredundant sum of products of some f with lo ⊆ f ⊆ hi, and f."""
    if lo == 0:
        return [], 0
    if hi == full:
        return [(0, 0)], full
    v = k - 1
    while v >= 0:
        var, shift = tables[v], 1 << v
        if any(((t & var) >> shift) != (t & ~var & full) for t in (lo, hi)):
            break
        v -= 1
    var, shift = tables[v], 1 << v

    def cof(t: int, value: int) -> int:
        if value:
            half = t & var
            return half | half >> shift
        half = t & ~var & full
        return half | half << shift

    lo0, lo1, hi0, hi1 = cof(lo, 0), cof(lo, 1), cof(hi, 0), cof(hi, 1)
    c0, r0 = _isop(lo0 & ~hi1, hi0, v, tables, full)
    c1, r1 = _isop(lo1 & ~hi0, hi1, v, tables, full)
    rest = (lo0 & ~r0) | (lo1 & ~r1)
    cs, rs = _isop(rest, hi0 & hi1, v, tables, full)
    bit = 1 << v
    cubes = [(p, n | bit) for p, n in c0] + [(p | bit, n) for p, n in c1] + cs
    return cubes, (r0 & ~var) | (r1 & var) | rs


def merge_edges(aut: Buchi) -> Buchi:
    """The same automaton with the edges sharing a source, target and marks written as one
    irredundant cover of their labels' union (degeneralisation copies edges per level);
    `normalize`d."""
    if all(len({(e.dst, e.marks) for e in out}) == len(out) for out in aut.edges):
        return normalize(aut)  # nothing to merge
    letters = Letters(aut, exclusive=False)
    if not letters.feasible:
        return aut
    edges = []
    for out in aut.edges:
        groups: dict[tuple[int, int], list[Edge]] = {}
        for e in out:
            groups.setdefault((e.dst, e.marks), []).append(e)
        new: list[Edge] = []
        for (dst, marks), same in groups.items():
            if len(same) == 1:
                new += same
                continue
            tt = functools.reduce(operator.or_, map(letters.table, same))
            new += [Edge(dst, p, n, marks) for p, n in letters.cubes(tt)]
        edges.append(tuple(new))
    return normalize(Buchi(aut.atoms, tuple(edges), aut.n_acc, aut.state_acc, aut.name, aut.initial))


def regions(tables: dict[int, int]) -> list[tuple[int, int]]:
    """Split the letters read by some edge into regions read by the same set of edges.

    `tables` maps each distinct label (truth table) to the set of edges reading it, a bitmask
    (of edge indices, or of anything one edge stands for); each region comes with the union of
    the sets reading it, in a deterministic order. Two ways, whichever costs less: refine a
    partition table by table (cheap for few tables), or give each letter the set of edges
    reading it and group letters by that set (cheap when tables are small: many edges with
    narrow labels).
    """
    by_letter = sum(tt.bit_count() for tt in tables)
    return _by_letters(tables) if by_letter < len(tables) ** 2 else _by_refinement(tables)


def _by_refinement(same: dict[int, int]) -> list[tuple[int, int]]:
    parts: list[tuple[int, int]] = []
    covered = 0  # the union of the parts: a table disjoint from it is a part as it is
    for tt, indices in same.items():
        if not tt & covered:
            parts.append((tt, indices))
            covered |= tt
            continue
        covered |= tt
        new = []
        rest = tt
        for region, members in parts:
            inside = region & tt
            if inside:
                new.append((inside, members | indices))
                rest &= ~inside
                if inside != region:
                    new.append((region & ~tt, members))
            else:
                new.append((region, members))
        if rest:
            new.append((rest, indices))
        parts = new
    return parts


def _by_letters(same: dict[int, int]) -> list[tuple[int, int]]:
    readers: dict[int, int] = {}  # letter -> edges reading it
    for tt, indices in same.items():
        for letter in bit_indices(tt):
            readers[letter] = readers.get(letter, 0) | indices
    grouped: dict[int, int] = {}  # edges -> letters read by exactly those
    for letter, members in readers.items():
        grouped[members] = grouped.get(members, 0) | 1 << letter
    return [(region, members) for members, region in grouped.items()]


_BYTE_BITS = tuple([i for i in range(8) if m >> i & 1] for m in range(256))


def bit_indices(mask: int) -> list[int]:
    """The positions of the set bits of `mask`, in increasing order (masks below 256, most
    of them, from a table; sparse ones bit by bit, long dense ones unpacked by numpy, short
    dense ones through their binary text)."""
    if mask < 256:
        return _BYTE_BITS[mask][:]  # a copy: the caller owns the list
    length, count = mask.bit_length(), mask.bit_count()
    if count <= 8 or count * 16 <= length:
        out = []
        while mask:
            low = mask & -mask
            out.append(low.bit_length() - 1)
            mask ^= low
        return out
    if length > NUMPY_BITS:
        packed = np.frombuffer(mask.to_bytes((length + 7) // 8, "little"), dtype=np.uint8)
        return np.flatnonzero(np.unpackbits(packed, bitorder="little")).tolist()
    return [i for i, bit in enumerate(reversed(bin(mask))) if bit == "1"]
