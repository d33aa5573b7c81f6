"""Translator-oriented rewriting around `G F` and `F G` (Babiak et al., TACAS'12; Spot).

Under `G F` only infinitely many positions matter, so `X` and `F` can be dropped from
disjuncts, and an eventual conjunct e (e ≡ F e) splits off: GF(a & e) = GF a & GF e; dually
under `F G`. These rules do not always shrink the formula (so they are not in `simplify`), but
they remove the obligations a tableau would otherwise track position by position. A suspendable
left operand s of U or R (s ≡ F s ≡ G s) holds everywhere or nowhere, so `s U b = b | (s & F b)`
and `s R b = b & (s | G b)`; and it leaves `G` and `F`: `G(a | s) = G a | s`, `F(a & s) = F a & s`.
"""
from __future__ import annotations

import functools

from ltlcraft.logic.formula import And, F, Formula, G, Op, Or, X, rebuild, with_operands
from ltlcraft.logic.rewrite import is_eventual, is_universal

# For GF (resp. FG): the junction its argument is split over, the operators stripped from its
# operands, the purity that lets a conjunct (resp. disjunct) split off, and the other junction.
_RULES = {
    Op.F: (Op.OR, (Op.X, Op.F), is_eventual, Op.AND),
    Op.G: (Op.AND, (Op.X, Op.G), is_universal, Op.OR),
}


def _strip(f: Formula, ops: tuple[Op, ...]) -> Formula:
    while f.op in ops:
        f = f.args[0]
    return f


def _recurrence(inner: Op, x: Formula) -> Formula:
    """An equivalent of G F x (inner = F) or F G x (inner = G), x already rewritten."""
    junction, stripped, pure, other = _RULES[inner]
    outer = Op.G if inner is Op.F else Op.F
    join = Or if junction is Op.OR else And
    parts = [_strip(y, stripped) for y in (x.args if x.op is junction else (x,))]
    x2 = join(*parts)
    if x2.op is other:
        # GF(a & e1 & e2) = GF a & GF e1 & GF e2 for eventual e_i; dually FG(a | u) for universal.
        split: list[Formula] = []
        rest: list[Formula] = []
        for y in x2.args:
            (split if pure(y) else rest).append(y)
        if split:
            meet = And if other is Op.AND else Or
            pieces = [_recurrence(inner, y) for y in split]
            if rest:
                pieces.append(_recurrence(inner, meet(*rest)))
            return meet(*pieces)
    if x2 is not x and x2.op in (Op.X, Op.F, Op.G, junction):
        return _recurrence(inner, x2)
    unary = F if inner is Op.F else G
    wrap = G if outer is Op.G else F
    return wrap(unary(x2))


@functools.lru_cache(maxsize=1 << 14)
def suspend(f: Formula) -> Formula:
    """An equivalent NNF formula with the G F / F G rules applied everywhere (input in NNF)."""
    if not f.args:
        return f
    if f.op in (Op.G, Op.F) and f.args[0].op is (Op.F if f.op is Op.G else Op.G):
        return _recurrence(f.args[0].op, suspend(f.args[0].args[0]))
    if f.op is Op.G and f.args[0].op is Op.AND:
        return And(*(suspend(G(y)) for y in f.args[0].args))  # G(a & b) = G a & G b
    if f.op is Op.F and f.args[0].op is Op.OR:
        return Or(*(suspend(F(y)) for y in f.args[0].args))  # F(a | b) = F a | F b
    if f.op in (Op.G, Op.F) and f.args[0].op is Op.X:
        return X(suspend(rebuild(f.op, f.args[0].args)))  # G X a = X G a, F X a = X F a
    junction = Op.OR if f.op is Op.G else Op.AND
    if f.op in (Op.G, Op.F) and f.args[0].op is junction:
        # G(a | s) = G a | s and F(a & s) = F a & s for suspendable s (everywhere or nowhere).
        parts = f.args[0].args
        pulled = [y for y in parts if is_eventual(y) and is_universal(y)]
        if pulled and len(pulled) < len(parts):
            rest = rebuild(junction, tuple(y for y in parts if y not in pulled))
            join = Or if f.op is Op.G else And
            return join(suspend(rebuild(f.op, (rest,))), *(suspend(y) for y in pulled))
    if f.op in (Op.U, Op.R) and is_eventual(f.args[0]) and is_universal(f.args[0]):
        # A suspendable s (s = F s = G s) holds everywhere or nowhere, so s U b = b | (s & F b)
        # and s R b = b & (s | G b): `GFa U G(GFb U Xc)` needs no state waiting for each U.
        s, b = (suspend(y) for y in f.args)
        if f.op is Op.U:
            return Or(b, And(s, suspend(F(b))))
        return And(b, Or(s, suspend(G(b))))
    return with_operands(f, tuple(suspend(y) for y in f.args))
