"""Language-based simplification of junctions: every claimed implication holds on random words,
and the reduced formulas keep their truth."""
from __future__ import annotations

import random

from strategies import random_formula, random_word

from ltlcraft.logic.containment import entails, on_constant_words, on_two_letters, reduce_junctions
from ltlcraft.logic.formula import And, F, G, Not, Or, U, X
from ltlcraft.logic.lasso import holds
from ltlcraft.logic.parse import parse
from ltlcraft.logic.rewrite import nnf

ATOMS = ("a", "b", "c")


def test_constant_word_projection_matches_the_semantics() -> None:
    """On a word ℓ^ω, f holds exactly when its constant-word projection holds at ℓ."""
    rng = random.Random(3)
    for _ in range(400):
        f = nnf(random_formula(rng, ATOMS, rng.randint(1, 12)))
        projected = on_constant_words(f)
        for _ in range(4):
            letter = frozenset(x for x in ATOMS if rng.random() < 0.5)
            assert holds(f, (), (letter,)) == holds(projected, (), (letter,)), (str(f), letter)


def test_two_letter_tables_match_the_semantics() -> None:
    """On every word a·ℓ^ω over the formula's atoms, f holds exactly when its two-letter
    table has the pair (a, ℓ), and on ℓ^ω exactly when the second table has it."""
    rng = random.Random(4)
    for _ in range(200):
        f = nnf(random_formula(rng, ATOMS, rng.randint(1, 12)))
        atoms = tuple(sorted(f.atoms()))
        k = len(atoms)
        tables = on_two_letters(f, atoms)
        assert tables is not None
        now, later = tables
        for pair in range(1 << 2 * k):
            a = frozenset(x for j, x in enumerate(atoms) if pair >> j & 1)
            letter = frozenset(x for j, x in enumerate(atoms) if pair >> k + j & 1)
            assert bool(now >> pair & 1) == holds(f, (a,), (letter,)), (str(f), a, letter)
            assert bool(later >> pair & 1) == holds(f, (), (letter,)), (str(f), letter)


def test_entailment_is_sound() -> None:
    """Pairs (f, g) with g often a weakening of f: whenever f ⇒ g is claimed, no random word
    satisfies f and not g; enough claims are made beyond the syntactic rules' reach."""
    rng = random.Random(5)
    claimed = 0
    for _ in range(600):
        f = nnf(random_formula(rng, ATOMS, rng.randint(1, 7)))
        x = nnf(random_formula(rng, ATOMS, rng.randint(1, 5)))
        g = nnf(rng.choice((Or(f, x), F(f), U(x, f), X(F(f)), x, Not(And(f, Not(x))))))
        if not entails(f, g):
            continue
        claimed += 1
        for _ in range(10):
            word = random_word(rng, ATOMS)
            assert not holds(f, *word) or holds(g, *word), (str(f), str(g), word)
    assert claimed >= 200


def test_reduced_junctions_keep_truth() -> None:
    rng = random.Random(7)
    for _ in range(300):
        parts = [random_formula(rng, ATOMS, rng.randint(1, 6)) for _ in range(rng.randint(2, 4))]
        f = nnf(rng.choice((And, Or))(*parts, G(random_formula(rng, ATOMS, 3))))
        reduced = reduce_junctions(f)
        for _ in range(10):
            word = random_word(rng, ATOMS)
            assert holds(reduced, *word) == holds(f, *word), (str(f), str(reduced), word)


def test_a_tautology_beyond_syntactic_rules_is_found() -> None:
    """`(X a U b) | X(!a R (!a | !b))` is valid (Somenzi & Bloem's sb 13 uses it)."""
    f = nnf(parse("G(a -> F b) & ((X a U b) | !X(a U (a & b)))"))
    assert reduce_junctions(f) is nnf(parse("G(a -> F b)"))
