"""Parser: Spot/Spin syntax, precedence and associativity, atom lexing, errors, round trips, words."""
from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import formulas

from ltlcraft.errors import FormulaSyntaxError
from ltlcraft.logic.formula import (
    FALSE, TRUE, And, Equiv, F, G, Implies, M, Not, Or, R, U, W, X, Xor, ap,
)
from ltlcraft.logic.parse import parse, parse_word

a, b, c, d = ap("a"), ap("b"), ap("c"), ap("d")

PRECEDENCE = [
    # STYLE.md §3(a) and §2 examples
    ("GFa", G(F(a))),
    ("a U b U c", U(a, U(b, c))),
    ("a U b & c", And(U(a, b), c)),
    ("F a U b", U(F(a), b)),
    ("!a U b", U(Not(a), b)),
    ("a -> b -> c", Implies(a, Implies(b, c))),
    ("a <-> b <-> c", Equiv(a, Equiv(b, c))),
    ("a -> b <-> c", Implies(a, Equiv(b, c))),
    ("aUb", ap("aUb")),
    ("X0", ap("X0")),
    ("X 0", FALSE),
    ("1U a", F(a)),
    ("0R a", G(a)),
    ("Fab", F(ap("ab"))),
    ('G"GFa"', G(ap("GFa"))),
    # the ladder: -> < | < xor < & < U R W M < F G X !
    ("a | b -> c", Implies(Or(a, b), c)),
    ("a -> b | c", Implies(a, Or(b, c))),
    ("a | b xor c", Or(a, Xor(b, c))),
    ("a xor b | c", Or(Xor(a, b), c)),
    ("a xor b & c", Xor(a, And(b, c))),
    ("a & b xor c", Xor(And(a, b), c)),
    ("a xor b xor c", Xor(Xor(a, b), c)),
    ("a & b U c", And(a, U(b, c))),
    ("a R b W c M d", R(a, W(b, M(c, d)))),
    ("a U b R c", U(a, R(b, c))),
    ("X a U b", U(X(a), b)),
    ("G a R b", R(G(a), b)),
    ("!F a", Not(F(a))),
    ("F!a", F(Not(a))),
    ("X!X a", X(Not(X(a)))),
    ("!a & b", And(Not(a), b)),
    ("a | b & c", Or(a, And(b, c))),
    # operator splitting and atoms
    ("FGa", F(G(a))),
    ("XXa", X(X(a))),
    ("FXa", F(X(a))),
    ("GF(a)", G(F(a))),
    ("F(a)U b", U(F(a), b)),
    ("FX0", F(ap("X0"))),
    ("F1", ap("F1")),
    ("Ua", ap("Ua")),
    ("a.b_1", ap("a.b_1")),
    ("trueish", ap("trueish")),
    ("TRUE | False", TRUE),
    ("true & x", ap("x")),
    ('"a b" U "U"', U(ap("a b"), ap("U"))),
    # aliases (Spot and Spin)
    ("~a && b || c", Or(And(Not(a), b), c)),
    ("a /\\ b \\/ c", Or(And(a, b), c)),
    ("a + b", Or(a, b)),
    ("a => b", Implies(a, b)),
    ("a --> b", Implies(a, b)),
    ("a <=> b", Equiv(a, b)),
    ("a <--> b", Equiv(a, b)),
    ("a ^ b", Xor(a, b)),
    ("[]<>a", G(F(a))),
    ("<>[]a", F(G(a))),
    ("()a", X(a)),
    ("X[!]a | X[!] b", Or(X(a), X(b))),
    ("a V b", R(a, b)),
    ("[](a -> <>b)", G(Implies(a, F(b)))),
    ("[] (p U q) && <> !r", And(G(U(ap("p"), ap("q"))), F(Not(ap("r"))))),
    # Spot-printed formulas
    ("G((F(a | GXd) <-> (b | XX(0))) M 1)", G(F(Equiv(F(Or(a, G(X(d)))), b)))),
    ("(d xor G!(!c W 0)) R c", R(Xor(d, G(Not(G(Not(c))))), c)),
    ("G(a -> (b R !c))", G(Implies(a, R(b, Not(c))))),
    ("a\n  U\n b", U(a, b)),
    # Audit against Spot's own sources (spot/parsetl/parsetl.yy "Priorities", scantl.ll rules).
    ("a <-> b -> c", Equiv(a, Implies(b, c))),  # %right OP_IMPLIES OP_EQUIV: one level, right
    ("a -> b <-> c -> d", Implies(a, Equiv(b, Implies(c, d)))),
    ("a & b | c & d", Or(And(a, b), And(c, d))),  # %left OP_OR < %left OP_AND
    ("a U b W c", U(a, W(b, c))),  # %right OP_U OP_S OP_R OP_M OP_W: one level, right
    ("a M b R c", M(a, R(b, c))),
    ("!a xor b", Xor(Not(a), b)),
    ("a * b U c", And(a, U(b, c))),  # Wring's `*` is and in LTL (subformula OP_STAR subformula)
    ("a=0 U b=1", U(Not(a), b)),  # Wring's postfix negation/assertion (booleanatom OP_POST_NEG)
    ("a Ub", U(a, b)),  # scantl.ll:475 state not_prop: after an operand no atom starts with U R V W M
    ("(a)Ub", U(a, b)),
    ('"x"Rb', R(ap("x"), b)),
    ("a M1", F(a)),
    ("c Wb", W(c, b)),
    ("Ub", ap("Ub")),  # ... but at the start of an operand `Ub` is an atom (scantl.ll:462)
    ("FalseU a", a),  # [fF][aA][lL][sS][eE] is matched before F (scantl.ll:254): 0 U a
    ("True | a", TRUE),
    ("TRUEx", ap("TRUEx")),
    ("falsex", ap("falsex")),
    ("xor1", ap("xor1")),  # longest match: longer than the xor keyword
    ("Sa", ap("Sa")),
    ("_x & .", And(ap("_x"), ap("."))),
    ("F0 | G1", Or(ap("F0"), ap("G1"))),  # [FGX][0-9][a-zA-Z0-9_.]* (scantl.ll:463)
    ("X[3]a", X(X(X(a)))),  # TSLF sugar, tl.tex "Syntactic Sugar"; nested_unop_range in formula.cc
    ("X[0]a", a),
    ("X[!]a", X(a)),  # strong next: equal to X on infinite words (tl.tex Semantics)
    ("X[2!]a", X(X(a))),
    ("X []a", X(G(a))),  # "X"[ \t\n\r]*"[]" yyless(1): X[]f = X G f
    ("F[1:3]a", X(Or(a, X(Or(a, X(a)))))),
    ("F[3:1]a", X(Or(a, X(Or(a, X(a)))))),  # nested_unop_range swaps reversed bounds
    ("F[2..]a", X(X(F(a)))),
    ("G[1,$]a", X(G(a))),
    ("G[0 to 1]a", And(a, X(a))),
    ("F[1:inf] a U b", U(X(F(a)), b)),  # %precedence OP_F OP_G OP_FREP OP_GREP: above U
    ("□◇a", G(F(a))),  # UTF-8 operators (scantl.ll BOX DIAMOND ARROWL ...)
    ("a → b ↔ c", Implies(a, Equiv(b, c))),
    ("¬a ∧ b ∨ c", Or(And(Not(a), b), c)),
    ("○a ⊕ Ⓧb", Xor(X(a), X(b))),
    ("a\u0305 & b", And(Not(a), b)),  # combining overline: OP_POST_NEG
    ("a /* note /* nested */ */ & b", And(a, b)),  # comments nest (scantl.ll in_COMMENT)
    ('"a\\\\b" | "x\\y"', Or(ap("a\\b"), ap("xy"))),  # in_STRING: \\. is the next character
    ('"multi\nline"', ap("multi\nline")),
    ("\tG\r\n(\ra\n)", G(a)),  # [ \t\n\r]+ is whitespace
]


