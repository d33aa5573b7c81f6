"""Differential test against Spin's own translator: `spin -f` never claims and ours agree
(on X-free formulas: Debian's Spin rejects the next operator)."""
from __future__ import annotations

import random
import shutil
import subprocess

import pytest
from strategies import random_formula, random_word

from ltlcraft.logic.buchi import accepts
from ltlcraft.logic.formula import Op
from ltlcraft.logic.never import parse_never
from ltlcraft.logic.printers import to_spin
from ltlcraft.logic.translate import translate

SPIN = shutil.which("spin")
ATOMS = ("a", "b", "c")


@pytest.mark.skipif(SPIN is None, reason="spin is not installed")
def test_languages_agree_with_spin_never_claims() -> None:
    rng = random.Random(21)
    compared = 0
    while compared < 30:
        f = random_formula(rng, ATOMS, size=rng.randint(2, 12))
        if any(g.op is Op.X for g in f.subformulas()):
            continue  # Debian's Spin is built without the next operator
        run = subprocess.run([SPIN, "-f", to_spin(f)], capture_output=True, text=True, check=True)
        theirs = parse_never(run.stdout)
        ours = [translate(f, form=form) for form in ("ba", "tgba")]
        for _ in range(25):
            prefix, loop = random_word(rng, ATOMS)
            verdict = accepts(theirs, prefix, loop)
            assert all(accepts(aut, prefix, loop) == verdict for aut in ours), (str(f), prefix, loop)
        compared += 1
