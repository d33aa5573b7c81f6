"""The lasso oracle: hand-checked cases, a definitional reference, and the classic semantic laws."""
from __future__ import annotations

import random
from collections.abc import Callable, Sequence

import pytest
from strategies import random_formula, random_word

from ltlcraft.logic.formula import (
    FALSE, TRUE, And, Equiv, F, Formula, G, Implies, M, Not, Op, Or, R, U, W, X, Xor, ap,
)
from ltlcraft.logic.lasso import holds, truth_vector
from ltlcraft.logic.parse import parse, parse_word

HAND = [
    ("GF a", "cycle{a; !a}", True),
    ("FG a", "cycle{a; !a}", False),
    ("FG a", "!a; !a; cycle{a}", True),
    ("G a", "a; cycle{a; !a}", False),
    ("X X a", "b; cycle{b; a}", True),
    ("X X a", "b; cycle{a; b}", False),
    ("X X a", "b; b; cycle{a}", True),
    ("X a", "a; cycle{!a}", False),
    ("X X X a", "cycle{a; !a}", False),
    ("X X X X a", "cycle{a; !a}", True),
    ("a U b", "a; a; cycle{b}", True),
    ("a U b", "a; !a; cycle{b}", False),
    ("a U b", "cycle{a; a; b}", True),
    ("a U b", "cycle{a}", False),
    ("a U b", "b; cycle{!a}", True),
    ("a R b", "cycle{b}", True),
    ("a R b", "b; a & b; cycle{!b}", True),
    ("a R b", "b; a; cycle{b}", False),
    ("a W b", "cycle{a}", True),
    ("a W b", "a; cycle{!a}", False),
    ("a M b", "cycle{b}", False),
    ("a M b", "b; cycle{a & b}", True),
    ("G(a -> F b)", "a; cycle{b; !b}", True),
    ("G(a -> F b)", "b; cycle{a}", False),
    ("G(a -> X b)", "cycle{a & b; b; a}", True),
    ("G(a -> X b)", "cycle{a & b; b; a; c}", False),
    ("F(a & X !a)", "a; cycle{a}", False),
    ("a xor b", "cycle{a & b}", False),
    ("a <-> b", "cycle{1}", True),
]


@pytest.mark.parametrize(("formula", "word", "expected"), HAND)
def test_hand_checked(formula: str, word: str, expected: bool) -> None:
    assert holds(parse(formula), *parse_word(word)) is expected


def test_truth_vector_marks_each_position() -> None:
    prefix, loop = parse_word("!a; a; cycle{!a; a}")
    assert truth_vector(parse("a"), prefix, loop) == 0b1010
    assert truth_vector(parse("X a"), prefix, loop) == 0b0101 | 0b0100  # position 3 wraps to 2
    assert truth_vector(parse("G F a"), prefix, loop) == 0b1111


def test_empty_loop_is_rejected() -> None:
    with pytest.raises(ValueError, match="non-empty"):
        holds(ap("a"), [frozenset()], [])


