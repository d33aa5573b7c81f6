"""Immutable, hash-consed LTL formulas with Spot's trivial identities applied at construction.

Structurally equal formulas are the same object, so `==` is identity and formulas can key dicts
cheaply. Build nodes only through the smart constructors below (`ap`, `Not`, `And`, `U`, ...).
"""
from __future__ import annotations

import enum
import operator
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import ClassVar


class Op(enum.IntEnum):
    """Operators; the value orders printing of operands in n-ary `&`/`|` only through `sort_key`."""

    FALSE = 0
    TRUE = 1
    AP = 2
    NOT = 3
    X = 4
    F = 5
    G = 6
    AND = 7
    OR = 8
    XOR = 9
    IMPLIES = 10
    EQUIV = 11
    U = 12
    R = 13
    W = 14
    M = 15


UNARY = frozenset({Op.NOT, Op.X, Op.F, Op.G})
TEMPORAL_BINARY = frozenset({Op.U, Op.R, Op.W, Op.M})
_SYMBOL = {
    Op.NOT: "!", Op.X: "X", Op.F: "F", Op.G: "G", Op.AND: " & ", Op.OR: " | ",
    Op.XOR: " xor ", Op.IMPLIES: " -> ", Op.EQUIV: " <-> ",
    Op.U: " U ", Op.R: " R ", Op.W: " W ", Op.M: " M ",
}
_BARE_AP = re.compile(r"(?:[a-zA-EH-WYZ_.]|[FGX][0-9])[a-zA-Z0-9_.]*\Z")
# Spot's keywords (spot/parsetl/scantl.ll): single-letter operators, `S` (since), xor, first_match.
_RESERVED = frozenset({"F", "G", "M", "R", "S", "U", "V", "W", "X", "xor", "first_match"})


def quote_needed(name: str) -> bool:
    """True when `name` cannot be written bare in Spot syntax (keyword, bad start, odd characters)."""
    return (
        not _BARE_AP.match(name)
        or name in _RESERVED
        or name.lower() in ("true", "false")
    )


@dataclass(frozen=True, slots=True, eq=False)
class Formula:
    """One interned node: operator, operands and, for atoms, the name. Compare with `is` or `==`."""

    op: Op
    args: tuple[Formula, ...]
    name: str | None
    size: int = field(compare=False)
    text: str = field(compare=False, repr=False)
    boolean: bool = field(compare=False, repr=False)
    depth: int = field(compare=False, repr=False)

    _table: ClassVar[dict[tuple[object, ...], Formula]] = {}

    def __str__(self) -> str:
        return self.text

    def __repr__(self) -> str:
        return f"Formula({self.text!r})"

    def __reduce__(self) -> tuple[object, ...]:
        # Pickling (process pools) must re-intern, or identity equality would break.
        return (_rebuild, (self.text,))

    @property
    def sort_key(self) -> tuple[int, str]:
        """Deterministic operand order for `&`/`|`: smaller formulas first, then by text."""
        return (self.size, self.text)

    @property
    def is_boolean(self) -> bool:
        """True when the formula has no temporal operator."""
        return self.boolean

    def atoms(self) -> frozenset[str]:
        """Names of the atomic propositions occurring in the formula (memoised per node: the
        translator's simplifications ask for the atoms of the same subformulas again and again)."""
        got = _ATOMS.get(self)
        if got is None:
            for g in self.subformulas():
                if g not in _ATOMS:
                    _ATOMS[g] = (frozenset((g.name,)) if g.name is not None
                                 else frozenset().union(*(_ATOMS[a] for a in g.args)))
            got = _ATOMS[self]
        return got

    def subformulas(self) -> list[Formula]:
        """All distinct subformulas, children before parents (a topological order).

        Iterative (an explicit stack), so formulas nested thousands deep are fine.
        """
        seen: dict[Formula, None] = {}
        stack: list[tuple[Formula, int]] = [(self, 0)]
        while stack:
            f, i = stack.pop()
            if i < len(f.args):
                stack.append((f, i + 1))
                child = f.args[i]
                if child not in seen:
                    stack.append((child, 0))
            elif f not in seen:
                seen[f] = None
        return list(seen)


