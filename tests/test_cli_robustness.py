"""A hostile user's view of the finished commands: every bad input gives one clear message (with
file:line:column where there is one) and exit 2, a negative result exits 1, and no case leaves a
traceback or a stray file behind."""
from __future__ import annotations

import dataclasses
import gzip
import json
import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

import ltlcraft.commands.schema
from ltlcraft.mission.codec import mission_to_json
from ltlcraft.cli import main
from ltlcraft.mission.spec import load_mission
from ltlcraft.trace import TraceWriter

ROOT = Path(__file__).parents[1]
SPEC = (ROOT / "specs" / "until.yaml").read_text(encoding="utf-8")
MISSION = load_mission(ROOT / "specs" / "until.yaml")


def spec_with(old: str, new: str) -> str:
    assert old in SPEC, old
    return SPEC.replace(old, new, 1)


def cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    """Exit code (argparse's SystemExit included), stdout, stderr; stderr never holds a traceback."""
    try:
        code = main(list(argv))
    except SystemExit as exit_:
        code = int(exit_.code or 0)
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


def files(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


@pytest.fixture
def here(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.chdir(tmp_path)
    return tmp_path


# -- mission files --------------------------------------------------------------------------------

U1 = "U1: {center: [0.90, 0.90], radius: 0.15}"
U6 = "U6: {center: [2.10, 3.30], radius: 0.15}"
GOAL_A = 'goal: "(!deliver U fetch) & GF deliver & GF charge"'
SERVICES_A = "services: {U1: [fetch], U2: [deliver], U3: [charge]}"

SPEC_CASES: list[tuple[str, str | bytes, int, str]] = [
    ("empty", "", 2, "m.yaml: empty file"),
    ("comments only", "# nothing\n  \n", 2, "m.yaml: empty file"),
    ("binary", bytes(range(256)), 2, "m.yaml: not UTF-8 text"),
    ("latin-1", SPEC.replace("until", "ünt").encode("latin-1"), 2, "not UTF-8 text"),
    ("NUL byte", SPEC + "\0", 2, "m.yaml:23:1: YAML syntax error: character U+0000 is not allowed"),
    ("tab indent", SPEC.replace("  U1:", "\tU1:"), 2, "m.yaml:7:1: YAML syntax error"),
    ("top-level list", "- regions\n- agents\n", 2, "m.yaml:1:1: expected a mission"),
    ("duplicate top key", SPEC + "name: again\n", 2, "m.yaml:23:1: name: duplicate key"),
    ("duplicate region", spec_with("  U6:", f"  {U1}\n  U6:"), 2, "m.yaml:12:3: regions.U1: duplicate key"),
    ("NaN", spec_with("radius: 0.15}", "radius: .nan}"), 2, "m.yaml:7:38: regions.U1.radius: expected a finite number"),
    ("inf", spec_with("[0.90, 0.90]", "[.inf, 0.90]"), 2, "m.yaml:7:17: regions.U1.center[0]: expected a finite"),
    ("1e400 overflows", SPEC + "planner: {suffix_weight: 1e400}\n", 2, "planner.suffix_weight: expected a finite"),
    ("huge integer", SPEC + f"simulation: {{cycles: {'9' * 30}}}\n", 2, "simulation.cycles: expected an integer >= 1"),
    ("huge integer as a float", SPEC + f"planner: {{suffix_weight: {'9' * 400}}}\n", 2, "too large"),
    ("zero", SPEC + "simulation: {dt: 0}\n", 2, "m.yaml:23:18: simulation.dt: expected a number > 0, got 0"),
    ("negative", SPEC + "object: {stiffness: -3}\n", 2, "object.stiffness: expected a number > 0"),
    ("string version", spec_with("version: 1", 'version: "1"'), 2, "m.yaml:3:10: version: expected an integer"),
    ("future version", spec_with("version: 1", "version: 2"), 2, "unsupported format version 2"),
    ("unknown key", SPEC + "planer: {}\n", 2, "m.yaml:23:1: planer: unknown key 'planer'; did you mean 'planner'?"),
    ("merge of a scalar", spec_with(U6, "U6: {<<: 5, center: [2.1, 3.3]}"), 2, "m.yaml:12:12: regions.U6: expected a mapping"),
    ("one agent", SPEC.split("  B:")[0], 2, "agents: expected exactly 2 agents"),
    ("nested too deeply", "regions: " + "[" * 5000 + "]" * 5000, 2, "m.yaml: YAML nested too deeply"),
    ("agent without services", spec_with(SERVICES_A, "services: {}"), 2,
     "m.yaml:17:15: agents.A.services: expected at least one region with a service"),
    ("services as a list", spec_with(SERVICES_A, "services: [fetch]"), 2, "expected a mapping of region names"),
    ("service with a double quote", spec_with("U1: [fetch]", "U1: ['fe\"tch']"), 2,
     "m.yaml:17:21: agents.A.services.U1[0]: service name 'fe\"tch' contains a double quote"),
    ("service at an unknown region", spec_with("U1: [fetch]", "U9: [fetch]"), 2, "unknown region 'U9'"),
    ("unknown service in goal", spec_with("GF charge\"", "GF charge & F fly\""), 2,
     "m.yaml:18:11: agents.A.goal: the goal names service 'fly'"),
    ("other agent's service in goal", spec_with("GF charge\"", "GF charge & F open\""), 2, "a service of agent B"),
    ("unicode in goal", spec_with("GF charge\"", "GF charge & ☃\""), 2, "m.yaml:18:58: agents.A.goal: unknown character"),
    ("unparsable goal", spec_with("GF charge\"", "GF (charge\""), 2, "m.yaml:18:49: agents.A.goal: missing closing"),
    ("unbalanced quote", spec_with('goal: "(!deliver', 'goal: "(!deliver U fetch\n  B:\n'), 2,
     "agents.A.goal: missing operator before \"B\" (the quoted goal runs from line 18 to line 20: "
     "is its closing quote missing?)"),
    ("block goal", spec_with(GOAL_A, "goal: |\n      GF deliver\n      & GF ((charge"), 2, "m.yaml:20:"),
    ("unsatisfiable goal", spec_with("GF charge\"", "GF charge & G !charge\""), 1, "agent A: no plan satisfies"),
]


@pytest.mark.parametrize(("text", "code", "fragment"), [c[1:] for c in SPEC_CASES], ids=[c[0] for c in SPEC_CASES])
def test_bad_mission_files(here: Path, capsys, text: str | bytes, code: int, fragment: str) -> None:
    path = here / "m.yaml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8"))
    got, out, err = cli(capsys, "compile", str(path.name))
    assert (got, out) == (code, "")
    assert fragment in err and err.count("ltlcraft compile:") == 1
    assert files(here) == {"m.yaml"}


