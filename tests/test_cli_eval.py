"""`ltlcraft eval`: verdict on stdout, exit 0/1, and caret messages with exit 2 on bad input."""
from __future__ import annotations

import pytest

from ltlcraft.cli import main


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
