"""Spin never claims: goldens, round trips, real Spin/Spot/LTL2BA claims, Spin accepting our output, errors."""
from __future__ import annotations

import random
import shutil
import subprocess
from pathlib import Path

import pytest
from strategies import random_word
from test_hoa import GOLDEN, HAND_BUILT, assert_language, assert_syntax_error

from ltlcraft.logic.buchi import Buchi, Edge, accepts
from ltlcraft.logic.never import parse_never, to_never
from ltlcraft.logic.parse import parse
from ltlcraft.logic.printers import to_spin
from ltlcraft.logic.translate import translate

STATE_BASED = ["a_until_b", "fga_ba", "ga", "gfa_ba"]
SPIN = shutil.which("spin")


@pytest.mark.parametrize("key", STATE_BASED)
def test_golden_write(key: str) -> None:
    assert to_never(HAND_BUILT[key]) == (GOLDEN / f"{key}.never").read_text(encoding="utf-8")


@pytest.mark.parametrize("key", ["a_until_b", "fga_ba", "gfa_ba"])
def test_golden_read_is_structurally_equal(key: str) -> None:
    assert parse_never((GOLDEN / f"{key}.never").read_text(encoding="utf-8")) == HAND_BUILT[key]


def test_layout_follows_spin() -> None:
    text = to_never(HAND_BUILT["a_until_b"])
    assert text.startswith("never { /* a U b */\nT0_init:\n\tdo\n")
    assert ":: ((a) && (!(b))) -> goto T0_init" in text
    assert "accept_all:\n\tskip\n}\n" in text
    assert to_never(HAND_BUILT["gfa_ba"]).startswith("never { /* GFa */\naccept_init:\n")
    assert "\t:: (1) -> goto" in to_never(Buchi(("a",), ((Edge(0, 0, 0, 1),),), 1, True))
    assert to_never(Buchi((), ((),), 1, True, "0")) == "never { /* 0 */\nT0_init:\n\tfalse;\n}\n"


def test_all_accepting_automaton_marks_every_state() -> None:
    back = parse_never(to_never(HAND_BUILT["ga"]))
    assert back.n_acc == 1 and back.state_acc
    assert_language(back, "Ga")


@pytest.mark.parametrize("key", ["gfa", "gfa_gfb"])
def test_transition_based_acceptance_is_refused(key: str) -> None:
    with pytest.raises(ValueError, match="state-based Büchi"):
        to_never(HAND_BUILT[key])


@pytest.mark.parametrize("formula", ["GFa", "a U b", "G(a -> F b)", "GFa & GFb", "FGa | GFb", "F(a & X(b U c))", "1", "0"])
def test_translator_ba_round_trips(formula: str) -> None:
    aut = translate(parse(formula), form="ba")
    back = parse_never(to_never(aut))
    assert_language(back, formula, words=60)
    rng = random.Random(2)
    for _ in range(60):
        word = random_word(rng, ["a", "b", "c"])
        assert accepts(back, *word) == accepts(aut, *word)


@pytest.mark.parametrize(
    ("file", "formula"),
    [
        ("spin_gfp.never", "GFp"),
        ("spin_p_until_q.never", "p U q"),  # Spin 6: `atomic { g -> assert(!g) }`
        ("spin_response.never", "G(p -> F q)"),  # `! ((p)) || (q)` guards
        ("spin_gp.never", "Gp"),  # two labels on one state
        ("spin_false.never", "0"),
        ("spot_if_fi.never", "GFa & GFb"),  # ltl2tgba -s: if..fi
        ("ltl2ba_response.never", "G(p -> F q)"),  # LTL2BA style: bare `(!p) || (q)`
    ],
)
def test_reads_real_claims(file: str, formula: str) -> None:
    aut = parse_never((GOLDEN / file).read_text(encoding="utf-8"))
    assert_language(aut, formula)
    assert parse_never(to_never(aut)) == aut


@pytest.mark.skipif(SPIN is None, reason="spin is not installed")
@pytest.mark.parametrize("formula", ["G(p -> F q)", "F(p & (q U r))", "GF p -> GF q", "(p U q) | G r"])
def test_reads_live_spin_output(formula: str) -> None:
    out = subprocess.run([SPIN, "-f", to_spin(parse(formula))], capture_output=True, text=True, check=True)
    assert_language(parse_never(out.stdout), formula)


@pytest.mark.skipif(SPIN is None, reason="spin is not installed")
def test_spin_accepts_our_claims(tmp_path: Path) -> None:
    claims = "".join(to_never(translate(parse(f), form="ba")) for f in ["G(a -> F b)"])
    model = "bool a, b;\nactive proctype env() { do :: a = !a :: b = !b od }\n" + claims
    (tmp_path / "m.pml").write_text(model, encoding="utf-8")
    run = subprocess.run([SPIN, "-a", "m.pml"], cwd=tmp_path, capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
    assert (tmp_path / "pan.c").exists()


def test_comments_true_false_and_constants() -> None:
    text = (
        "/* lead */ never { /* GF p */ /* c */\nT0_init: do\n:: (true && !(false) && p) -> goto accept_x;\n"
        ":: (0 || (1 && !p)) -> goto T0_init od\naccept_x: if :: 1 -> goto T0_init fi }"
    )
    aut = parse_never(text)
    assert aut.name == "GF p"
    assert_language(aut, "GFp")


@pytest.mark.parametrize(
    ("text", "fragment", "line", "column"),
    [
        ("never { T0_init: do :: (a) -> goto nowhere od; }", "goto nowhere: no such label", 1, 36),
        ("never { T0_init: skip\nT0_init: skip }", "label T0_init is defined twice", 2, 1),
        ("never {\nT0_init: do :: (a && ) -> goto T0_init od; }", "expected a proposition", 2, 22),
        ("never {\nT0_init: goto x }", "expected do, if, skip or false;", 2, 10),
        ("never { }", "expected a state label", 1, 9),
        ("never { T0_init: skip } x", "text after the end", 1, 25),
        ("claim { }", "expected 'never'", 1, 1),
        ("never { T0_init: do :: (a) -> goto T0_init od; /* open", "unterminated comment", 1, 48),
        ("never { T0_init: do :: (a) $ od; }", "unexpected character '$'", 1, 28),
    ],
)
def test_errors_name_line_and_column(text: str, fragment: str, line: int, column: int) -> None:
    assert_syntax_error(parse_never, text, fragment, line, column)
