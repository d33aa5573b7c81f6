"""Shared generators of random formulas and lasso words: Hypothesis strategies and fast seeded ones.

Hypothesis strategies (`formulas`, `lasso_words`, `exclusive_lasso_words`) shrink well; the plain
`random.Random` generators (`random_formula`, `random_word`) are for bulk differential tests.
Letters are frozensets of the atoms that are true, as `holds` and `accepts` expect.
"""
from __future__ import annotations

import random
from collections.abc import Callable, Sequence

from hypothesis import strategies as st

from ltlcraft.logic.formula import FALSE, TRUE, And, Equiv, F, Formula, G, Implies, M, Not, Or, R, U, W, X, Xor, ap

Letter = frozenset[str]
Word = tuple[tuple[Letter, ...], tuple[Letter, ...]]

UNARY_CONSTRUCTORS: tuple[Callable[[Formula], Formula], ...] = (Not, X, F, G)
BINARY_CONSTRUCTORS: tuple[Callable[[Formula, Formula], Formula], ...] = (
    And, Or, Xor, Implies, Equiv, U, R, W, M,
)


def formulas(atoms: Sequence[str] = ("a", "b", "c"), max_size: int = 20) -> st.SearchStrategy[Formula]:
    """Random formulas over `atoms` using every operator, of size at most `max_size`.

    A size is drawn first and the tree is grown to it, so large formulas are common (plain
    `st.recursive` rarely exceeds a handful of nodes); smart constructors may shrink the result.
    """
    return st.integers(1, max_size).flatmap(lambda n: _sized(tuple(atoms), n))


@st.composite
def _sized(draw: st.DrawFn, atoms: tuple[str, ...], size: int) -> Formula:
    if size <= 1:
        # Atoms first (Hypothesis shrinks towards them); constants rarer, as they collapse formulas.
        return draw(st.sampled_from([ap(a) for a in atoms] * 4 + [TRUE, FALSE]))
    if size == 2 or draw(st.integers(0, 9)) < 3:
        return draw(st.sampled_from(UNARY_CONSTRUCTORS))(draw(_sized(atoms, size - 1)))
    left = draw(st.integers(1, size - 2))
    op = draw(st.sampled_from(BINARY_CONSTRUCTORS))
    return op(draw(_sized(atoms, left)), draw(_sized(atoms, size - 1 - left)))


def _words(letter: st.SearchStrategy[Letter], max_prefix: int, max_loop: int) -> st.SearchStrategy[Word]:
    return st.tuples(
        st.lists(letter, max_size=max_prefix).map(tuple),
        st.lists(letter, min_size=1, max_size=max_loop).map(tuple),
    )


def lasso_words(atoms: Sequence[str] = ("a", "b", "c"), max_prefix: int = 4, max_loop: int = 4) -> st.SearchStrategy[Word]:
    """Lasso words (prefix, non-empty loop) whose letters are arbitrary subsets of `atoms`."""
    return _words(st.frozensets(st.sampled_from(list(atoms))), max_prefix, max_loop)


def exclusive_lasso_words(atoms: Sequence[str] = ("a", "b", "c"), max_prefix: int = 4, max_loop: int = 4) -> st.SearchStrategy[Word]:
    """Lasso words in which every letter makes exactly one atom true (services are exclusive)."""
    return _words(st.sampled_from(list(atoms)).map(lambda a: frozenset({a})), max_prefix, max_loop)


def random_formula(rng: random.Random, atoms: Sequence[str] = ("a", "b", "c"), size: int = 10) -> Formula:
    """A random formula with about `size` operators and atoms (smart constructors may shrink it)."""
    if size <= 1:
        roll = rng.random()
        if roll < 0.05:
            return TRUE
        if roll < 0.1:
            return FALSE
        return ap(rng.choice(atoms))
    if size == 2 or rng.random() < 0.3:
        return rng.choice(UNARY_CONSTRUCTORS)(random_formula(rng, atoms, size - 1))
    left = rng.randint(1, size - 2)
    op = rng.choice(BINARY_CONSTRUCTORS)
    return op(random_formula(rng, atoms, left), random_formula(rng, atoms, size - 1 - left))


def random_word(
    rng: random.Random, atoms: Sequence[str] = ("a", "b", "c"), max_prefix: int = 4, max_loop: int = 4,
    *, exclusive: bool = False,
) -> Word:
    """A random lasso word: prefix of 0..max_prefix letters, loop of 1..max_loop letters."""

    def letter() -> Letter:
        if exclusive:
            return frozenset({rng.choice(atoms)})
        return frozenset(a for a in atoms if rng.random() < 0.5)

    prefix = tuple(letter() for _ in range(rng.randint(0, max_prefix)))
    loop = tuple(letter() for _ in range(rng.randint(1, max_loop)))
    return prefix, loop
