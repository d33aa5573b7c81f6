"""NNF and simplification: every rule is a semantic law on random words, and rewriting keeps truth."""
from __future__ import annotations

import random
from collections.abc import Callable

import pytest
from hypothesis import given, settings
from strategies import formulas, lasso_words, random_formula, random_word

from ltlcraft.logic.formula import TRUE, And, F, Formula, G, M, Not, Op, Or, R, U, W, X, ap
from ltlcraft.logic.implies import implies
from ltlcraft.logic.lasso import holds
from ltlcraft.logic.parse import parse
from ltlcraft.logic.rewrite import is_eventual, is_universal, nnf, simplify

a, b, c = ap("a"), ap("b"), ap("c")
Build = Callable[[Formula, Formula, Formula], Formula]

# name -> (left side, right side); simplify must turn left(a, b, c) into right(a, b, c).
RULES: dict[str, tuple[Build, Build]] = {
    "(a U c) & (b U c) = (a & b) U c": (lambda x, y, z: And(U(x, z), U(y, z)), lambda x, y, z: U(And(x, y), z)),
    "(a W c) & (b W c) = (a & b) W c": (lambda x, y, z: And(W(x, z), W(y, z)), lambda x, y, z: W(And(x, y), z)),
    "(a R b) & (a R c) = a R (b & c)": (lambda x, y, z: And(R(x, y), R(x, z)), lambda x, y, z: R(x, And(y, z))),
    "(a M b) & (a M c) = a M (b & c)": (lambda x, y, z: And(M(x, y), M(x, z)), lambda x, y, z: M(x, And(y, z))),
    "(a U b) | (a U c) = a U (b | c)": (lambda x, y, z: Or(U(x, y), U(x, z)), lambda x, y, z: U(x, Or(y, z))),
    "(a W b) | (a W c) = a W (b | c)": (lambda x, y, z: Or(W(x, y), W(x, z)), lambda x, y, z: W(x, Or(y, z))),
    "(a R c) | (b R c) = (a | b) R c": (lambda x, y, z: Or(R(x, z), R(y, z)), lambda x, y, z: R(Or(x, y), z)),
    "(a M c) | (b M c) = (a | b) M c": (lambda x, y, z: Or(M(x, z), M(y, z)), lambda x, y, z: M(Or(x, y), z)),
    "F G F a = G F a": (lambda x, y, z: F(G(F(x))), lambda x, y, z: G(F(x))),
    "G F G a = F G a": (lambda x, y, z: G(F(G(x))), lambda x, y, z: F(G(x))),
    "X a & X b = X(a & b)": (lambda x, y, z: And(X(x), X(y)), lambda x, y, z: X(And(x, y))),
    "X a | X b = X(a | b)": (lambda x, y, z: Or(X(x), X(y)), lambda x, y, z: X(Or(x, y))),
    "F X a = X F a": (lambda x, y, z: F(X(x)), lambda x, y, z: X(F(x))),
    "G X a = X G a": (lambda x, y, z: G(X(x)), lambda x, y, z: X(G(x))),
    "G F a | G F b = G F(a | b)": (lambda x, y, z: Or(G(F(x)), G(F(y))), lambda x, y, z: G(F(Or(x, y)))),
    "F G a & F G b = F G(a & b)": (lambda x, y, z: And(F(G(x)), F(G(y))), lambda x, y, z: F(G(And(x, y)))),
    "F a | F b = F(a | b)": (lambda x, y, z: Or(F(x), F(y)), lambda x, y, z: F(Or(x, y))),
    "G a & G b = G(a & b)": (lambda x, y, z: And(G(x), G(y)), lambda x, y, z: G(And(x, y))),
    "X G F a = G F a": (lambda x, y, z: X(G(F(x))), lambda x, y, z: G(F(x))),
    "(X a) U (X b) = X(a U b)": (lambda x, y, z: U(X(x), X(y)), lambda x, y, z: X(U(x, y))),
    "(X a) R (X b) = X(a R b)": (lambda x, y, z: R(X(x), X(y)), lambda x, y, z: X(R(x, y))),
    "(X a) W (X b) = X(a W b)": (lambda x, y, z: W(X(x), X(y)), lambda x, y, z: X(W(x, y))),
    "(X a) M (X b) = X(a M b)": (lambda x, y, z: M(X(x), X(y)), lambda x, y, z: X(M(x, y))),
    "F(a U b) = F b": (lambda x, y, z: F(U(x, y)), lambda x, y, z: F(y)),
    "F(a M b) = F(a & b)": (lambda x, y, z: F(M(x, y)), lambda x, y, z: F(And(x, y))),
    "G(a R b) = G b": (lambda x, y, z: G(R(x, y)), lambda x, y, z: G(y)),
    "G(a W b) = G(a | b)": (lambda x, y, z: G(W(x, y)), lambda x, y, z: G(Or(x, y))),
    "a U F b = F b": (lambda x, y, z: U(x, F(y)), lambda x, y, z: F(y)),
    "a R G b = G b": (lambda x, y, z: R(x, G(y)), lambda x, y, z: G(y)),
    "a U (a U b) = a U b": (lambda x, y, z: U(x, U(x, y)), lambda x, y, z: U(x, y)),
    "(a U b) U b = a U b": (lambda x, y, z: U(U(x, y), y), lambda x, y, z: U(x, y)),
    "(c U (a U b)) U (a U b) = c U (a U b)": (
        lambda x, y, z: U(U(z, U(x, y)), U(x, y)), lambda x, y, z: U(z, U(x, y)),
    ),
    "a R (a R b) = a R b": (lambda x, y, z: R(x, R(x, y)), lambda x, y, z: R(x, y)),
    "(a R b) R b = a R b": (lambda x, y, z: R(R(x, y), y), lambda x, y, z: R(x, y)),
    "a W (a W b) = a W b": (lambda x, y, z: W(x, W(x, y)), lambda x, y, z: W(x, y)),
    "(a W b) W b = a W b": (lambda x, y, z: W(W(x, y), y), lambda x, y, z: W(x, y)),
    "!b U b = F b": (lambda x, y, z: U(Not(y), y), lambda x, y, z: F(y)),
    "!b R b = G b": (lambda x, y, z: R(Not(y), y), lambda x, y, z: G(y)),
    "!b W b = 1": (lambda x, y, z: W(Not(y), y), lambda x, y, z: TRUE),
    "!b M b = 0": (lambda x, y, z: M(Not(y), y), lambda x, y, z: Not(TRUE)),
    "G a | (a U b) = a W b": (lambda x, y, z: Or(G(x), U(x, y)), lambda x, y, z: W(x, y)),
    "G a | (a W b) = a W b": (lambda x, y, z: Or(G(x), W(x, y)), lambda x, y, z: W(x, y)),
    "G b | (a R b) = a R b": (lambda x, y, z: Or(G(y), R(x, y)), lambda x, y, z: R(x, y)),
    "G b | (a M b) = a R b": (lambda x, y, z: Or(G(y), M(x, y)), lambda x, y, z: R(x, y)),
    "F b & (a W b) = a U b": (lambda x, y, z: And(F(y), W(x, y)), lambda x, y, z: U(x, y)),
    "F b & (a U b) = a U b": (lambda x, y, z: And(F(y), U(x, y)), lambda x, y, z: U(x, y)),
    "F a & (a R b) = a M b": (lambda x, y, z: And(F(x), R(x, y)), lambda x, y, z: M(x, y)),
    "F a & (a M b) = a M b": (lambda x, y, z: And(F(x), M(x, y)), lambda x, y, z: M(x, y)),
    "s W b = s | b (suspendable s)": (lambda x, y, z: W(G(F(x)), y), lambda x, y, z: Or(G(F(x)), y)),
    "s M b = s & b (suspendable s)": (lambda x, y, z: M(G(F(x)), y), lambda x, y, z: And(G(F(x)), y)),
    "(a & b) U b = b (a ⇒ b)": (lambda x, y, z: U(And(x, y), y), lambda x, y, z: y),
    "(a | !b) U b = F b (!b ⇒ a)": (lambda x, y, z: U(Or(x, Not(y)), y), lambda x, y, z: F(y)),
    "(a | !b) W b = 1 (!b ⇒ a)": (lambda x, y, z: W(Or(x, Not(y)), y), lambda x, y, z: TRUE),
    "(a | b) R b = b (b ⇒ a)": (lambda x, y, z: R(Or(x, y), y), lambda x, y, z: y),
    "(a & !b) R b = G b (b ⇒ !a)": (lambda x, y, z: R(And(x, Not(y)), y), lambda x, y, z: G(y)),
    "(a & !b) M b = 0 (b ⇒ !a)": (lambda x, y, z: M(And(x, Not(y)), y), lambda x, y, z: Not(TRUE)),
    "F G a | G F a = G F a (implied disjunct)": (lambda x, y, z: Or(F(G(x)), G(F(x))), lambda x, y, z: G(F(x))),
    "F a & G F a = G F a (implied conjunct)": (lambda x, y, z: And(F(x), G(F(x))), lambda x, y, z: G(F(x))),
    "G a & F !a = 0 (contradiction)": (lambda x, y, z: And(G(x), F(Not(x))), lambda x, y, z: Not(TRUE)),
    "G a | F !a = 1 (tautology)": (lambda x, y, z: Or(G(x), F(Not(x))), lambda x, y, z: TRUE),
    "a U (b | G a) = a W b": (lambda x, y, z: U(x, Or(y, G(x))), lambda x, y, z: W(x, y)),
    "a W (b | G a) = a W b": (lambda x, y, z: W(x, Or(y, G(x))), lambda x, y, z: W(x, y)),
    "a R (b & F a) = a M b": (lambda x, y, z: R(x, And(y, F(x))), lambda x, y, z: M(x, y)),
    "a M (b & F a) = a M b": (lambda x, y, z: M(x, And(y, F(x))), lambda x, y, z: M(x, y)),
    "a & (a | b) = a": (lambda x, y, z: And(x, Or(x, y)), lambda x, y, z: x),
    "a | (a & b) = a": (lambda x, y, z: Or(x, And(x, y)), lambda x, y, z: x),
    "a & G a = G a": (lambda x, y, z: And(x, G(x)), lambda x, y, z: G(x)),
    "a | F a = F a": (lambda x, y, z: Or(x, F(x)), lambda x, y, z: F(x)),
    "a & !a = 0": (lambda x, y, z: And(x, Not(x)), lambda x, y, z: Not(TRUE)),
    "a | !a = 1": (lambda x, y, z: Or(x, Not(x)), lambda x, y, z: TRUE),
}


