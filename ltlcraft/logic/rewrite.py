"""Equivalence-preserving rewriting: negation normal form and size-reducing simplification.

`simplify` applies classic rules (Etessami & Holzmann 2000, Somenzi & Bloem 2000) bottom-up over
the formula DAG, memoised, so the translator can call it on every formula. Each rule is checked
against the lasso semantics on random words in tests/test_rewrite.py.
"""
from __future__ import annotations

import functools
from collections.abc import Callable

from ltlcraft.logic.formula import (
    FALSE,
    TEMPORAL_BINARY,
    TRUE,
    And,
    F,
    Formula,
    G,
    M,
    Not,
    Op,
    Or,
    R,
    U,
    W,
    X,
    rebuild,
    with_operands,
)
from ltlcraft.logic.implies import implies
from ltlcraft.logic.parse import as_formula

_LEAVES = frozenset({Op.TRUE, Op.FALSE, Op.AP})
_DUAL: dict[Op, Callable[..., Formula]] = {
    Op.AND: Or, Op.OR: And, Op.X: X, Op.F: G, Op.G: F, Op.U: R, Op.R: U, Op.W: M, Op.M: W}


@functools.lru_cache(maxsize=1 << 16)
def _nnf(f: Formula, negated: bool) -> Formula:
    """NNF of f (or of !f when `negated`): negations only on atoms, no xor / -> / <->."""
    op, args = f.op, f.args
    if op in _LEAVES:
        return Not(f) if negated else f
    if op is Op.NOT:
        return _nnf(args[0], not negated)
    if op is Op.IMPLIES:  # a -> b = !a | b
        a, b = args
        return (And if negated else Or)(_nnf(a, not negated), _nnf(b, negated))
    if op in (Op.XOR, Op.EQUIV):
        a, b = args
        differ = (op is Op.XOR) != negated  # a xor b = (a & !b) | (!a & b)
        return Or(And(_nnf(a, False), _nnf(b, differ)), And(_nnf(a, True), _nnf(b, not differ)))
    build = _DUAL[op] if negated else (lambda *xs: rebuild(op, xs))
    return build(*(_nnf(a, negated) for a in args))


_SHALLOW = 100  # deeper formulas are processed children-first, so memoised recursion stays shallow


def _bottom_up(f: Formula, *steps: Callable[[Formula], object]) -> None:
    """Run each memoised recursive `step` on every subformula of a deep `f`, children first, so that
    later calls recurse one level only: formulas nested thousands deep raise no RecursionError."""
    if f.depth > _SHALLOW:
        for sub in f.subformulas():
            for step in steps:
                step(sub)


def nnf(f: Formula) -> Formula:
    """Negation normal form using the dualities U/R, W/M, F/G, X/X; xor, -> and <-> are expanded."""
    _bottom_up(f, lambda g: _nnf(g, False), lambda g: _nnf(g, True))
    return _nnf(f, False)


# kind -> (operator that is always pure, operators pure when all their operands are). The other
# binary temporal operators are pure when their right operand is (e.g. a U e, a R u).
_PURITY = {
    "eventual": (Op.F, frozenset({Op.G, Op.X, Op.AND, Op.OR, Op.W})),
    "universal": (Op.G, frozenset({Op.F, Op.X, Op.AND, Op.OR, Op.M})),
}


@functools.lru_cache(maxsize=1 << 16)
def _pure(f: Formula, kind: str) -> bool:
    anchor, inherit = _PURITY[kind]
    op = f.op
    if op in (Op.TRUE, Op.FALSE) or op is anchor:
        return True
    if op in inherit:
        return all(_pure(x, kind) for x in f.args)
    if op in TEMPORAL_BINARY:
        return _pure(f.args[1], kind)
    return False


def is_eventual(f: Formula) -> bool:
    """Purely eventual (f ≡ F f): truth does not depend on any finite prefix being prepended."""
    _bottom_up(f, lambda g: _pure(g, "eventual"))
    return _pure(f, "eventual")


def is_universal(f: Formula) -> bool:
    """Purely universal (f ≡ G f): truth is preserved by dropping any finite prefix."""
    _bottom_up(f, lambda g: _pure(g, "universal"))
    return _pure(f, "universal")


def _group(
    args: list[Formula], op: Op, key: int, join: Callable[..., Formula],
) -> list[Formula]:
    """Merge operands `x op k` sharing operand `k` (index `key`) into one: `join(xs) op k`."""
    groups: dict[Formula, list[Formula]] = {}
    out: list[Formula] = []
    for x in args:
        if x.op is op:
            groups.setdefault(x.args[key], []).append(x.args[1 - key])
        else:
            out.append(x)
    for shared, others in groups.items():
        merged = join(*others)
        out.append(rebuild(op, (merged, shared) if key == 1 else (shared, merged)))
    return out


def _merge_unary(args: list[Formula], op: Op, join: Callable[..., Formula]) -> list[Formula]:
    """Merge all operands `op x` into one `op join(xs)` (e.g. Xa & Xb = X(a & b))."""
    inner = [x.args[0] for x in args if x.op is op]
    if len(inner) < 2:
        return args
    return [x for x in args if x.op is not op] + [rebuild(op, (join(*inner),))]