GOOD_SPEC_VARIANTS = [
    ("CRLF line ends", SPEC.replace("\n", "\r\n")),
    ("byte order mark", "\ufeff" + SPEC),
    ("anchor and alias", spec_with(U1, "U1: &r {center: [0.90, 0.90], radius: 0.15}").replace(U6, "U6: *r")),
    ("merge key", spec_with(U1, "U1: &r {center: [0.90, 0.90], radius: 0.15}").replace(U6, "U6: {<<: *r, center: [2.1, 3.3]}")),
]


@pytest.mark.parametrize("text", [t for _, t in GOOD_SPEC_VARIANTS], ids=[n for n, _ in GOOD_SPEC_VARIANTS])
def test_yaml_spellings_of_the_same_mission_load(tmp_path: Path, text: str) -> None:
    path = tmp_path / "m.yaml"
    path.write_text(text, encoding="utf-8", newline="")
    mission = load_mission(path)
    assert mission.agents == MISSION.agents
    assert [r.name for r in mission.regions] == [r.name for r in MISSION.regions]
    assert mission.planner == MISSION.planner


def test_merge_key_entries_are_overridden_by_explicit_ones(tmp_path: Path) -> None:
    path = tmp_path / "m.yaml"
    path.write_text(spec_with(U1, "U1: &r {center: [0.90, 0.90], radius: 0.15}")
                    .replace(U6, "U6: {<<: *r, center: [2.1, 3.3], radius: 0.2}"))
    u6 = {r.name: r for r in load_mission(path).regions}["U6"]
    assert (u6.center, u6.radius) == ((2.1, 3.3), 0.2)


@pytest.mark.parametrize(("make", "fragment"), [
    (lambda p: None, "m.yaml: no such file"),
    (lambda p: p.mkdir(), "m.yaml: is a directory, not a mission file"),
])
def test_missing_or_directory_spec(here: Path, capsys, make: Callable[[Path], None], fragment: str) -> None:
    make(here / "m.yaml")
    before = files(here)
    code, _, err = cli(capsys, "compile", "m.yaml")
    assert code == 2 and err.startswith(f"ltlcraft compile: {fragment}") and err.count("\n") == 1
    assert files(here) == before


# -- output paths ---------------------------------------------------------------------------------