_ATOMS: dict[Formula, frozenset[str]] = {}  # `Formula.atoms`, filled children first


def _rebuild(text: str) -> Formula:
    from ltlcraft.logic.parse import parse

    return parse(text)


def _operand(f: Formula) -> str:
    """Operand text, parenthesised unless it is an atom, a constant or a unary formula."""
    if f.op in UNARY or f.op is Op.AP or f.op in (Op.TRUE, Op.FALSE):
        return f.text
    return f"({f.text})"


def _unary_operand(op: Op, f: Formula) -> str:
    """Operand text after `X`/`F`/`G`/`!`, parenthesised where Spot's lexer would glue it on:
    constants (`X0` is an atom), and after `F` an atom named `alse...` (`False` is 0)."""
    glued = f.op in (Op.TRUE, Op.FALSE) or (op is Op.F and f.text[:4].lower() == "alse")
    if (f.op in UNARY or f.op is Op.AP) and not glued:
        return f.text
    return f"({f.text})"


def _quote(name: str) -> str:
    """`name` as Spot writes an atom: bare when possible, else in double quotes with `\\` escaped."""
    return '"' + name.replace("\\", "\\\\") + '"' if quote_needed(name) else name


def _make(op: Op, args: tuple[Formula, ...] = (), name: str | None = None) -> Formula:
    key = (op, name, *map(id, args))
    node = Formula._table.get(key)
    if node is not None:
        return node
    if op is Op.TRUE:
        text = "1"
    elif op is Op.FALSE:
        text = "0"
    elif op is Op.AP:
        assert name is not None
        text = _quote(name)
    elif op in UNARY:
        text = _SYMBOL[op] + _unary_operand(op, args[0])
    else:
        text = _SYMBOL[op].join(_operand(a) for a in args)
    size = 1 + sum(a.size for a in args)
    temporal = op in (Op.X, Op.F, Op.G) or op in TEMPORAL_BINARY
    depth = 1 + max((a.depth for a in args), default=0)
    node = Formula(op, args, name, size, text, not temporal and all(a.boolean for a in args), depth)
    Formula._table[key] = node
    return node


TRUE = _make(Op.TRUE)
FALSE = _make(Op.FALSE)


def ap(name: str) -> Formula:
    """The atomic proposition `name` (any string without a double quote)."""
    if not name or '"' in name:
        msg = f"invalid atomic proposition name {name!r}"
        raise ValueError(msg)
    return _make(Op.AP, (), name)


def Not(f: Formula) -> Formula:  # noqa: N802 - operator constructors read like the logic
    """!f, with !1=0, !0=1, !!f=f."""
    if f is TRUE:
        return FALSE
    if f is FALSE:
        return TRUE
    if f.op is Op.NOT:
        return f.args[0]
    return _make(Op.NOT, (f,))


def _nary(op: Op, unit: Formula, zero: Formula, args: tuple[Formula, ...]) -> Formula:
    flat: dict[Formula, None] = {}
    for a in args:
        if a is zero:
            return zero
        if a is unit:
            continue
        for b in a.args if a.op is op else (a,):
            flat[b] = None
    if not flat:
        return unit
    if len(flat) == 1:
        return next(iter(flat))
    return _make(op, tuple(sorted(flat, key=lambda f: f.sort_key)))


def And(*args: Formula) -> Formula:  # noqa: N802
    """n-ary conjunction: flattened, de-duplicated, sorted; 0 absorbs, 1 vanishes."""
    return _nary(Op.AND, TRUE, FALSE, args)


def Or(*args: Formula) -> Formula:  # noqa: N802
    """n-ary disjunction: flattened, de-duplicated, sorted; 1 absorbs, 0 vanishes."""
    return _nary(Op.OR, FALSE, TRUE, args)


def Xor(f: Formula, g: Formula) -> Formula:  # noqa: N802
    """f xor g, with f xor 0 = f, f xor 1 = !f, f xor f = 0; operands sorted (xor commutes)."""
    for a, b in ((f, g), (g, f)):
        if a is FALSE:
            return b
        if a is TRUE:
            return Not(b)
    if f is g:
        return FALSE
    a, b = sorted((f, g), key=lambda h: h.sort_key)
    return _make(Op.XOR, (a, b))