def _reference(f: Formula, prefix: Sequence[frozenset[str]], loop: Sequence[frozenset[str]]) -> bool:
    """LTL straight from the definitions: from any position, n successors visit every reachable one."""
    letters = [*prefix, *loop]
    n, start = len(letters), len(prefix)

    def run(i: int) -> list[int]:
        out = []
        for _ in range(n):
            out.append(i)
            i = i + 1 if i + 1 < n else start
        return out

    def at(g: Formula, i: int) -> bool:
        op, args = g.op, g.args
        if op in (Op.TRUE, Op.FALSE):
            return op is Op.TRUE
        if op is Op.AP:
            return g.name in letters[i]
        if op is Op.NOT:
            return not at(args[0], i)
        if op is Op.AND:
            return all(at(x, i) for x in args)
        if op is Op.OR:
            return any(at(x, i) for x in args)
        if op is Op.XOR:
            return at(args[0], i) != at(args[1], i)
        if op is Op.IMPLIES:
            return not at(args[0], i) or at(args[1], i)
        if op is Op.EQUIV:
            return at(args[0], i) == at(args[1], i)
        if op is Op.X:
            return at(args[0], run(i)[1] if n > 1 else start)
        p = run(i)
        if op is Op.F:
            return any(at(args[0], k) for k in p)
        if op is Op.G:
            return all(at(args[0], k) for k in p)
        g1, g2 = args[0], args[1]
        until = any(at(g2, p[k]) and all(at(g1, p[j]) for j in range(k)) for k in range(n))
        always = all(at(g1, k) for k in p)
        release = all(at(g2, p[k]) or any(at(g1, p[j]) for j in range(k)) for k in range(n))
        strong = any(at(g1, p[k]) and at(g2, p[k]) and all(at(g2, p[j]) for j in range(k)) for k in range(n))
        return {Op.U: until, Op.W: until or always, Op.R: release, Op.M: strong}[op]

    return at(f, 0)


def test_agrees_with_the_definitional_reference() -> None:
    rng = random.Random(7)
    for _ in range(3000):
        f = random_formula(rng, ("a", "b"), rng.randint(1, 12))
        prefix, loop = random_word(rng, ("a", "b"), max_prefix=3, max_loop=3)
        assert holds(f, prefix, loop) == _reference(f, prefix, loop), (f, prefix, loop)


Law = Callable[[Formula, Formula], tuple[Formula, Formula]]
LAWS: dict[str, Law] = {
    "F f = 1 U f": lambda f, g: (F(f), U(TRUE, f)),
    "G f = !F!f": lambda f, g: (G(f), Not(F(Not(f)))),
    "f R g = !(!f U !g)": lambda f, g: (R(f, g), Not(U(Not(f), Not(g)))),
    "f W g = (f U g) | G f": lambda f, g: (W(f, g), Or(U(f, g), G(f))),
    "f M g = g U (f & g)": lambda f, g: (M(f, g), U(g, And(f, g))),
    "f U g = g | (f & X(f U g))": lambda f, g: (U(f, g), Or(g, And(f, X(U(f, g))))),
    "f R g = g & (f | X(f R g))": lambda f, g: (R(f, g), And(g, Or(f, X(R(f, g))))),
    "f W g = g | (f & X(f W g))": lambda f, g: (W(f, g), Or(g, And(f, X(W(f, g))))),
    "f M g = g & (f | X(f M g))": lambda f, g: (M(f, g), And(g, Or(f, X(M(f, g))))),
    "F f = f | X F f": lambda f, g: (F(f), Or(f, X(F(f)))),
    "G f = f & X G f": lambda f, g: (G(f), And(f, X(G(f)))),
    "!X f = X !f": lambda f, g: (Not(X(f)), X(Not(f))),
    "f U g = (f W g) & F g": lambda f, g: (U(f, g), And(W(f, g), F(g))),
    "f xor g = !(f <-> g)": lambda f, g: (Xor(f, g), Not(Equiv(f, g))),
    "f -> g = !f | g": lambda f, g: (Implies(f, g), Or(Not(f), g)),
    "G(f & g) = G f & G g": lambda f, g: (G(And(f, g)), And(G(f), G(g))),
    "X(f U g) = X f U X g": lambda f, g: (X(U(f, g)), U(X(f), X(g))),
    "0 R f = G f": lambda f, g: (R(FALSE, f), G(f)),
}


@pytest.mark.parametrize("name", list(LAWS))
def test_semantic_laws_on_random_pairs(name: str) -> None:
    rng = random.Random(name)
    law = LAWS[name]
    for _ in range(300):
        f = random_formula(rng, ("a", "b", "c"), rng.randint(1, 8))
        g = random_formula(rng, ("a", "b", "c"), rng.randint(1, 8))
        left, right = law(f, g)
        for _ in range(8):
            word = random_word(rng)
            assert holds(left, *word) == holds(right, *word), (name, f, g, word)
