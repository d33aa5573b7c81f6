"""`ltlcraft cross`: ltlcraft against itself (BA vs TGBA, in and out of process, HOA and never
claims, with and without exclusivity), against Spin when installed, wrong tools caught with a
witness the LTL semantics confirms, and bad input refused."""
from __future__ import annotations

import csv
import io
import random
import re
import shlex
import shutil
import sys
from pathlib import Path

import pytest

from ltlcraft.cli import main
from ltlcraft.logic.buchi import accepts, intersect, is_empty
from ltlcraft.logic.crosscheck import Translation, cross_check
from ltlcraft.logic.formula import Not, Op
from ltlcraft.logic.hoa import to_hoa
from ltlcraft.logic.lasso import holds
from ltlcraft.logic.parse import parse, parse_word
from ltlcraft.logic.randltl import random_formula, random_formulas
from ltlcraft.logic.translate import translate

SPIN = shutil.which("spin")
SELF = shlex.quote(sys.executable) + " -m ltlcraft translate"


def cross(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, list[dict[str, str]], str]:
    code = main(["cross", *argv])
    out, err = capsys.readouterr()
    return code, list(csv.DictReader(io.StringIO(out))), err


@pytest.mark.parametrize("exclusive", [False, True])
def test_ba_and_tgba_agree_on_random_formulas(capsys: pytest.CaptureFixture[str], exclusive: bool) -> None:
    flags = ["--exclusive"] if exclusive else []
    code, rows, err = cross(capsys, "--random", "60", "--seed", "4", "--tool", "ltlcraft:ba", *flags)
    assert code == 0, err
    assert len(rows) == 60 * 2 * 2 and {r["tool"] for r in rows} == {"ltlcraft", "ltlcraft:ba"}
    assert all(r["exit_status"] == "ok" and int(r["states"]) >= 1 for r in rows)
    assert "60 formulas, 2 tools, 0 problems" in err