@pytest.mark.parametrize(("text", "expected"), PRECEDENCE)
def test_precedence_and_lexing(text: str, expected: object) -> None:
    assert parse(text) is expected


ERRORS = [
    # (input, message fragment, line, column)
    ("", "empty formula", 1, 1),
    ("   ", "empty formula", 1, 1),
    ("a U", 'missing right operand for "U"', 1, 3),
    ("G(a U)", 'missing right operand for "U"', 1, 5),
    ("a &&", 'missing right operand for "&&"', 1, 3),
    ("a -> ", 'missing right operand for "->"', 1, 3),
    ("a & & b", 'missing right operand for "&"', 1, 3),
    ("X", 'missing operand for "X"', 1, 1),
    ("a & G", 'missing operand for "G"', 1, 5),
    ("(a", "missing closing parenthesis", 1, 1),
    ("G((a U b)", "missing closing parenthesis", 1, 2),
    ("a)", 'unexpected ")"', 1, 2),
    ("(a))", 'unexpected ")"', 1, 4),
    ("( )", "empty parentheses", 1, 1),
    ("& a", 'missing left operand for "&"', 1, 1),
    ("(U b)", 'missing left operand for "U"', 1, 2),
    ("a b", 'missing operator before "b"', 1, 3),
    ("(a) X b", 'missing operator before "X"', 1, 5),
    ("a % b", "unknown character", 1, 3),
    ("X[a", 'unexpected "a" in X[...]', 1, 3),  # scantl.ll sqbracket state: only numbers, separators, ] and !]
    ('"abc', "unclosed string", 1, 1),  # scantl.ll in_STRING <<EOF>>
    ('G ""', "empty atomic proposition name", 1, 3),
    ("2a", "must not start with a digit", 1, 1),
    ("a & 10", 'missing operator before "0"', 1, 6),
    ("a &\n  (b U", 'missing right operand for "U"', 2, 6),
    # Spot rejects these too (scantl.ll / parsetl.yy); ltlcraft names the reason.
    ("a S b", 'past-time operator "S"', 1, 3),  # OP_S "strict until": not LTL on infinite words
    ("{a} U b", "SERE", 1, 1),
    ("a ; b", "SERE", 1, 3),
    ("first_match(a)", "SERE", 1, 1),
    ("X[1:2] a", "X[...] expects one number", 1, 1),
    ("F[3] a", "F[n:m] expects two parameters", 1, 1),  # parsetl.yy: "F[n:m] expects two parameters"
    ("G[:3] a", "G[n:m] expects two parameters", 1, 1),
    ("X[255] a", "exceeds maximum supported repetition (254)", 1, 3),  # fnode::unbounded() = 255
    ("F[2:", "missing closing bracket", 1, 1),
    ("G[2:$]", 'missing operand for "G[2:$]"', 1, 1),
    ("Falsey", 'missing operator before "y"', 1, 6),  # false, then the atom y
    ("a\fb", "unknown character U+000C", 1, 2),  # only [ \t\n\r] are blanks
    ("/**/ a", "unclosed comment", 1, 1),  # "/""*"+ swallows both stars, as in Spot
    ("(a)=0", "may only follow an atomic proposition", 1, 4),
    ('"a\\"b"', "double quote", 1, 1),
    ("1a", 'missing operator before "a"', 1, 2),
    # The first syntax error wins: the text after it is never scanned (here not even lexically valid).
    ('a b "unclosed', 'missing operator before "b"', 1, 3),
    ("a ) %", 'unexpected ")" without matching "("', 1, 3),
    ("(a U) /* open", 'missing right operand for "U"', 1, 4),
    ("G\n  (b X 2a", 'missing operator before "X"', 2, 6),
]