def Implies(f: Formula, g: Formula) -> Formula:  # noqa: N802
    """f -> g, with 1->g = g, 0->g = 1, f->1 = 1, f->0 = !f, f->f = 1."""
    if f is TRUE:
        return g
    if f is FALSE or g is TRUE or f is g:
        return TRUE
    if g is FALSE:
        return Not(f)
    return _make(Op.IMPLIES, (f, g))


def Equiv(f: Formula, g: Formula) -> Formula:  # noqa: N802
    """f <-> g, with f<->f = 1, 1<->g = g, 0<->g = !g; operands sorted (<-> commutes)."""
    for a, b in ((f, g), (g, f)):
        if a is TRUE:
            return b
        if a is FALSE:
            return Not(b)
    if f is g:
        return TRUE
    a, b = sorted((f, g), key=lambda h: h.sort_key)
    return _make(Op.EQUIV, (a, b))


def X(f: Formula) -> Formula:  # noqa: N802
    """Next: X1=1, X0=0."""
    if f is TRUE or f is FALSE:
        return f
    return _make(Op.X, (f,))


def F(f: Formula) -> Formula:  # noqa: N802
    """Eventually: F1=1, F0=0, FFf=Ff."""
    if f is TRUE or f is FALSE or f.op is Op.F:
        return f
    return _make(Op.F, (f,))


def G(f: Formula) -> Formula:  # noqa: N802
    """Always: G1=1, G0=0, GGf=Gf."""
    if f is TRUE or f is FALSE or f.op is Op.G:
        return f
    return _make(Op.G, (f,))


def U(f: Formula, g: Formula) -> Formula:  # noqa: N802
    """Strong until: f U 1 = 1, f U 0 = 0, 0 U g = g, f U f = f, 1 U g = F g."""
    if g is TRUE or g is FALSE or f is FALSE or f is g:
        return g
    if f is TRUE:
        return F(g)
    return _make(Op.U, (f, g))


def R(f: Formula, g: Formula) -> Formula:  # noqa: N802
    """Release: f R 1 = 1, f R 0 = 0, 1 R g = g, f R f = f, 0 R g = G g."""
    if g is TRUE or g is FALSE or f is TRUE or f is g:
        return g
    if f is FALSE:
        return G(g)
    return _make(Op.R, (f, g))


def W(f: Formula, g: Formula) -> Formula:  # noqa: N802
    """Weak until: f W 1 = 1, 0 W g = g, f W f = f, 1 W g = 1, f W 0 = G f."""
    if g is TRUE or f is TRUE:
        return TRUE
    if f is FALSE or f is g:
        return g
    if g is FALSE:
        return G(f)
    return _make(Op.W, (f, g))


def M(f: Formula, g: Formula) -> Formula:  # noqa: N802
    """Strong release: f M 0 = 0, 0 M g = 0, 1 M g = g, f M f = f, f M 1 = F f."""
    if g is FALSE or f is FALSE:
        return FALSE
    if f is TRUE or f is g:
        return g
    if g is TRUE:
        return F(f)
    return _make(Op.M, (f, g))


CONSTRUCTORS: dict[Op, Callable[..., Formula]] = {
    Op.NOT: Not, Op.X: X, Op.F: F, Op.G: G, Op.AND: And, Op.OR: Or, Op.XOR: Xor,
    Op.IMPLIES: Implies, Op.EQUIV: Equiv, Op.U: U, Op.R: R, Op.W: W, Op.M: M,
}


def rebuild(op: Op, args: tuple[Formula, ...]) -> Formula:
    """Apply the smart constructor of `op` to new operands (for tree rewriting)."""
    return CONSTRUCTORS[op](*args)


def with_operands(f: Formula, args: tuple[Formula, ...]) -> Formula:
    """`rebuild(f.op, args)`, or f itself when `args` are its own operands: every node is the
    output of its operator's smart constructor, which returns such a node unchanged, so
    rewrites leaving the operands alone need not flatten, sort and intern them again."""
    if len(args) == len(f.args) and all(map(operator.is_, args, f.args)):
        return f
    return CONSTRUCTORS[f.op](*args)
