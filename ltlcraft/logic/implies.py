"""Syntactic implication between LTL formulas in NNF (Somenzi & Bloem, CAV'00; Spot's rules).

`implies(f, g)` is a sound, incomplete test of f ⇒ g (on every word, at position 0): True only
when a rule proves it. Boolean formulas are compared by their truth tables; temporal ones by
structural rules such as `G a ⇒ a`, `a ⇒ F a`, `(a U b) ⇒ g if a ⇒ g and b ⇒ g`, and purity:
an eventual g (g ≡ F g) holds wherever it holds later, so `F f ⇒ g` when f ⇒ g; a universal
f (f ≡ G f) holds from wherever it holds on, so `f ⇒ G g` when f ⇒ g. `simplify` uses it to
drop implied conjuncts and implying disjuncts.
"""
from __future__ import annotations

import functools

from ltlcraft.logic.formula import TRUE, And, Formula, Op

MAX_TABLE_ATOMS = 10  # Boolean formulas over more atoms are compared structurally only
MAX_DEPTH = 40        # deeper formulas are only compared for identity (bounded recursion)


@functools.lru_cache(maxsize=1 << 16)
def _table(f: Formula, atoms: tuple[str, ...]) -> int:
    """Truth table of the Boolean NNF formula f over `atoms` (bit ℓ: letter ℓ satisfies f)."""
    k = len(atoms)
    full = (1 << (1 << k)) - 1
    op = f.op
    if op is Op.TRUE:
        return full
    if op is Op.FALSE:
        return 0
    if op is Op.AP or op is Op.NOT:
        name = f.name if op is Op.AP else f.args[0].name
        j = atoms.index(name or "")
        var = sum(1 << letter for letter in range(1 << k) if letter >> j & 1)
        return var if op is Op.AP else full & ~var
    tables = [_table(x, atoms) for x in f.args]
    if op is Op.AND:
        return functools.reduce(lambda a, b: a & b, tables)
    return functools.reduce(lambda a, b: a | b, tables)


def _boolean_implies(f: Formula, g: Formula) -> bool:
    atoms = tuple(sorted(f.atoms() | g.atoms()))
    if len(atoms) > MAX_TABLE_ATOMS:
        return False
    return _table(f, atoms) & ~_table(g, atoms) == 0


def _eventual(f: Formula) -> bool:
    from ltlcraft.logic.rewrite import is_eventual  # rewrite imports this module
    return is_eventual(f)


def _universal(f: Formula) -> bool:
    from ltlcraft.logic.rewrite import is_universal
    return is_universal(f)


@functools.lru_cache(maxsize=1 << 16)
def implies(f: Formula, g: Formula) -> bool:  # noqa: PLR0911, PLR0912 - one rule per case
    """A proof that f ⇒ g was found (both in NNF); False means unknown, not refuted."""
    if f is g or g is TRUE or f.op is Op.FALSE:
        return True
    if f.depth > MAX_DEPTH or g.depth > MAX_DEPTH:
        return False
    if f.boolean and g.boolean:
        return _boolean_implies(f, g)
    # Exact decompositions first: f ⇒ g1 & g2 iff both; f1 | f2 ⇒ g iff both.
    if g.op is Op.AND:
        return all(implies(f, y) for y in g.args)
    if f.op is Op.OR:
        return all(implies(x, g) for x in f.args)
    if g.op is Op.OR and any(implies(f, y) for y in g.args):
        return True
    if f.op is Op.AND and any(implies(x, g) for x in f.args):
        return True
    if _by_right(f, g):
        return True
    return _by_left(f, g)


def _by_right(f: Formula, g: Formula) -> bool:  # noqa: PLR0911 - one rule per operator
    """Rules by the operator of g."""
    op, args = g.op, g.args
    if op is Op.F:
        return implies(f, args[0]) or (f.op in (Op.F, Op.U) and implies(f.args[-1], args[0]))
    if op is Op.G:
        if f.op is Op.G and implies(f.args[0], args[0]):
            return True
        return _universal(f) and implies(f, args[0])
    if op is Op.X:
        if f.op is Op.X:
            return implies(f.args[0], args[0])
        return _universal(f) and implies(f, args[0])
    if op in (Op.U, Op.W):
        g1, g2 = args
        if implies(f, g2):
            return True
        if f.op is Op.U or (op is Op.W and f.op is Op.W):
            return implies(f.args[0], g1) and implies(f.args[1], g2)
        return op is Op.W and f.op is Op.G and implies(f.args[0], g1)
    if op in (Op.R, Op.M):
        g1, g2 = args
        if implies(f, And(g1, g2)):
            return True
        if f.op is Op.M or (op is Op.R and f.op is Op.R):
            return implies(f.args[0], g1) and implies(f.args[1], g2)
        return op is Op.R and f.op is Op.G and implies(f.args[0], g2)
    return False


def _by_left(f: Formula, g: Formula) -> bool:  # noqa: PLR0911 - one rule per operator
    """Rules by the operator of f."""
    op, args = f.op, f.args
    if op is Op.G:
        return implies(args[0], g)
    if op in (Op.R, Op.M):
        return implies(args[1], g)
    if op in (Op.U, Op.W):
        if implies(args[0], g) and implies(args[1], g):
            return True
        return op is Op.U and _eventual(g) and implies(args[1], g)
    if op is Op.F or op is Op.X:
        return _eventual(g) and implies(args[0], g)
    return False