@pytest.mark.parametrize(("text", "fragment", "line", "column"), ERRORS)
def test_syntax_errors(text: str, fragment: str, line: int, column: int) -> None:
    with pytest.raises(FormulaSyntaxError) as info:
        parse(text)
    err = info.value
    assert fragment in err.message
    assert (err.line, err.column) == (line, column)
    assert "^" in str(err) and "Lark" not in str(err) and "Token" not in str(err)


def test_error_offsets_point_into_the_enclosing_file() -> None:
    with pytest.raises(FormulaSyntaxError) as info:
        parse("G(a U)", source="mission.yaml", line_offset=6, col_offset=10)
    err = info.value
    assert (err.line, err.column, err.source) == (7, 15, "mission.yaml")
    rendered = str(err).splitlines()
    assert rendered[0].startswith("mission.yaml:7:15: missing right operand")
    # the caret sits under the `U` of the shown line
    assert rendered[2].index("^") - len("    ") == rendered[1].index("U") - len(">>> ")


def test_errors_on_later_lines_keep_their_own_column() -> None:
    with pytest.raises(FormulaSyntaxError) as info:
        parse("a &\n(b U", line_offset=2, col_offset=8)
    assert (info.value.line, info.value.column) == (4, 4)


@settings(max_examples=300, deadline=None)
@given(formulas())
def test_printing_reparses_to_the_same_object(f: object) -> None:
    assert parse(str(f)) is f


