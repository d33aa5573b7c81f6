"""HOA v1: golden files, write→read round trips, real Spot/LTL3BA output, every reader feature, errors."""
from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import pytest
from strategies import random_word

from ltlcraft.logic.buchi import Buchi, Edge, accepts, normalize
from ltlcraft.logic.hoa import parse_hoa, to_hoa
from ltlcraft.logic.lasso import holds
from ltlcraft.logic.parse import parse
from ltlcraft.logic.properties import is_complete, is_deterministic
from ltlcraft.logic.scanner import AutomatonSyntaxError
from ltlcraft.logic.translate import translate

GOLDEN = Path(__file__).parent / "golden"

# Hand-built automata (named by their formula), so the goldens do not move when the translator improves.
HAND_BUILT: dict[str, Buchi] = {
    "gfa": Buchi(("a",), ((Edge(0, 0, 1, 0), Edge(0, 1, 0, 1)),), 1, False, "GFa"),
    "gfa_ba": Buchi(
        ("a",),
        ((Edge(0, 1, 0, 1), Edge(1, 0, 1, 1)), (Edge(0, 1, 0, 0), Edge(1, 0, 1, 0))),
        1, True, "GFa",
    ),
    "gfa_gfb": Buchi(
        ("a", "b"),
        ((Edge(0, 0, 3, 0), Edge(0, 1, 2, 1), Edge(0, 2, 1, 2), Edge(0, 3, 0, 3)),),
        2, False, "GFa & GFb",
    ),
    "a_until_b": Buchi(("a", "b"), ((Edge(0, 1, 2, 0), Edge(1, 2, 0, 0)), (Edge(1, 0, 0, 1),)), 1, True, "a U b"),
    "fga_ba": Buchi(("a",), ((Edge(0, 0, 0, 0), Edge(1, 1, 0, 0)), (Edge(1, 1, 0, 1),)), 1, True, "FGa"),
    "ga": Buchi(("a",), ((Edge(0, 1, 0, 0),),), 0, True, "Ga"),
}


def assert_language(aut: Buchi, formula: str, *, seed: int = 1, words: int = 150) -> None:
    """`aut` accepts exactly the random lasso words over the formula's atoms that satisfy it."""
    f = parse(formula)
    rng = random.Random(seed)
    atoms = sorted(f.atoms() | set(aut.atoms))
    for _ in range(words):
        prefix, loop = random_word(rng, atoms)
        assert accepts(aut, prefix, loop) == holds(f, prefix, loop), (formula, prefix, loop)


def edges_of(aut: Buchi) -> list[list[tuple[int, int, int, int]]]:
    return [[(e.dst, e.pos, e.neg, e.marks) for e in out] for out in aut.edges]


@pytest.mark.parametrize("key", sorted(HAND_BUILT))
def test_hand_built_automata_are_normalized_and_right(key: str) -> None:
    aut = HAND_BUILT[key]
    assert normalize(aut) == aut
    assert_language(aut, aut.name)


@pytest.mark.parametrize("key", sorted(HAND_BUILT))
def test_golden_write(key: str) -> None:
    assert to_hoa(HAND_BUILT[key]) == (GOLDEN / f"{key}.hoa").read_text(encoding="utf-8")


@pytest.mark.parametrize("key", sorted(HAND_BUILT))
def test_golden_read_is_structurally_equal(key: str) -> None:
    assert parse_hoa((GOLDEN / f"{key}.hoa").read_text(encoding="utf-8")) == HAND_BUILT[key]


def test_header_matches_the_format() -> None:
    text = to_hoa(HAND_BUILT["gfa_gfb"], name='say "hi"')
    header = text.split("--BODY--")[0].splitlines()
    assert header[0] == "HOA: v1"
    assert header[1] == 'name: "say \\"hi\\""'
    assert "acc-name: generalized-Buchi 2" in header
    assert "Acceptance: 2 Inf(0)&Inf(1)" in header
    assert "properties: trans-labels explicit-labels trans-acc complete deterministic" in header
    assert header[-1].startswith('tool: "ltlcraft" "')
    assert parse_hoa(text).name == 'say "hi"'


def test_properties_are_computed() -> None:
    fga = HAND_BUILT["fga_ba"]  # state 0 reads `a` on two edges; state 1 has no edge on !a
    assert not is_deterministic(fga)
    assert not is_complete(fga)
    assert "deterministic" not in to_hoa(fga) and "complete" not in to_hoa(fga)
    split = Buchi(("a", "b"), ((Edge(0, 3, 0), Edge(0, 1, 2), Edge(0, 0, 1)),), 0)
    assert is_complete(split) and is_deterministic(split)
    assert not is_complete(Buchi(("a", "b"), ((Edge(0, 3, 0), Edge(0, 0, 1)),), 0))


@pytest.mark.parametrize("formula", ["GFa", "a U b", "G(a -> F b)", "GFa & GFb", "F(a & X(b U c))", "FGa | GFb", "0", "1"])
@pytest.mark.parametrize("form", ["tgba", "ba"])
def test_translator_output_round_trips(formula: str, form: str) -> None:
    aut = translate(parse(formula), form=form)
    back = parse_hoa(to_hoa(aut))
    assert back == aut
    assert_language(back, formula, words=60)


