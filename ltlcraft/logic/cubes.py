"""Boolean edge labels as cubes: label expression trees read from automaton files, their
irredundant DNF over (pos, neg) bitmask cubes, and whether a set of cubes covers every letter.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence

Cube = tuple[int, int]  # (pos, neg) bitmasks, as in `Edge`
# A Boolean label tree: ("t",), ("f",), ("ap", key, token), ("not", e), ("and", a, b), ("or", a, b).
Expr = tuple[object, ...]


def to_cubes(e: Expr, index: Callable[[Expr], int], negate: bool = False) -> list[Cube]:
    """An irredundant DNF of `e` (negated if asked) as (pos, neg) cubes; `index` maps an ("ap", ...) leaf to its bit."""
    op = e[0]
    if op in ("t", "f"):
        return [(0, 0)] if (op == "t") != negate else []
    if op == "ap":
        bit = 1 << index(e)
        return [(0, bit)] if negate else [(bit, 0)]
    if op == "not":
        return to_cubes(e[1], index, not negate)  # type: ignore[arg-type]
    left = to_cubes(e[1], index, negate)  # type: ignore[arg-type]
    right = to_cubes(e[2], index, negate)  # type: ignore[arg-type]
    if (op == "and") != negate:
        return _irredundant([(p1 | p2, n1 | n2) for p1, n1 in left for p2, n2 in right])
    return _irredundant(left + right)


def _irredundant(cubes: list[Cube]) -> list[Cube]:
    """Drop contradictory, duplicate and subsumed cubes, keeping first-occurrence order."""
    live = [c for c in dict.fromkeys(cubes) if not c[0] & c[1]]

    def subsumed(c: Cube) -> bool:
        return any(d != c and d[0] & c[0] == d[0] and d[1] & c[1] == d[1] for d in live)

    return [c for c in live if not subsumed(c)]


def covers(cubes: Sequence[Cube]) -> bool:
    """Does the union of the cubes contain every letter? (Shannon expansion on one variable at a time.)"""
    if any(p == 0 and n == 0 for p, n in cubes):
        return True
    if not cubes:
        return False
    p, n = cubes[0]
    bit = (p | n) & -(p | n)
    hi = [(q & ~bit, m & ~bit) for q, m in cubes if not m & bit]
    lo = [(q & ~bit, m & ~bit) for q, m in cubes if not q & bit]
    return covers(hi) and covers(lo)