@pytest.mark.parametrize(("out", "fragment"), [
    ("m.yaml", "m.yaml: refusing to overwrite the input file m.yaml"),
    ("folder", "folder: is a directory"),
    ("m.yaml/plan.json", "m.yaml/plan.json: cannot write (m.yaml is not a directory)"),
])
def test_compile_out_that_cannot_be_written(here: Path, capsys, out: str, fragment: str) -> None:
    (here / "m.yaml").write_text(SPEC)
    (here / "folder").mkdir()
    code, _, err = cli(capsys, "compile", "m.yaml", "--out", out)
    assert code == 2 and fragment in err
    assert files(here) == {"m.yaml", "folder"}
    assert (here / "m.yaml").read_text() == SPEC


def test_compile_out_creates_missing_folders(here: Path, capsys) -> None:
    (here / "m.yaml").write_text(SPEC)
    assert cli(capsys, "compile", "m.yaml", "--out", "a/b/plan.json")[0] == 0
    assert set(json.loads((here / "a/b/plan.json").read_text())["agents"]) == {"A", "B"}
    assert files(here) == {"m.yaml", "a", "a/b", "a/b/plan.json"}


# -- formulas and words ---------------------------------------------------------------------------

@pytest.mark.parametrize(("argv", "code", "fragment"), [
    (["eval", "G(a ->", "-w", "cycle{a}"], 2, 'missing right operand for "->"'),
    (["eval", 'G "a', "-w", "cycle{a}"], 2, "unclosed string"),
    (["eval", "G é", "-w", "cycle{é}"], 2, 'unknown character "é"'),
    (["eval", "", "-w", "cycle{a}"], 2, "empty formula"),
    (["eval", "G a", "-w", "a; cycle{"], 2, 'missing closing "}"'),
    (["eval", "G a", "-w", "a; b"], 2, 'missing "cycle{...}"'),
    (["eval", "G a", "-w", "cycle{}"], 2, "empty cycle"),
    (["eval", "G a"], 2, "the following arguments are required: --word"),
    (["eval", "G a", "-w", "a; cycle{!a}"], 1, ""),
    (["translate"], 2, "no formula: give FORMULA or -F FILE"),
    (["translate", "F (a"], 2, "missing closing parenthesis"),
    (["translate", "F a", "--format", "xml"], 2, "invalid choice: 'xml'"),
    (["translate", "X" * 3000 + "a"], 2, "FORMULA: formula nested 3000 levels deep; the translator handles"),
    (["translate", "-F", "absent.ltl"], 2, "cannot read absent.ltl: No such file"),
    (["frob"], 2, "invalid choice: 'frob'"),
    (["compile", "--frob"], 2, "unrecognized arguments: --frob"),
])
def test_bad_formulas_words_and_arguments(here: Path, capsys, argv: list[str], code: int, fragment: str) -> None:
    got, _, err = cli(capsys, *argv)
    assert got == code and fragment in err
    assert files(here) == set()


@pytest.mark.parametrize(("text", "fragment"), [
    ("F a\n# note\nG (b &\n", "f.ltl:3:6: missing right operand"),
    ("F a\r\nG (b\r\n", "f.ltl:2:3: missing closing parenthesis"),
    ("\tF a\n\tG (b c\n", "f.ltl:2:7: missing operator"),
    ("F a\0\n", "f.ltl:1:4: unknown character U+0000"),
    (b"\xff\xfeF\0 \0a\0", "cannot read f.ltl: not UTF-8 text"),
])
def test_bad_formula_files_name_file_line_column(here: Path, capsys, text: str | bytes, fragment: str) -> None:
    (here / "f.ltl").write_bytes(text if isinstance(text, bytes) else text.encode("utf-8"))
    code, out, err = cli(capsys, "translate", "-F", "f.ltl")
    assert (code, out) == (2, "") and fragment in err


def test_formula_file_with_bom_and_crlf_translates(here: Path, capsys) -> None:
    (here / "f.ltl").write_bytes("\ufeffF a\r\nG b\r\n".encode())
    code, out, _ = cli(capsys, "translate", "-F", "f.ltl", "--format", "stats")
    assert code == 0 and [json.loads(line)["formula"] for line in out.splitlines()] == ["Fa", "Gb"]


# -- traces ---------------------------------------------------------------------------------------

def agent_sample(x: float, y: float, mode: str) -> dict:
    return {"x": x, "y": y, "theta": 2.4, "u": 0.0, "r": 0.0, "u_cmd": 0.0, "r_cmd": 0.0, "mode": mode, "F": 6.0, "T": 0.0, "lateral": 0.0}