# --- real tool output ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("file", "formula", "states", "n_acc", "state_acc"),
    [
        ("spot_ltl2tgba.hoa", "Fa & GFb", 2, 1, False),  # ltl2tgba 'Fa & GFb' (Spot's documentation)
        ("spot_ltl2tgba_ba.hoa", "GFa & GFb", 3, 1, True),  # ltl2tgba -B -H 'GFa & GFb'
        ("spot_false.hoa", "0", 1, 0, True),  # ltl2tgba -H false: one state, no edge
        ("ltl3ba_tgba.hoa", "Ga | GFb", 3, 1, False),  # ltl3ba -H2: two Start: lines
        ("ltl3ba_ba.hoa", "Fa & GFb", 3, 1, True),  # ltl3ba -H3: named states, ( ) labels
    ],
)
def test_reads_real_tool_output(file: str, formula: str, states: int, n_acc: int, state_acc: bool) -> None:
    aut = parse_hoa((GOLDEN / file).read_text(encoding="utf-8"))
    assert (aut.n_states, aut.n_acc, aut.state_acc) == (states, n_acc, state_acc)
    assert_language(aut, formula)
    assert parse_hoa(to_hoa(aut)) == aut


# --- reader features ----------------------------------------------------------------------------
def hoa(header: str, body: str) -> str:
    return f"HOA: v1\n{header}\n--BODY--\n{body}\n--END--\n"


def test_comments_nest_and_header_items_come_in_any_order() -> None:
    text = (
        "HOA: v1 /* a /* nested */ comment */ Acceptance: 1 Inf(0) properties: trans-labels\n"
        'AP: 1 "a" Start: 0 States: 1 acc-name: Buchi spot-extra: 3 "x" --BODY--\n'
        "State: 0 /* c */ [0] 0 {0} [!0] 0 --END--"
    )
    assert parse_hoa(text) == replace(HAND_BUILT["gfa"], name="")


def test_aliases_expand_and_labels_become_dnf_cubes() -> None:
    text = hoa(
        'States: 2\nStart: 0\nAP: 3 "a" "b" "c"\nAlias: @a 0\nAlias: @bc 1 & 2\nAcceptance: 0 t',
        "State: 0\n[(@a | !@bc) & !(2 | f)] 1\n[f] 0\nState: 1\n[t] 1",
    )
    aut = parse_hoa(text)
    # (a | !(b & c)) & !c  =  a&!c | !b&!c | !c&!c  → irredundant: !c  (a&!c and !b&!c are subsumed)
    assert edges_of(aut) == [[(1, 0, 4, 0)], [(1, 0, 0, 0)]]


def test_disjunctive_labels_give_one_edge_per_cube() -> None:
    aut = parse_hoa(hoa('States: 1\nStart: 0\nAP: 2 "a" "b"\nAcceptance: 1 Inf(0)', "State: 0\n[0&!1 | !0&1] 0 {0}\n[0&1 | !0&!1] 0"))
    assert_language(aut, "GF(a xor b)")
    assert aut.n_edges == 4


def test_implicit_labels_enumerate_letters() -> None:
    text = hoa(
        'name: "GFa & GFb"\nStates: 1\nStart: 0\nacc-name: generalized-Buchi 2\nAcceptance: 2 (Inf(0) & Inf(1))\n'
        'AP: 2 "a" "b"\nproperties: implicit-labels',
        "State: 0\n0 0 {0} 0 {1} 0 {0 1}",
    )
    assert parse_hoa(text) == HAND_BUILT["gfa_gfb"]


def test_state_labels_and_several_initial_states() -> None:
    # The adl/hoaf "à la Wring" example: state labels, state acceptance and two Start: items.
    text = hoa(
        'name: "GFa"\nStates: 2\nStart: 0\nStart: 1\nacc-name: Buchi\nAcceptance: 1 Inf(0)\nAP: 1 "a"',
        "State: [0] 0 {0}\n  0 1\nState: [!0] 1\n  0 1",
    )
    aut = parse_hoa(text)
    assert aut.n_states == 3 and aut.state_acc
    assert_language(aut, "GFa")


def test_state_marks_move_to_edges_and_unused_sets_are_dropped() -> None:
    text = hoa(
        'States: 2\nStart: 0\nAP: 2 "a" "b"\nAcceptance: 3 Inf(2) & Inf(0)',
        "State: 0 {1}\n[0] 1 {0}\n[!0] 0\nState: 1 {2}\n[1] 0\n[!1] 1",
    )
    aut = parse_hoa(text)
    assert aut.n_acc == 2 and not aut.state_acc
    assert edges_of(aut) == [[(0, 0, 1, 0), (1, 1, 0, 1)], [(0, 2, 0, 2), (1, 0, 2, 2)]]


def test_no_start_is_the_empty_language() -> None:
    aut = parse_hoa(hoa('States: 1\nAP: 1 "a"\nAcceptance: 0 t', "State: 0\n[t] 0"))
    assert aut.n_states == 1 and aut.n_edges == 0