def test_external_ltlcraft_through_hoa_and_never_claims(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    formulas = tmp_path / "f.ltl"
    formulas.write_text("# a comment\nG(a -> F b)\n\nGF a & FG !b\na U (b W X c)\n")
    out = tmp_path / "out.csv"
    code, rows, err = cross(
        capsys, "-F", str(formulas), "--ba", "--csv", str(out),
        "--tool", f"{{hoa}}{SELF} --tgba %f > %O", "--tool", f"{{never}}{SELF} --format never -F %F > %O",
    )
    assert code == 0, err
    assert rows == []  # the CSV went to the file
    table = list(csv.DictReader(io.StringIO(out.read_text())))
    assert len(table) == 3 * 2 * 3 and {r["tool"] for r in table} == {"ltlcraft", "hoa", "never"}
    assert all(r["exit_status"] == "ok" for r in table)
    for r in table:  # in-process and subprocess TGBAs/BAs of the same formula have the same size
        if r["tool"] == "never":
            same = [s for s in table if s["formula"] == r["formula"] and s["tool"] == "ltlcraft"]
            assert same[0]["states"] == r["states"]


def test_a_wrong_tool_is_caught_with_a_confirmed_witness(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """A 'tool' that prints the automaton of G a whatever the formula: every formula whose language
    differs from G a's (or whose negation's does) is reported with a word the semantics confirms."""
    liar = tmp_path / "ga.hoa"
    liar.write_text(to_hoa(translate("G a")))
    code, _, err = cross(capsys, "F a", "--tool", f"{{liar}}cat {shlex.quote(str(liar))} > %O; : %f")
    assert code == 1
    lines = [line for line in err.splitlines() if "disagreement" in line]
    assert lines and all("liar's automaton" in line and "on Fa:" in line for line in lines)
    for line in lines:
        m = re.search(r"automaton of (.*) (accepts|rejects) the word (.*), which (violates|satisfies)", line)
        assert m is not None, line
        formula, verdict, word = parse(m.group(1)), m.group(2), parse_word(m.group(3))
        assert holds(formula, *word) == (verdict == "rejects")
        liar_aut = translate("G a")
        assert accepts(liar_aut, *word) == (verdict == "accepts")


def test_cross_check_blames_the_wrong_automaton_only() -> None:
    rng = random.Random(3)
    checked = 0
    while checked < 40:
        f = random_formula(rng, ("a", "b"), rng.randint(3, 10))
        wrong = random_formula(rng, ("a", "b"), rng.randint(2, 6))
        good = Translation("good", translate(f), translate(Not(f), form="ba"))
        bad = Translation("bad", translate(f, form="ba"), translate(wrong))
        findings = cross_check(f, [good, bad], [])
        assert all(x.tool == "bad" and x.negated for x in findings)
        for x in findings:
            assert holds(f, *x.word)  # the negation's automaton accepted a model of f
        # Products catch exactly the extra words: models of f that `wrong` accepts.
        assert bool(findings) == (not is_empty(intersect(translate(f), translate(wrong))))
        checked += 1


def test_random_formulas_are_distinct_deterministic_and_sized() -> None:
    first = random_formulas(200, seed=7)
    assert first == random_formulas(200, seed=7) and len(set(first)) == 200
    assert first != random_formulas(200, seed=8)
    assert all(f.atoms() <= {"p0", "p1", "p2", "p3"} and f.size <= 30 for f in first)


@pytest.mark.skipif(SPIN is None, reason="spin is not installed")
@pytest.mark.parametrize("exclusive", [False, True])
def test_agrees_with_spin(capsys: pytest.CaptureFixture[str], tmp_path: Path, exclusive: bool) -> None:
    rng = random.Random(12)
    lines: list[str] = []
    while len(lines) < 12:
        f = random_formula(rng, ("p0", "p1", "p2"), rng.randint(4, 9))
        if not any(g.op is Op.X for g in f.subformulas()):  # Debian's Spin has no next operator
            lines.append(str(f))
    formulas = tmp_path / "f.ltl"
    formulas.write_text("\n".join(lines) + "\n")
    flags = ["--exclusive"] if exclusive else []
    code, rows, err = cross(capsys, "-F", str(formulas), "--tool", "{spin}spin -f %s > %O", *flags)
    assert code == 0, err
    assert {r["tool"] for r in rows} == {"ltlcraft", "spin"} and all(r["exit_status"] == "ok" for r in rows)


@pytest.mark.parametrize(("argv", "message"), [
    (["--random", "3", "--tool", "tool %x > %O"], "unknown escape '%x'"),
    (["--random", "3", "--tool", "tool > %O"], "never receives the formula"),
    (["--random", "3", "--tool", "{}"], "empty command"),
    (["--random", "3", "--tool", "{a}t %f", "--tool", "{a}u %f"], "same name"),
    ([], "no formula"),
    (["-F", "/nonexistent/f.ltl"], "cannot read"),
])
def test_bad_input_exits_2_with_a_message(capsys: pytest.CaptureFixture[str], argv: list[str], message: str) -> None:
    code, _, err = cross(capsys, *argv)
    assert code == 2 and message in err and "Traceback" not in err


def test_bad_formula_is_located(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    bad = tmp_path / "bad.ltl"
    bad.write_text("G a\nF (b\n")
    code, rows, err = cross(capsys, "-F", str(bad))
    assert code == 2 and f"{bad}:2:" in err and rows == []


def test_failing_tools_are_reported_and_exit_1(capsys: pytest.CaptureFixture[str]) -> None:
    code, rows, err = cross(capsys, "G a", "--tool", "{fails}false %f", "--tool", "{junk}echo %f")
    assert code == 1
    status = {r["tool"]: r["exit_status"] for r in rows}
    assert status == {"ltlcraft": "ok", "fails": "error", "junk": "error"}
    assert "fails failed on Ga: exit code 1" in err and "junk failed on Ga: the output is neither" in err