def write_trace(path: Path) -> list[str]:
    """A short, well-formed trace of the `until` mission (no plans); returns its lines."""
    mission = json.loads(json.dumps(mission_to_json(MISSION)))
    mission["simulation"]["sample_rate"] = 10   # (the header's rate is the mission's)
    header = {"mission": mission, "seed": 1, "dt": 0.01, "sample_rate": 10}
    with TraceWriter(path, header) as w:
        w.event(0.0, "lead", "A", region="U1")
        for i in range(4):
            w.sample({"t": i / 10, "agents": {"A": agent_sample(2.3, 1.3, "lead"),
                                              "B": agent_sample(3.015, 0.645, "follow")},
                      "leader": "A", "L": 0.97, "F": 6.0, "T_f": 0.0, "phi_f": 0.0, "phi_l": 0.0,
                      "F_d": 5.0, "rho_f": 3.0, "rho_tau": 0.2, "c_ml": 0.0, "violations": 0})
        w.close("duration")
    with (gzip.open(path, "rt") if path.suffix == ".gz" else path.open()) as fh:
        return fh.readlines()


def replace_in(n: int, old: str, new: str) -> Callable[[list[str]], list[str]]:
    def edit(lines: list[str]) -> list[str]:
        i = n % len(lines)
        assert old in lines[i]
        return [*lines[:i], lines[i].replace(old, new, 1), *lines[i + 1:]]
    return edit


TRACE_CASES: list[tuple[str, Callable[[list[str]], list[str] | bytes], str]] = [
    ("empty", lambda ls: [], "t.jsonl: empty trace"),
    ("binary", lambda ls: bytes(range(256)), "t.jsonl: not a trace: not UTF-8 text"),
    ("gzip without .gz", lambda ls: gzip.compress("".join(ls).encode()), "it is gzip data: name it .gz"),
    ("cut mid-line", lambda ls: [*ls[:3], ls[3][:30]], "t.jsonl:4: truncated line"),
    ("no end record", lambda ls: ls[:-1], "t.jsonl: truncated trace: no end record"),
    ("future version", replace_in(0, '"version":1', '"version":2'), "t.jsonl:1: unsupported trace version 2"),
    ("not a trace", lambda ls: ['{"a": 1}\n'], "t.jsonl:1: not an ltlcraft trace"),
    ("NaN", replace_in(3, '"L":0.97', '"L":NaN'), "t.jsonl:4: NaN is not a valid trace value"),
    ("Infinity", replace_in(3, '"t":0.1', '"t":Infinity'), "t.jsonl:4: Infinity is not a valid trace value"),
    ("string for a number", replace_in(3, '"x":2.3', '"x":"2.3"'), "t.jsonl:4: sample field has a non-numeric value '2.3'"),
    ("boolean for a number", replace_in(3, '"F":6.0', '"F":true'), "t.jsonl:4: sample field has a non-numeric value True"),
    ("overlong integer", replace_in(3, '"x":2.3', '"x":' + "9" * 5000), "t.jsonl:4: a number has too many digits"),
    ("integer beyond float range", replace_in(3, '"x":2.3', '"x":' + "9" * 400), "t.jsonl:4: sample field has a non-numeric"),
    ("string time", replace_in(3, '"t":0.1', '"t":"0.1"'), "t.jsonl:4: record has no numeric time"),
    ("bad JSON", replace_in(3, "{", "{{"), "t.jsonl:4:2: not valid JSON"),
    ("nested too deeply", replace_in(3, '"L":0.97', '"L":' + "[" * 100000 + "]" * 100000),
     "t.jsonl:4: JSON nested too deeply"),
    ("end without reason", replace_in(-1, '"reason":"duration"', '"reason":5'), "t.jsonl: the end record has no 'reason'"),
    ("header mission broken", replace_in(0, '"name":"until"', '"name":5'), "t.jsonl: header mission.name: expected str"),
    ("event agent a list", replace_in(1, '"agent":"A"', '"agent":["A"]'), "t.jsonl: event 1 (lead at t = 0.0) names agent"),
]


@pytest.mark.parametrize(("edit", "fragment"), [c[1:] for c in TRACE_CASES], ids=[c[0] for c in TRACE_CASES])
def test_bad_traces(here: Path, capsys, edit: Callable[[list[str]], list[str] | bytes], fragment: str) -> None:
    path = here / "t.jsonl"
    data = edit(write_trace(path))
    path.write_bytes(data if isinstance(data, bytes) else "".join(data).encode())
    code, out, err = cli(capsys, "verify", "t.jsonl", "--junit", "j.xml")
    assert (code, out) == (2, "") and fragment in err
    assert files(here) == {"t.jsonl"}