@settings(max_examples=200, deadline=None)
@given(formulas(atoms=("X0", "F1x", "trueish", "a b", "U", "xor", "0", "G", "alse", "S", "Ub")))
def test_printing_reparses_with_awkward_atom_names(f: object) -> None:
    assert parse(str(f)) is f


def test_atom_names_needing_quotes_round_trip() -> None:
    for name in ["X0", "F1x", "true", "False", "U", "xor", "a b", "1a", "0", "F", "Fa", "GFa", "é",
                 "alse", "ALSEx", "S", "V", "first_match", "a\\b", "multi\nline", "Falsey", "Ua"]:
        f = X(U(ap(name), ap("b")))
        assert parse(str(f)) is f


WORDS = [
    ("a & !b; b; cycle{a; !a & c}", ((frozenset("a"), frozenset("b")), (frozenset("a"), frozenset("c")))),
    ("cycle{1}", ((), (frozenset(),))),
    ("true; cycle{ a & b }", ((frozenset(),), (frozenset("ab"),))),
    ("!a;cycle{!b}", ((frozenset(),), (frozenset(),))),
    ('"x y"; cycle{a}', ((frozenset({"x y"}),), (frozenset("a"),))),
    # word.cc parses each letter with parse_infix_boolean: any Boolean formula fixing its atoms
    ("a;  b; cycle{!(a | b)}", ((frozenset("a"), frozenset("b")), (frozenset(),))),
    ("cycle{a & (b <-> a)}", ((), (frozenset("ab"),))),
    ("!a & b;cycle{a & !b; 1}", ((frozenset("b"),), (frozenset("a"), frozenset()))),
    ('"cycle{" ; cycle{"}"}', ((frozenset({"cycle{"}),), (frozenset({"}"}),))),  # skip_next_formula: quotes
    ("cycle{a;\n\tb}", ((), (frozenset("a"), frozenset("b")))),
]


@pytest.mark.parametrize(("text", "expected"), WORDS)
def test_parse_word(text: str, expected: object) -> None:
    assert parse_word(text) == expected


WORD_ERRORS = [
    ("", "empty word", 1),
    ("a; b", 'missing "cycle{...}"', 5),
    ("cycle{}", "empty cycle", 1),
    ("cycle{ }", "empty cycle", 1),
    ("a; cycle{b", 'missing closing "}"', 4),
    ("a cycle{b}", 'missing ";"', 3),
    ("cycle{b} c", "unexpected text", 10),
    ("a}; cycle{b}", 'expected ";" between letters', 2),
    ("a;;cycle{b}", "empty letter", 3),
    ("cycle{a; b;}", "empty letter", 12),
    ("cycle{a & !a}", "contradictory letter", 7),
    ("cycle{a | b}", "ambiguous letter", 7),  # word.cc accepts any Boolean formula; ours must fix its atoms
    ("cycle{a xor b}", "ambiguous letter", 7),
    ("cycle{b | !b}", "ambiguous letter", 7),
    ("cycle{0}", "contradictory letter", 7),
    ("b; cycle{a; X b}", "must be a Boolean formula", 13),  # word.cc: parse_infix_boolean
    ("a; cycle{b & }", 'missing right operand for "&"', 12),
]


@pytest.mark.parametrize(("text", "fragment", "column"), WORD_ERRORS)
def test_parse_word_errors(text: str, fragment: str, column: int) -> None:
    with pytest.raises(FormulaSyntaxError) as info:
        parse_word(text)
    assert fragment in info.value.message
    assert info.value.column == column
    assert str(info.value).splitlines()[1] == f">>> {text}"


# Precedence oracle independent of the parser: Spot's table (parsetl.yy "Priorities") drives a
# printer that writes as few parentheses as possible, in any of the accepted spellings; parsing
# that text must give exactly the formula the smart constructors build from the tree.
BINARY_SYNTAX = {  # operator: (level, right-associative, constructor, spellings)
    "->": (1, True, Implies, ("->", "=>", "-->", "→")),
    "<->": (1, True, Equiv, ("<->", "<=>", "<-->", "↔")),
    "|": (2, False, Or, ("|", "||", "\\/", "+", "∨")),
    "xor": (3, False, Xor, ("xor", "^", "⊕")),
    "&": (4, False, And, ("&", "&&", "/\\", "*", "∧")),
    "U": (5, True, U, ("U",)), "R": (5, True, R, ("R", "V")), "W": (5, True, W, ("W",)), "M": (5, True, M, ("M",)),
}
PREFIX_SYNTAX = {  # operator: (constructor, spellings)
    "!": (Not, ("!", "~", "¬")), "X": (X, ("X", "()", "○", "X[!]")), "F": (F, ("F", "<>", "◇")),
    "G": (G, ("G", "[]", "□")), "X[2]": (lambda f: X(X(f)), ("X[2]",)), "G[1:$]": (lambda f: X(G(f)), ("G[1:$]",)),
}
LEAVES = {"a": a, "b": b, "c": c, "1": TRUE, "0": FALSE, "true": TRUE, "False": FALSE}
PREFIX_LEVEL = 6


