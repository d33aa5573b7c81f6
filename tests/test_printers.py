"""Spin and LBT printers: exact examples, semantic round trips, and Spin itself when installed."""
from __future__ import annotations

import random
import shutil
import subprocess
from collections.abc import Callable

import pytest
from hypothesis import given, settings
from strategies import formulas, random_formula, random_word

from ltlcraft.logic.formula import (
    FALSE, TRUE, And, Equiv, F, Formula, G, Implies, M, Not, Op, Or, R, U, W, X, Xor, ap,
)
from ltlcraft.logic.lasso import holds
from ltlcraft.logic.parse import parse
from ltlcraft.logic.printers import to_lbt, to_spin

EXAMPLES = [
    (to_lbt, "G(a -> (b R !c))", "G i p0 V p1 ! p2"),
    (to_lbt, "a & b & c", "& & p0 p1 p2"),
    (to_lbt, "(a xor b) <-> 0", "! ^ p0 p1"),
    (to_lbt, "a <-> (b | c)", "e p0 | p1 p2"),
    (to_lbt, "X F a U (b M c) W d", "U X F p0 W M p1 p2 p3"),
    (to_lbt, "1 U a & 0 R b", "& F p0 G p1"),
    (to_lbt, "zeta U alpha", "U p1 p0"),
    (to_spin, "G(a -> (b R !c))", "[](a -> (b V !c))"),
    (to_spin, "a W b", "([]a || (a U b))"),
    (to_spin, "a M b", "(b U (a && b))"),
    (to_spin, "a xor b", "!(a <-> b)"),
    (to_spin, "a U b U c", "(a U (b U c))"),
    (to_spin, "GF(p & q) | 1 U r", "(<>r || []<>(p && q))"),
    (to_spin, "!1", "false"),
]


@pytest.mark.parametrize(("printer", "text", "expected"), EXAMPLES)
def test_printer_examples(printer: Callable[[Formula], str], text: str, expected: str) -> None:
    assert printer(parse(text)) == expected


_LBT_BUILD = {
    "!": Not, "X": X, "F": F, "G": G, "&": And, "|": Or, "^": Xor, "i": Implies, "e": Equiv,
    "U": U, "V": R, "W": W, "M": M,
}


def _read_lbt(text: str, atoms: list[str]) -> Formula:
    """A minimal LBT reader (test-only) to check that `to_lbt` output decodes to the same formula."""
    tokens = iter(text.split())

    def node() -> Formula:
        t = next(tokens)
        if t in ("t", "f"):
            return TRUE if t == "t" else FALSE
        if t.startswith("p"):
            return ap(atoms[int(t[1:])])
        build = _LBT_BUILD[t]
        arity = 1 if t in "!XFG" else 2
        return build(*(node() for _ in range(arity)))

    out = node()
    assert next(tokens, None) is None
    return out


@settings(max_examples=200, deadline=None)
@given(formulas())
def test_lbt_decodes_to_the_same_formula(f: Formula) -> None:
    assert _read_lbt(to_lbt(f), sorted(f.atoms())) is f




@pytest.mark.parametrize("name", ["Robot A", "Alpha", "a.b", "_x", "true", "é"])
def test_spin_rejects_atoms_it_cannot_spell(name: str) -> None:
    with pytest.raises(ValueError, match="Spin"):
        to_spin(G(ap(name)))


def test_spin_output_reparses_to_an_equivalent_formula() -> None:
    rng = random.Random(13)
    for _ in range(800):
        f = random_formula(rng, ("a", "b", "c"), rng.randint(1, 15))
        g = parse(to_spin(f))
        assert not any(s.op in (Op.W, Op.M, Op.XOR) for s in g.subformulas())
        for _ in range(6):
            word = random_word(rng)
            assert holds(g, *word) == holds(f, *word), (f, to_spin(f), word)


@pytest.mark.skipif(shutil.which("spin") is None, reason="spin is not installed")
def test_spin_translates_our_output() -> None:
    rng = random.Random(17)
    checked = 0
    while checked < 8:
        f = random_formula(rng, ("a", "b", "c"), 10)
        if any(s.op is Op.X for s in f.subformulas()):
            continue  # Debian's spin is built without -DNXT and rejects X
        text = to_spin(f)
        done = subprocess.run(["spin", "-f", text], capture_output=True, text=True, timeout=30, check=False)
        assert done.returncode == 0 and "never" in done.stdout and "syntax error" not in done.stdout, (text, done)
        checked += 1


def test_deep_formulas_print_without_recursion_error() -> None:
    chain = parse("".join(f"p{i} U (" for i in range(2000)) + "a" + ")" * 2000)
    assert parse(to_spin(chain)) is chain  # only U: Spin text reads back to the same formula
    tokens = to_lbt(parse("X " * 2000 + "a")).split()
    assert tokens == ["X"] * 2000 + ["p0"]