@pytest.mark.parametrize(("suffix", "edit"), [
    (".jsonl", lambda ls: "".join(ls).replace("\n", "\r\n").encode()),
    (".jsonl", lambda ls: ("\n".join(ls) + "\n\n").encode()),  # blank lines between and after records
    (".jsonl.gz", lambda ls: gzip.compress("".join(ls).encode())),
], ids=["CRLF", "blank lines", "gzip"])
def test_harmless_variants_of_a_trace_verify_like_the_original(here: Path, capsys, suffix: str, edit) -> None:
    write_trace(here / "ref.jsonl")
    reference = cli(capsys, "verify", "ref.jsonl", "--json")
    path = here / f"t{suffix}"
    path.write_bytes(edit(write_trace(here / "ref.jsonl")))
    code, out, err = cli(capsys, "verify", path.name, "--json")
    assert err.startswith("ltlcraft verify: warning: no --spec") and err.count("\n") == 1 and code == reference[0]
    assert {**json.loads(out), "trace": ""} == {**json.loads(reference[1]), "trace": ""}


def test_gzip_trace_cut_mid_stream(here: Path, capsys) -> None:
    data = gzip.compress("".join(write_trace(here / "t.jsonl")).encode() * 20)
    (here / "t.jsonl").unlink()
    (here / "t.jsonl.gz").write_bytes(data[: len(data) // 2])
    code, _, err = cli(capsys, "verify", "t.jsonl.gz")
    assert code == 2 and "t.jsonl.gz: truncated trace: the gzip stream ends early" in err


@pytest.mark.parametrize(("argv", "fragment"), [
    (["--junit", "t.jsonl"], "t.jsonl: refusing to overwrite the input file t.jsonl"),
    (["--junit", "folder"], "folder: is a directory"),
    (["--junit", "t.jsonl/j.xml"], "cannot write (t.jsonl is not a directory)"),
    (["--spec", "folder"], "folder: is a directory, not a mission file"),
])
def test_verify_outputs_that_cannot_be_written(here: Path, capsys, argv: list[str], fragment: str) -> None:
    lines = write_trace(here / "t.jsonl")
    (here / "folder").mkdir()
    code, _, err = cli(capsys, "verify", "t.jsonl", *argv)
    assert code == 2 and fragment in err
    assert files(here) == {"t.jsonl", "folder"} and (here / "t.jsonl").read_text() == "".join(lines)


# -- the front end --------------------------------------------------------------------------------

def test_an_unexpected_exception_is_one_line_and_exit_3(here: Path, capsys, monkeypatch) -> None:
    def broken(args: object) -> int:
        raise KeyError("oops")
    monkeypatch.setattr(ltlcraft.commands.schema, "run", broken)
    code, _, err = cli(capsys, "schema")
    assert code == 3 and err.count("\n") == 1 and "internal error (KeyError: 'oops')" in err
    with pytest.raises(KeyError):
        main(["--debug", "schema"])


def test_no_command_prints_help_and_exits_2(capsys) -> None:
    code, _, err = cli(capsys)
    assert code == 2 and "usage: ltlcraft" in err and "Exit codes" in err


@pytest.mark.parametrize("command", ["eval", "translate", "compile", "schema", "verify"])
def test_every_command_help_states_its_exit_codes(capsys, command: str) -> None:
    code, out, _ = cli(capsys, command, "--help")
    assert code == 0 and f"usage: ltlcraft {command}" in out and "Exit codes: 0" in " ".join(out.split())


def test_console_script_end_to_end(tmp_path: Path) -> None:
    exe = Path(sys.executable).with_name("ltlcraft")
    script = [str(exe)] if exe.exists() else [sys.executable, "-m", "ltlcraft"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    bad = subprocess.run([*script, "compile", "absent.yaml"], cwd=tmp_path, capture_output=True, text=True, env=env,
                         check=False)
    assert (bad.returncode, bad.stdout) == (2, "")
    assert bad.stderr.startswith("ltlcraft compile: absent.yaml: no such file (looked up relative to ")
    assert "`ltlcraft example`" in bad.stderr and bad.stderr.count("\n") == 1
    version = subprocess.run([sys.executable, "-m", "ltlcraft", "--version"], capture_output=True, text=True,
                             env=env, check=False)
    assert version.returncode == 0 and version.stdout.startswith("ltlcraft ")
    assert list(tmp_path.iterdir()) == []