def test_unreachable_states_are_dropped_and_states_renumbered() -> None:
    text = hoa(
        'States: 3\nStart: 2\nAP: 1 "a"\nAcceptance: 1 Inf(0)',
        "State: 0\n[t] 0\nState: 1\n[0] 2 {0}\n[!0] 1\nState: 2\n[0] 1",
    )
    assert edges_of(parse_hoa(text)) == [[(1, 1, 0, 0)], [(0, 1, 0, 1), (1, 0, 1, 0)]]


# --- errors -------------------------------------------------------------------------------------
BASE = 'States: 2\nStart: 0\nAP: 1 "a"\nAcceptance: 1 Inf(0)'


@pytest.mark.parametrize(
    ("text", "fragment", "line", "column"),
    [
        ("HOA: v2\nAcceptance: 0 t\n--BODY--\n--END--", "unsupported HOA version", 1, 6),
        ("States: 1\n", "expected 'HOA:'", 1, 1),
        (hoa('States: 1\nAP: 1 "a"', "State: 0"), "missing 'Acceptance:'", 4, 1),
        (hoa('Acceptance: 1 Fin(0)', ""), "unsupported acceptance condition Fin(0)", 2, 15),
        (hoa('Acceptance: 2 Inf(0) | Inf(1)', ""), "unsupported acceptance condition (Inf(0)|Inf(1))", 2, 15),
        (hoa('Acceptance: 1 Inf(!0)', ""), "unsupported acceptance condition Inf(!0)", 2, 15),
        (hoa('Acceptance: 1 Inf(1)', ""), "acceptance set 1 is not declared", 2, 19),
        (hoa(BASE, "State: 0\n[0] 0&1"), "universal branching", 8, 6),
        (hoa(BASE + "\nStart: 0&1", ""), "universal branching", 6, 9),
        (hoa(BASE, "State: 0\n[@x] 0"), "alias @x is used before it is defined", 8, 2),
        (hoa(BASE, "State: 0\n[1] 0"), "proposition 1 is not declared", 8, 2),
        (hoa(BASE, "State: 0\n[0] 2"), "state 2 is out of range", 8, 5),
        (hoa(BASE, "State: 0\n[0] 0 {1}"), "acceptance set 1 is not declared", 8, 8),
        (hoa(BASE, "State: 0\n[0] 0\nState: 0"), "state 0 is defined twice", 9, 8),
        (hoa(BASE, "State: 0\n0 1 0"), "implicit labels needs 2 edges", 7, 1),
        (hoa(BASE, "State: 0\n[0] 0 1"), "mixes labelled and unlabelled", 8, 7),
        (hoa(BASE, "State: [0] 0\n[0] 0"), "cannot have labelled edges", 8, 1),
        (hoa(BASE, "State: 0\n[0 & ] 0"), "expected a label", 8, 6),
        (hoa('AP: 2 "a"\nAcceptance: 0 t', ""), "announces 2 propositions but 1 are listed", 2, 5),
        (hoa('AP: 1 "a"\nAP: 1 "a"\nAcceptance: 0 t', ""), "'AP:' given twice", 3, 1),
        (hoa('Acceptance: 0 t\nFoo: 1', ""), "unsupported header item 'Foo:'", 3, 1),
        (BASE.join(["HOA: v1\n", "\n--BODY--\nState: 0 --ABORT--\n"]), "aborted (--ABORT--)", 7, 10),
        ("HOA: v1\nAcceptance: 0 t /* open", "unterminated comment", 2, 17),
        ("HOA: v1\nAcceptance: 0 t\n--BODY--\n--END--\nHOA: v1", "text after --END--", 5, 1),
        ("HOA: v1\nAcceptance: 0 t\n--BODY--\nState: 0 [t] 0", "expected 'State:' or --END--, got end of input", 4, 15),
        ("HOA: v1\nAcceptance: 0 t\n--BODY--\n--END-- #", "unexpected character '#'", 4, 9),
    ],
)
def test_errors_name_line_and_column(text: str, fragment: str, line: int, column: int) -> None:
    assert_syntax_error(parse_hoa, text, fragment, line, column)


def assert_syntax_error(reader: Callable[..., Buchi], text: str, fragment: str, line: int, column: int) -> None:
    """`reader(text)` fails with a message containing `fragment`, rendered at source:line:column."""
    with pytest.raises(AutomatonSyntaxError) as info:
        reader(text, source="aut.txt")
    err = info.value
    assert fragment in err.message
    assert (err.line, err.column) == (line, column)
    assert str(err).startswith(f"aut.txt:{line}:{column}: ")


def test_every_sample_word_set_is_exercised() -> None:
    """The random words of `assert_language` reach both verdicts on the samples (the check can fail)."""
    aut = parse_hoa((GOLDEN / "spot_ltl2tgba.hoa").read_text(encoding="utf-8"))
    rng = random.Random(1)
    verdicts = {accepts(aut, *random_word(rng, ["a", "b"])) for _ in range(150)}
    assert verdicts == {True, False}
