"""Random LTL formulas shaped like Spot's `randltl` (spot/tl/randomltl.cc), for differential tests
and benchmarks on formulas that no benchmark file contains.

A formula of tree size n is an atom or constant when n = 1, a unary operator over size n - 1
when n = 2, and otherwise a unary or binary operator, a binary one splitting the remaining n - 1
nodes uniformly. Every operator has priority 1 and atoms together priority 3, as in `randltl`'s
default `--ltl-priorities`; the smart constructors then apply Spot's trivial identities (the
"mandatory simplifications"), and duplicates are skipped.
"""
from __future__ import annotations

import random
from collections.abc import Callable, Sequence

from ltlcraft.logic.formula import (
    FALSE,
    TRUE,
    And,
    Equiv,
    F,
    Formula,
    G,
    Implies,
    M,
    Not,
    Or,
    R,
    U,
    W,
    X,
    Xor,
    ap,
)

_UNARY: tuple[Callable[[Formula], Formula], ...] = (Not, F, G, X)
_BINARY: tuple[Callable[[Formula, Formula], Formula], ...] = (Equiv, Implies, Xor, R, U, W, M, And, Or)
ATOM_PRIORITY = 3  # the total priority of atoms; true and false have 1 each
DEFAULT_ATOMS = ("p0", "p1", "p2", "p3")
DEFAULT_SIZES = (5, 30)


def random_formula(rng: random.Random, atoms: Sequence[str], size: int) -> Formula:
    """A random formula of tree size `size` (before trivial identities) over `atoms`."""
    if size <= 1:
        pick = rng.uniform(0, ATOM_PRIORITY + 2)
        if pick < ATOM_PRIORITY:
            return ap(rng.choice(atoms))
        return TRUE if pick < ATOM_PRIORITY + 1 else FALSE
    if size == 2 or rng.randrange(len(_UNARY) + len(_BINARY)) < len(_UNARY):
        return rng.choice(_UNARY)(random_formula(rng, atoms, size - 1))
    left = rng.randint(1, size - 2)
    return rng.choice(_BINARY)(random_formula(rng, atoms, left),
                               random_formula(rng, atoms, size - 1 - left))


def random_formulas(count: int, seed: int, atoms: Sequence[str] = DEFAULT_ATOMS,
                    sizes: tuple[int, int] = DEFAULT_SIZES) -> list[Formula]:
    """`count` distinct random formulas, tree sizes uniform in `sizes` (inclusive); deterministic in
    `seed`. Like `randltl`, formulas that collapse to a constant are kept (they are valid input)."""
    if count < 0 or not 1 <= sizes[0] <= sizes[1]:
        msg = f"random_formulas: bad count {count} or sizes {sizes}"
        raise ValueError(msg)
    rng = random.Random(seed)
    out: dict[Formula, None] = {}
    attempts = 0
    while len(out) < count:
        attempts += 1
        if attempts > 100 * count + 1000:
            msg = f"random_formulas: fewer than {count} distinct formulas of sizes {sizes} over {list(atoms)}"
            raise ValueError(msg)
        out.setdefault(random_formula(rng, atoms, rng.randint(*sizes)), None)
    return list(out)