@st.composite
def _tree(draw: st.DrawFn, size: int) -> tuple:
    """A raw syntax tree with `size` nodes: leaves are mostly atoms (constants collapse formulas)."""
    if size <= 1:
        return (draw(st.sampled_from(["a", "b", "c"] * 3 + sorted(set(LEAVES) - {"a", "b", "c"}))),)
    if size == 2 or draw(st.integers(0, 9)) < 3:
        return draw(st.sampled_from(sorted(PREFIX_SYNTAX))), draw(_tree(size - 1))
    left = draw(st.integers(1, size - 2))
    return draw(st.sampled_from(sorted(BINARY_SYNTAX))), draw(_tree(left)), draw(_tree(size - 1 - left))


def _build(tree: tuple) -> object:
    """The formula the smart constructors make of `tree` (the expected parse)."""
    if len(tree) == 1:
        return LEAVES[tree[0]]
    if len(tree) == 2:
        return PREFIX_SYNTAX[tree[0]][0](_build(tree[1]))
    return BINARY_SYNTAX[tree[0]][2](_build(tree[1]), _build(tree[2]))


def _show(tree: tuple, draw: st.DrawFn) -> tuple[str, int]:
    """(text with minimal parentheses, precedence level of its top operator)."""
    if len(tree) == 1:
        return tree[0], PREFIX_LEVEL
    if len(tree) == 2:
        text, level = _show(tree[1], draw)
        spelling = draw(st.sampled_from(PREFIX_SYNTAX[tree[0]][1]))
        return f"{spelling} {text if level == PREFIX_LEVEL else f'({text})'}", PREFIX_LEVEL
    level, right, _, spellings = BINARY_SYNTAX[tree[0]]
    (left_text, left_level), (right_text, right_level) = _show(tree[1], draw), _show(tree[2], draw)
    if left_level < level or (left_level == level and right):
        left_text = f"({left_text})"
    if right_level < level or (right_level == level and not right):
        right_text = f"({right_text})"
    space = draw(st.sampled_from([" ", "  ", "\n", " /* c */ "]))
    return f"{left_text}{space}{draw(st.sampled_from(spellings))} {right_text}", level


@st.composite
def minimally_parenthesised(draw: st.DrawFn) -> tuple[str, object]:
    """(minimally parenthesised text, expected formula) of a random tree of up to 30 nodes."""
    tree = draw(st.integers(1, 30).flatmap(_tree))
    return _show(tree, draw)[0], _build(tree)


@settings(max_examples=300, deadline=None)
@given(minimally_parenthesised())
def test_grammar_applies_spots_precedence_and_associativity(case: tuple[str, object]) -> None:
    text, expected = case
    assert parse(text) is expected


def test_nesting_depth_is_limited_by_memory_only() -> None:
    # 5,000 levels mixing every construct (the default recursion limit is 1,000); expected built bottom-up.
    wrappers = [
        ("(", ")", lambda f: f), ("!(", ")", Not), ("X ", "", X), ("a U (", ")", lambda f: U(a, f)),
        ("b & (", ")", lambda f: And(b, f)), ("X[2] ", "", lambda f: X(X(f))), ("c -> ", "", lambda f: Implies(c, f)),
    ]
    chosen = [wrappers[(i * 3) % len(wrappers)] for i in range(5000)]
    text = "".join(w[0] for w in chosen) + "d" + "".join(w[1] for w in reversed(chosen))
    expected = d
    for _, _, build in reversed(chosen):
        expected = build(expected)
    assert parse(text) is expected
    with pytest.raises(FormulaSyntaxError) as info:
        parse(text[:-1])
    assert info.value.message == "missing closing parenthesis"