@pytest.mark.parametrize("name", list(RULES))
def test_rule_is_a_semantic_law(name: str) -> None:
    left, right = RULES[name]
    rng = random.Random(name)
    for _ in range(100):
        x, y, z = (random_formula(rng, ("a", "b", "c"), rng.randint(1, 6)) for _ in range(3))
        lhs, rhs = left(x, y, z), right(x, y, z)
        for _ in range(8):
            word = random_word(rng)
            assert holds(lhs, *word) == holds(rhs, *word), (name, x, y, z, word)


@pytest.mark.parametrize("name", list(RULES))
def test_simplify_applies_rule(name: str) -> None:
    left, right = RULES[name]
    assert simplify(left(a, b, c)) is right(a, b, c)


def _is_nnf(f: Formula) -> bool:
    return all(
        g.op not in (Op.XOR, Op.IMPLIES, Op.EQUIV) and (g.op is not Op.NOT or g.args[0].op is Op.AP)
        for g in f.subformulas()
    )


def test_nnf_examples() -> None:
    assert nnf(parse("!(a U b)")) is parse("!a R !b")
    assert nnf(parse("!(a W b)")) is parse("!a M !b")
    assert nnf(parse("!(a M b)")) is parse("!a W !b")
    assert nnf(parse("!G F a")) is parse("F G !a")
    assert nnf(parse("!X(a -> b)")) is parse("X(a & !b)")
    assert nnf(parse("a xor b")) is parse("(a & !b) | (!a & b)")
    assert nnf(parse("!(a <-> b)")) is parse("(a & !b) | (!a & b)")


