"""Print formulas for other tools: Spin's `spin -f` syntax and the LBT prefix syntax.

(Spot syntax is `str(f)` itself.) Spin has no `W`, `M`, `xor` and reads `U` left-associatively,
so `to_spin` rewrites those operators and parenthesises every binary operand.
LBT names atoms `p0 p1 ...` in the sorted order of the formula's atom names.
"""
from __future__ import annotations

import functools
import re

from ltlcraft.logic.formula import Formula, Op
from ltlcraft.logic.parse import as_formula

_SPIN_BINARY = {Op.AND: "&&", Op.OR: "||", Op.IMPLIES: "->", Op.EQUIV: "<->", Op.U: "U", Op.R: "V"}
_SPIN_UNARY = {Op.NOT: "!", Op.X: "X", Op.F: "<>", Op.G: "[]"}


_SPIN_NAME = re.compile(r"[a-z][a-zA-Z0-9_]*\Z")


def _spin_name(f: Formula) -> str:
    """Spin's lexer reads a lowercase letter then letters, digits and `_`; true/false are constants."""
    name = f.name or ""
    if not _SPIN_NAME.match(name) or name in ("true", "false"):
        msg = f"atomic proposition {name!r} cannot be written in Spin syntax (use lowercase snake_case)"
        raise ValueError(msg)
    return name


def _spin_node(f: Formula, text: dict[Formula, str]) -> str:
    """Spin text of one node, given the Spin text of its operands."""
    op = f.op
    if op is Op.TRUE:
        return "true"
    if op is Op.FALSE:
        return "false"
    if op is Op.AP:
        return _spin_name(f)
    a = [text[x] for x in f.args]
    if op is Op.W:  # a W b = [] a || (a U b)
        return f"([]{a[0]} || ({a[0]} U {a[1]}))"
    if op is Op.M:  # a M b = b U (a && b)
        return f"({a[1]} U ({a[0]} && {a[1]}))"
    if op is Op.XOR:
        return f"!({a[0]} <-> {a[1]})"
    if op in _SPIN_UNARY:
        # Operands are atoms, parenthesised binaries or unaries: self-delimiting.
        return _SPIN_UNARY[op] + a[0]
    return "(" + f" {_SPIN_BINARY[op]} ".join(a) + ")"


@functools.lru_cache(maxsize=4096)
def to_spin(f: Formula | str) -> str:
    """`f` in Spin's LTL syntax (`[] <> U V X ! && || -> <->`), fully parenthesised.

    Rewrites `a W b` to `[]a || (a U b)`, `a M b` to `b U (a && b)` and `a xor b` to `!(a <-> b)`.
    Atoms must be lowercase identifiers (Spin's rule); others raise ValueError. Iterative over
    the subformulas, children first, so deep formulas are fine. A string `f` is parsed first.
    """
    f = as_formula(f)
    text: dict[Formula, str] = {}
    for sub in f.subformulas():
        text[sub] = _spin_node(sub, text)
    return text[f]


_LBT = {
    Op.NOT: "!", Op.X: "X", Op.F: "F", Op.G: "G", Op.AND: "&", Op.OR: "|", Op.XOR: "^",
    Op.IMPLIES: "i", Op.EQUIV: "e", Op.U: "U", Op.R: "V", Op.W: "W", Op.M: "M",
}


def to_lbt(f: Formula | str) -> str:
    """`f` in LBT prefix syntax, atoms renamed `p0 p1 ...` by sorted name: `G i p0 V p1 ! p2`
    (a string `f` is parsed first)."""
    f = as_formula(f)
    index = {name: i for i, name in enumerate(sorted(f.atoms()))}
    out: list[str] = []
    stack = [f]  # pre-order walk with an explicit stack (deep formulas are fine)
    while stack:
        g = stack.pop()
        if g.op is Op.TRUE:
            out.append("t")
        elif g.op is Op.FALSE:
            out.append("f")
        elif g.op is Op.AP:
            assert g.name is not None  # an atom has a name
            out.append(f"p{index[g.name]}")
        else:
            # Unary: one symbol; binary: one; n-ary &/| as nested binary ones: `& & a b c`.
            out.extend([_LBT[g.op]] * max(1, len(g.args) - 1))
            stack.extend(reversed(g.args))
    return " ".join(out)