def _merge_twice(args: list[Formula], outer: Op, inner: Op, join: Callable[..., Formula]) -> list[Formula]:
    """Merge operands `outer inner x` (GFa | GFb = GF(a | b); FGa & FGb = FG(a & b))."""
    hits = [x for x in args if x.op is outer and x.args[0].op is inner]
    if len(hits) < 2:
        return args
    joined = rebuild(outer, (rebuild(inner, (join(*(x.args[0].args[0] for x in hits)),)),))
    return [x for x in args if x not in hits] + [joined]


def _merge_eventual(args: list[Formula]) -> list[Formula]:
    """Pull eventual disjuncts into an `F` one: F a | e = F(a | e) when e ≡ F e (e.g. FGa | GFb =
    F(Ga | GFb)). The tableau then waits in one state for either, instead of one per disjunct."""
    if not any(x.op is Op.F for x in args):
        return args
    inner = [x.args[0] if x.op is Op.F else x for x in args if x.op is Op.F or _pure(x, "eventual")]
    if len(inner) < 2:
        return args
    rest = [x for x in args if not (x.op is Op.F or _pure(x, "eventual"))]
    merged = [*rest, F(Or(*inner))]
    return merged if Or(*merged).size <= Or(*args).size else args  # never larger


# Operand pairs `G a | (a U b) = a W b` and duals: for each junction, the unary operator, the
# binary operators it absorbs, which operand of theirs must equal its own, and the result's.
_ABSORB = {
    Op.OR: (Op.G, ((Op.U, 0, W), (Op.W, 0, W), (Op.R, 1, R), (Op.M, 1, R))),
    Op.AND: (Op.F, ((Op.W, 1, U), (Op.U, 1, U), (Op.R, 0, M), (Op.M, 0, M))),
}


def _absorb(args: list[Formula], junction: Op) -> list[Formula]:
    """`G a | (a U b) = a W b`, `G a | (a W b) = a W b`, `G b | (a R b) = a R b`, `G b | (a M b) =
    a R b`, and dually `F b & (a W b) = a U b`, `F b & (a U b) = a U b`, `F a & (a R b) = a M b`,
    `F a & (a M b) = a M b` (Spot's rules): the unary operand disappears into the binary one."""
    unary, rules = _ABSORB[junction]
    inside = {x.args[0]: x for x in args if x.op is unary}
    if not inside:
        return args
    used: set[Formula] = set()
    out = []
    for x in args:
        for op, key, result in rules:
            if x.op is op and x.args[key] in inside:
                used.add(inside[x.args[key]])
                x = result(*x.args)
                break
        out.append(x)
    return [x for x in out if x not in used]


MAX_IMPLICATION_OPERANDS = 16  # larger junctions are not compared pairwise


def _implied(args: list[Formula], conj: bool) -> list[Formula]:
    """Operands without those another one makes redundant (syntactic implication): in a
    conjunction, x is dropped when some kept y ⇒ x, and y & x is 0 when y ⇒ !x; in a
    disjunction, x is dropped when x ⇒ some kept y, and y | x is 1 when !y ⇒ x. (The zero is
    returned as the only operand.)"""
    if len(args) < 2 or len(args) > MAX_IMPLICATION_OPERANDS:
        return args
    kept: list[Formula] = []
    for x in args:
        if conj:
            if any(implies(y, x) for y in kept):
                continue
            if any(implies(y, _nnf(x, True)) for y in kept):
                return [FALSE]
            kept = [y for y in kept if not implies(x, y)]
        else:
            if any(implies(x, y) for y in kept):
                continue
            if any(implies(_nnf(y, True), x) for y in kept):
                return [TRUE]
            kept = [y for y in kept if not implies(y, x)]
        kept.append(x)
    return kept


def _junction(f: Formula) -> Formula:
    """Rules for n-ary & and |."""
    conj = f.op is Op.AND
    join, zero = (And, FALSE) if conj else (Or, TRUE)
    args = list(f.args)
    present = set(args)
    if any(_nnf(x, True) in present for x in args):
        return zero  # a & !a = 0, a | !a = 1
    inner, absorbing = (Op.OR, Op.G) if conj else (Op.AND, Op.F)
    under_absorbing = {x.args[0] for x in args if x.op is absorbing}

    def redundant(x: Formula) -> bool:
        if x.op is inner and present.intersection(x.args):
            return True  # a & (a | b) = a
        return x in under_absorbing  # a & G a = G a, a | F a = F a

    args = _absorb(_implied([x for x in args if not redundant(x)], conj), f.op)
    if any(x.op is zero.op for x in args):
        return zero
    args = _merge_unary(args, Op.X, join)
    if conj:
        args = _merge_unary(args, Op.G, And)
        args = _merge_twice(args, Op.F, Op.G, And)
        args = _group(args, Op.U, 1, And)  # (a U c) & (b U c) = (a & b) U c
        args = _group(args, Op.W, 1, And)  # (a W c) & (b W c) = (a & b) W c
        args = _group(args, Op.R, 0, And)  # (a R b) & (a R c) = a R (b & c)
        args = _group(args, Op.M, 0, And)  # (a M b) & (a M c) = a M (b & c)
    else:
        args = _merge_eventual(_merge_unary(args, Op.F, Or))
        args = _merge_twice(args, Op.G, Op.F, Or)
        args = _group(args, Op.U, 0, Or)  # (a U b) | (a U c) = a U (b | c)
        args = _group(args, Op.W, 0, Or)  # (a W b) | (a W c) = a W (b | c)
        args = _group(args, Op.R, 1, Or)  # (a R c) | (b R c) = (a | b) R c
        args = _group(args, Op.M, 1, Or)  # (a M c) | (b M c) = (a | b) M c
    return join(*args)