def test_rewriting_preserves_truth_on_thousands_of_pairs() -> None:
    rng = random.Random(11)
    for _ in range(1500):
        f = random_formula(rng, ("a", "b", "c"), rng.randint(1, 20))
        n, s = nnf(f), simplify(f)
        assert _is_nnf(n) and _is_nnf(s)
        assert s.size <= n.size
        for _ in range(6):
            word = random_word(rng)
            truth = holds(f, *word)
            assert holds(n, *word) == truth, (f, n, word)
            assert holds(s, *word) == truth, (f, s, word)


@settings(max_examples=200, deadline=None)
@given(formulas(), lasso_words())
def test_simplify_preserves_truth(f: Formula, word: tuple) -> None:
    assert holds(simplify(f), *word) == holds(f, *word)


def test_simplify_is_idempotent() -> None:
    rng = random.Random(5)
    for _ in range(500):
        s = simplify(random_formula(rng, ("a", "b"), 15))
        assert simplify(s) is s


def test_eventual_and_universal_classes_are_sound() -> None:
    rng = random.Random(3)
    checked = {"eventual": 0, "universal": 0}
    for _ in range(3000):
        f = nnf(random_formula(rng, ("a", "b"), rng.randint(2, 10)))
        for kind, test, wrap in (("eventual", is_eventual, F), ("universal", is_universal, G)):
            if test(f):
                checked[kind] += 1
                for _ in range(4):
                    word = random_word(rng, ("a", "b"))
                    assert holds(wrap(f), *word) == holds(f, *word), (kind, f, word)
    assert min(checked.values()) > 100


