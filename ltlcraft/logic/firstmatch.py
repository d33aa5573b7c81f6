"""Translator-oriented rewriting: an eventuality whose target waits for a Boolean trigger is met
at the trigger's first occurrence (`F(b & e) = !b U (b & e)` for Boolean b and eventual e).

Why it holds: e ≡ F e is true at every position before one where it is true, so if b & e holds
at some j, it holds at the first b-position j0 ≤ j; and `x U (b & e)` likewise becomes
`(x & !b) U (b & e)`. The tableau of the right side is deterministic on b where the left side
guesses which b-position to use, and the U form meets `G !b | ...` in `simplify`'s
`G a | (a U b) = a W b`: `G!p | F(p & Fq)` becomes one state `!p W (p & Fq)` instead of two
branches. Like `suspend`, not part of `simplify`: the result is larger as a formula.
"""
from __future__ import annotations

import functools

from ltlcraft.logic.formula import TRUE, And, Formula, Not, Op, U, rebuild, with_operands
from ltlcraft.logic.rewrite import is_eventual, nnf


def _split(target: Formula) -> tuple[Formula, Formula] | None:
    """(b, e) when `target` is `b & e` with b the conjunction of its Boolean conjuncts and e
    that of its eventual ones (both non-trivial, nothing else); else None."""
    if target.op is not Op.AND:
        return None
    trigger = [y for y in target.args if y.boolean]
    rest = [y for y in target.args if not y.boolean]
    if not trigger or not rest or not all(is_eventual(y) for y in rest):
        return None
    return And(*trigger), And(*rest)


@functools.lru_cache(maxsize=1 << 14)
def first_match(f: Formula) -> Formula:
    """An equivalent NNF formula with the rule applied to every `F` and `U` (input in NNF).

    The pattern is recognised on the original operands: rewriting an operand first could hide
    that it is eventual (`F(a & F(b & Fc))`: the inner F is eventual, its U form is not).
    """
    if not f.args:
        return f
    if f.op is Op.G and f.args[0].op is Op.F:  # G F keeps its own construction (`suspend`)
        return rebuild(Op.G, (_inside(f.args[0]),))
    if f.op is Op.OR and sum(is_eventual(y) for y in f.args) > 1:
        # Eventual disjuncts are merged into one `F` by `simplify`, which waits for all of them
        # in one state: better than any of them met at its first occasion.
        return rebuild(Op.OR, tuple(_inside(y) if y.op is Op.F else first_match(y) for y in f.args))
    if f.op in (Op.F, Op.U):
        split = _split(f.args[-1])
        if split is not None:
            b, e = split
            left = TRUE if f.op is Op.F else first_match(f.args[0])
            return U(And(left, nnf(Not(b))), And(b, first_match(e)))
    return with_operands(f, tuple(first_match(y) for y in f.args))


def _inside(f: Formula) -> Formula:
    """`F x` with the rule applied inside x only."""
    return rebuild(Op.F, (first_match(f.args[0]),))
