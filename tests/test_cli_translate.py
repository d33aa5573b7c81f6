"""`ltlcraft translate`: formats, forms, -F files, statistics, and error reporting."""
from __future__ import annotations

import json
from pathlib import Path

import pytest
from test_hoa import assert_language

from ltlcraft.cli import build_parser, main
from ltlcraft.logic.hoa import parse_hoa
from ltlcraft.logic.never import parse_never


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(["translate", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def split_hoa(text: str) -> list[str]:
    return [chunk + "--END--\n" for chunk in text.split("--END--\n")[:-1]]


def test_default_is_a_tgba_in_hoa(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "G(a -> F b)")
    assert (code, err) == (0, "")
    aut = parse_hoa(out)
    assert aut.name == "G(a -> Fb)"
    assert_language(aut, "G(a -> F b)")


def test_ba_is_state_based(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "--ba", "GFa & GFb")
    aut = parse_hoa(out)
    assert code == 0 and aut.state_acc and aut.n_acc == 1
    assert_language(aut, "GFa & GFb")


def test_never_degeneralises_automatically(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "--tgba", "--format", "never", "GFa & GFb")
    assert code == 0 and out.startswith("never { /* GFa & GFb */\n")
    assert_language(parse_never(out), "GFa & GFb")


def test_dot(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "--format", "dot", "a U b")
    assert code == 0 and out.startswith('digraph "a U b" {\n') and out.endswith("}\n")


def test_exclusive_edges_read_one_atom(capsys: pytest.CaptureFixture[str]) -> None:
    _, plain, _ = run(capsys, "F a & F b")
    _, exclusive, _ = run(capsys, "--exclusive", "F a & F b")
    labels = [line.split("]")[0] + "]" for line in exclusive.splitlines() if line.startswith("[")]
    assert labels and all(label in ("[0]", "[1]") for label in labels)
    assert plain != exclusive


def test_file_skips_blank_lines_and_comments(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / "in.ltl"
    src.write_text("# missions\nGFa\n\n   # indented comment\n  a U b  \n", encoding="utf-8")
    code, out, _ = run(capsys, "Fa", "-F", str(src))
    names = [parse_hoa(chunk).name for chunk in split_hoa(out)]
    assert (code, names) == (0, ["Fa", "GFa", "a U b"])


def test_stats_print_one_json_object_per_formula(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / "in.ltl"
    src.write_text("GFa\nGFa & GFb\n", encoding="utf-8")
    code, out, _ = run(capsys, "--format", "stats", "-F", str(src))
    rows = [json.loads(line) for line in out.splitlines()]
    assert code == 0 and [r["formula"] for r in rows] == ["GFa", "GFa & GFb"]
    for row in rows:
        assert set(row) == {"formula", "states", "edges", "acceptance_sets", "time_ms"}
        assert row["states"] >= 1 and row["edges"] >= 1 and row["time_ms"] >= 0
    assert [r["acceptance_sets"] for r in rows] == [1, 2]


def test_bad_line_names_file_line_column_and_prints_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / "in.ltl"
    src.write_text("GFa\n# fine\n  G(a U\n", encoding="utf-8")
    code, out, err = run(capsys, "-F", str(src))
    assert (code, out) == (2, "")
    assert err.startswith(f"ltlcraft translate: {src}:3:7: ")


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        ((), "no formula: give FORMULA or -F FILE"),
        (("-F", "/nonexistent/in.ltl"), "cannot read /nonexistent/in.ltl: No such file or directory"),
        (("G(",), "G("),
    ],
)
def test_input_errors_exit_2(argv: tuple[str, ...], fragment: str, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, *argv)
    assert (code, out) == (2, "")
    assert err.startswith("ltlcraft translate: ") and fragment in err


def test_help_says_never_degeneralises() -> None:
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    text = " ".join(sub.choices["translate"].format_help().split())  # type: ignore[union-attr]
    assert "never: Spin never claim, which implies --ba (a TGBA is degeneralised automatically)" in text
    with pytest.raises(SystemExit) as info:
        main(["translate", "--ba", "--tgba", "a"])
    assert info.value.code == 2
