"""`ltlcraft eval`: verdict on stdout, exit 0/1, and caret messages with exit 2 on bad input."""
from __future__ import annotations

import random
import subprocess
import sys

import pytest

from ltlcraft.cli import main
from ltlcraft.logic.parse import parse, parse_word


@pytest.mark.parametrize(
    ("formula", "word", "verdict", "code"),
    [
        ("G(a -> F b)", "a; cycle{b; !b}", "true", 0),
        ("G(a -> F b)", "b; cycle{a}", "false", 1),
        ("[]<>a && <>[]!b", "cycle{a}", "true", 0),
        ("X X a", "b; cycle{b; a}", "true", 0),
    ],
)
def test_verdicts(capsys: pytest.CaptureFixture[str], formula: str, word: str, verdict: str, code: int) -> None:
    assert main(["eval", formula, "--word", word]) == code
    out, err = capsys.readouterr()
    assert out == verdict + "\n"
    assert err == ""


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["eval", "G(a U", "--word", "cycle{a}"], 'missing right operand for "U"'),
        (["eval", "a", "--word", "a; b"], 'missing "cycle{...}"'),
        (["eval", "a", "-w", "cycle{a & !a}"], "contradictory letter"),
    ],
)
def test_bad_input_exits_2_with_a_caret(capsys: pytest.CaptureFixture[str], argv: list[str], fragment: str) -> None:
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.startswith("ltlcraft eval: ") and fragment in err
    assert "\n>>> " in err and "^" in err and "Traceback" not in err


def test_word_is_required(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["eval", "a"])
    assert info.value.code == 2
    assert "--word" in capsys.readouterr().err


def test_help_explains_the_word_syntax(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["eval", "--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert "cycle{" in out and "Exit codes" in out


# Formulas exactly as Spot's randltl/ltlfilt print them (doc/org/randltl.org), words as Spot
# prints them (twa_word operator<<: "a & !b; cycle{...}"); verdicts by the fixpoint evaluator.
SPOT_PRINTED = [
    ("G((F(a | GXd) <-> (b | XX(0))) M 1)", "a; cycle{!a & b; d}"),
    ("(d xor G!(!c W 0)) R c", "c; cycle{c & d}"),
    ("X(0)", "cycle{1}"),
    ("F!a", "a; a; cycle{a}"),
    ("F(XG(F!b M Fb) W (b R a))", "!a & b; cycle{a & !b; b}"),
    ("G(a | Fb) W (FGb R !b)", "cycle{!a & !b}"),
    ("!(FGc <-> (c <-> Ga)) -> ((Ga W Fa) M F(c W a))", "a & c; cycle{a; c}"),
    ("G(((a xor Fc) W (G(a | b) R (b <-> !b))) <-> (b M 1))", "b; cycle{a & b; !a & c}"),
    ("0 R ((□p5 R p7) W p10)", "p7; cycle{p10}"),
    ("false V (p10 V (p10 || ([]p5 V p7)))", "cycle{p10 & p5}"),
    ("(FALSE) R ((p10=1) R ((p10=1) + ((G(p5=1)) R (p7=1))))", "cycle{p10}"),
    ("GFa & GFb & GFc & (GXb U (Fc U (Fc | (a R b))))", "cycle{a & b; c & b}"),
]


def _expected(formula: str, word: str) -> bool:
    from test_lasso import _tree, brute_force  # the independent evaluator

    return brute_force(_tree(parse(formula)), *parse_word(word))


@pytest.mark.parametrize(("formula", "word"), SPOT_PRINTED)
def test_spot_printed_formulas(capsys: pytest.CaptureFixture[str], formula: str, word: str) -> None:
    verdict = _expected(formula, word)
    assert main(["eval", formula, "--word", word]) == (0 if verdict else 1)
    assert capsys.readouterr() == ((f"{str(verdict).lower()}\n"), "")


def test_random_spot_printed_cases_end_to_end(capsys: pytest.CaptureFixture[str]) -> None:
    from test_lasso import brute_force, random_tree, random_word, spot_text, spot_word

    rng = random.Random(99)
    atoms = ("a", "b", "c", "d")
    for i in range(400):
        tree = random_tree(rng, atoms, rng.randint(1, 30), sugar=i % 3 == 0)
        prefix, loop = random_word(rng, atoms, max_prefix=4, max_loop=4)
        verdict = brute_force(tree, prefix, loop)
        code = main(["eval", spot_text(tree, rng, full=i % 4 == 0), "--word", spot_word(prefix, loop, atoms, rng)])
        assert (code, capsys.readouterr()) == (0 if verdict else 1, ("true\n" if verdict else "false\n", ""))


def _run(*argv: str) -> subprocess.CompletedProcess[bytes]:
    return subprocess.run([sys.executable, "-m", "ltlcraft", *argv], capture_output=True, timeout=60, check=False)


def test_real_process_stdout_and_exit_codes() -> None:
    # GF(F(a | GXd) <-> b) once the constants go: true when b holds forever and a recurs.
    formula, word = "G((F(a | GXd) <->\t(b | XX(0)))\n M 1)", "d;  cycle{a & b;b}"
    assert _expected(formula, word)
    yes = _run("eval", formula, "--word", word)
    no = _run("eval", "(d xor G!(!c W 0)) R c", "--word", "cycle{!c}")
    bad = _run("eval", "a S b", "--word", "cycle{a}")
    assert (yes.returncode, yes.stdout, yes.stderr) == (0, b"true\n", b"")
    assert (no.returncode, no.stdout, no.stderr) == (1, b"false\n", b"")
    assert bad.returncode == 2 and bad.stdout == b"" and b"Traceback" not in bad.stderr
    assert bad.stderr.startswith(b'ltlcraft eval: the past-time operator "S"')


def test_deeply_nested_formulas(capsys: pytest.CaptureFixture[str]) -> None:
    deep_x = "X " * 2000 + "a"  # X^2000 a: position 2000 of (a !a)^ω, even, so a holds
    deep_u = "".join(f"p{i} U (" for i in range(2000)) + "a" + ")" * 2000
    assert main(["eval", deep_x, "--word", "cycle{a; !a}"]) == 0
    assert main(["eval", deep_x, "--word", "!a; cycle{a; !a}"]) == 1
    assert main(["eval", deep_u, "--word", "p0 & p1; cycle{a}"]) == 0
    assert main(["eval", deep_u, "--word", "p0 & p1; cycle{p2}"]) == 1
    assert capsys.readouterr() == ("true\nfalse\ntrue\nfalse\n", "")


@pytest.mark.parametrize(
    ("word", "fragment"),
    [
        ("cycle{a | b}", "ambiguous letter"),  # Spot would accept: letters must denote one letter here
        ("cycle{a & !a}", "contradictory letter"),
        ("cycle{F a}", "must be a Boolean formula"),
    ],
)
def test_letters_must_denote_exactly_one_letter(capsys: pytest.CaptureFixture[str], word: str, fragment: str) -> None:
    assert main(["eval", "a", "--word", word]) == 2
    out, err = capsys.readouterr()
    assert out == "" and fragment in err and "^" in err