# F / G -> (purity test, operator whose left operand F/G drops, operator F/G turns into a join).
_EVENTUALLY_ALWAYS = {
    Op.F: ("eventual", Op.U, Op.M, And),
    Op.G: ("universal", Op.R, Op.W, Or),
}


def _local(f: Formula) -> Formula:
    """One round of rules at the root of `f`, whose operands are already simplified."""
    op, a = f.op, f.args
    if op in (Op.AND, Op.OR):
        return _junction(f)
    if op is Op.X:
        return a[0] if _pure(a[0], "eventual") and _pure(a[0], "universal") else f  # X G F a = G F a
    if op in _EVENTUALLY_ALWAYS:
        pure, drop_left, merge, join = _EVENTUALLY_ALWAYS[op]
        x = a[0]
        if _pure(x, pure):
            return x  # F G F a = G F a; G F G a = F G a
        if x.op is Op.X:
            return X(rebuild(op, x.args))  # F X a = X F a; G X a = X G a
        if x.op is drop_left:
            return rebuild(op, (x.args[1],))  # F(a U b) = F b; G(a R b) = G b
        if x.op is merge:
            return rebuild(op, (join(*x.args),))  # F(a M b) = F(a & b); G(a W b) = G(a | b)
        return f
    if op in (Op.U, Op.R, Op.W, Op.M):
        g, h = a
        if _nnf(h, True) is g:  # !b U b = F b, !b R b = G b, !b W b = 1, !b M b = 0
            return {Op.U: F(h), Op.R: G(h), Op.W: TRUE, Op.M: FALSE}[op]
        closing = G(g) if op in (Op.U, Op.W) else F(g)
        if h.op is (Op.OR if op in (Op.U, Op.W) else Op.AND) and closing in h.args:
            # a U (b | G a) = a W (b | G a) = a W b; a R (b & F a) = a M (b & F a) = a M b
            rest = tuple(x for x in h.args if x is not closing)
            return (W(g, Or(*rest)) if op in (Op.U, Op.W) else M(g, And(*rest)))
        if implies(g, h) if op in (Op.U, Op.W) else implies(h, g):
            return h  # a U b = a W b = b if a ⇒ b; a R b = a M b = b if b ⇒ a
        if implies(_nnf(h, True), g) if op in (Op.U, Op.W) else implies(h, _nnf(g, True)):
            # !b ⇒ a: a holds until the first b: a U b = F b, a W b = 1;
            # b ⇒ !a: a never releases b: a R b = G b, a M b = 0.
            return {Op.U: lambda: F(h), Op.W: lambda: TRUE, Op.R: lambda: G(h),
                    Op.M: lambda: FALSE}[op]()
        if op in (Op.W, Op.M) and _pure(g, "eventual") and _pure(g, "universal"):
            # A suspendable s (s = F s = G s) holds everywhere or nowhere: s W b = s | b,
            # s M b = s & b (`suspend` has the U and R cases, which grow the formula).
            return (Or if op is Op.W else And)(g, h)
        if op is Op.U and _pure(h, "eventual"):
            return h  # a U e = e
        if op is Op.R and _pure(h, "universal"):
            return h  # a R u = u
        if g.op is Op.X and h.op is Op.X:
            return X(rebuild(op, (g.args[0], h.args[0])))  # (X a) U (X b) = X(a U b)
        if op is not Op.M and h.op is op and h.args[0] is g:
            return h  # a U (a U b) = a U b; same for R, W
        if op is not Op.M and g.op is op and g.args[1] is h:
            return g  # (a U b) U b = a U b; same for R, W
    return f


@functools.lru_cache(maxsize=1 << 16)
def _simplify(f: Formula) -> Formula:
    if f.op in _LEAVES or f.op is Op.NOT:
        return f
    node = with_operands(f, tuple(_simplify(x) for x in f.args))
    out = _local(node)
    return out if out is node else _simplify(out)


def _prepare(f: Formula) -> None:
    """Memoise, for the simplified form of `f`, everything the rules later ask of it."""
    g = _simplify(f)
    for h in (g, _simplify(g)):
        _pure(h, "eventual")
        _pure(h, "universal")
        _nnf(h, True)


def simplify(f: Formula | str) -> Formula:
    """An equivalent formula in NNF, never larger than nnf(f), after the size-reducing rules
    (a string `f` is parsed first)."""
    f = as_formula(f)
    n = nnf(f)
    _bottom_up(n, _prepare)
    return _simplify(n)