def test_deep_formulas_rewrite_without_recursion_error() -> None:
    # 2,000 levels: X chains, until chains, and alternating operators with negations.
    deep = [
        parse("X " * 2000 + "a"),
        parse("".join(f"p{i % 3} U (" for i in range(2000)) + "a" + ")" * 2000),
        parse("".join(f"!(p{i % 3} {'UWRM'[i % 4]} " + ("X " if i % 2 else "F ") for i in range(2000)) + "a" + ")" * 2000),
    ]
    rng = random.Random(8)
    for f in deep:
        assert f.depth > 2000
        n, s = nnf(f), simplify(f)
        assert _is_nnf(n) and _is_nnf(s) and s.size <= n.size
        for _ in range(5):
            word = random_word(rng, ("a", "p0", "p1", "p2"))
            assert holds(n, *word) == holds(f, *word) == holds(s, *word)
    # the right spine decides: p0 U (p1 U (... U F a)) is purely eventual, ... U a is not
    until_chain = "".join(f"p{i} U (" for i in range(2000))
    assert is_eventual(parse(until_chain + "F a" + ")" * 2000))
    assert not is_eventual(parse(until_chain + "a" + ")" * 2000))
    assert is_universal(parse(until_chain.replace("U", "R") + "G a" + ")" * 2000))


def test_syntactic_implication_is_sound() -> None:
    """Whenever `implies(f, g)` claims f ⇒ g, no random word satisfies f and not g; pairs are
    built so that many implications hold (g weakens f) and many are found."""
    rng = random.Random(19)
    weaken = (lambda f, x: Or(f, x), F, lambda f, x: U(x, f), lambda f, x: W(f, x),
              lambda f, x: R(x, Or(f, x)), lambda f, x: f)
    proved = 0
    for _ in range(1500):
        f = nnf(random_formula(rng, ("a", "b"), rng.randint(1, 8)))
        x = nnf(random_formula(rng, ("a", "b"), rng.randint(1, 4)))
        pick = rng.choice(weaken)
        g = nnf(pick(f, x) if pick is not F else F(f))
        if rng.random() < 0.3:
            g = nnf(random_formula(rng, ("a", "b"), rng.randint(1, 8)))
        if not implies(f, g):
            continue
        proved += 1
        for _ in range(10):
            word = random_word(rng, ("a", "b"))
            assert not holds(f, *word) or holds(g, *word), (str(f), str(g), word)
    assert proved >= 500
