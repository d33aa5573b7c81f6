"""What a new user meets first: packaged examples, the run's live output and progress, sweep
guards, located errors for empty names and formulas too deep for the translator."""
from __future__ import annotations

import io
import os
import shutil
from pathlib import Path

import pytest

from ltlcraft.cli import main
from ltlcraft.mission.examples import EXAMPLES, examples

ROOT = Path(__file__).resolve().parents[1]
SPECS = ROOT / "specs"
PAPER = SPECS / "paper.yaml"
DEEP = "X " * 10_000 + "a"


def test_the_packaged_examples_are_the_specs_folder_itself() -> None:
    assert EXAMPLES.resolve() == SPECS.resolve()  # one copy: ltlcraft/examples is specs/, shipped as package data
    assert set(examples()) == {p.stem for p in SPECS.glob("*.yaml")} and "paper" in examples()
    data = (ROOT / "pyproject.toml").read_text()
    assert '"examples/*.yaml"' in data


def test_example_lists_and_copies_without_overwriting(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["example"]) == 0
    listed = capsys.readouterr().out
    assert all(name in listed for name in examples())
    assert main(["example", "paper"]) == 0 and (tmp_path / "specs" / "paper.yaml").read_bytes() == PAPER.read_bytes()
    assert main(["example", "paper"]) == 0 and "already there" in capsys.readouterr().out
    (tmp_path / "specs" / "paper.yaml").write_text("# mine\n")
    assert main(["example", "paper"]) == 2 and "differs" in capsys.readouterr().err
    assert (tmp_path / "specs" / "paper.yaml").read_text() == "# mine\n"
    assert main(["example", "all", "--out", "ex"]) == 0 and len(list((tmp_path / "ex").glob("*.yaml"))) == len(examples())
    assert main(["example", "nope"]) == 2 and "the examples are" in capsys.readouterr().err


def test_run_without_a_spec_works_anywhere_and_says_which_it_used(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--duration", "1", "--no-report", "--out", "r"]) == 0
    err = capsys.readouterr().err
    assert "no specs/paper.yaml" in err and "packaged example" in err and (tmp_path / "r" / "trace.jsonl").exists()
    assert main(["compile"]) == 2  # compile checks *your* file: the hint, and how to get the example
    assert "ltlcraft example paper" in capsys.readouterr().err
    for command in (["run", "absent.yaml"], ["sweep", "absent.yaml"], ["compile", "absent.yaml"]):
        assert main(command) == 2
        err = capsys.readouterr().err
        assert f"ltlcraft {command[0]}: absent.yaml: no such file (looked up relative to {tmp_path}" in err
        assert "`ltlcraft example`" in err


def test_legs_are_printed_as_they_happen_and_the_run_ends_with_one_funnel_count(tmp_path: Path) -> None:
    from ltlcraft.commands.run import LiveLegs, leg_line
    from ltlcraft.mission.spec import load_mission
    from ltlcraft.nesting import synthesized
    from ltlcraft.report.data import load_run, violation_count
    from ltlcraft.sim.backend import RunOptions, execute
    from ltlcraft.trace import Lead

    mission = load_mission(PAPER)
    out = io.StringIO()
    live = LiveLegs(mission, out, None)
    seen: list[str] = []

    def hook(event) -> None:  # what was printed by the time each lead event was heard
        live(event)
        if isinstance(event, Lead):
            seen.append(out.getvalue())

    run = execute(mission, synthesized(mission), RunOptions(tmp_path / "t.jsonl", duration=60.0, on_event=hook))
    data = load_run(run.trace)
    agents = sorted(a.name for a in mission.agents)
    assert len(seen) >= 2 and leg_line(data.legs[0], agents) in seen[1]  # leg 1 printed once leg 2 began
    assert leg_line(data.legs[1], agents) not in seen[1]
    live.finish(data, run.outcome)
    lines = out.getvalue().splitlines()
    assert lines[1:1 + len(data.legs)] == [leg_line(leg, agents) for leg in data.legs]  # each once, in order
    assert lines[-1].endswith(f"{violation_count(data)} funnel violations (trace samples; as `ltlcraft verify` "
                              "counts them)")


def test_a_run_stopped_by_the_horizon_long_after_the_last_provide_says_so(tmp_path: Path) -> None:
    from ltlcraft.commands.run import stall_note
    from ltlcraft.mission.spec import load_mission
    from ltlcraft.nesting import synthesized
    from ltlcraft.report.data import load_run
    from ltlcraft.sim.backend import RunOptions, execute
    from ltlcraft.sim.outcome import Outcome
    from ltlcraft.vocab import EndReason

    mission = load_mission(PAPER)
    run = execute(mission, synthesized(mission), RunOptions(tmp_path / "t.jsonl", duration=20.0))
    data = load_run(run.trace)
    assert run.reason is EndReason.DURATION and stall_note(data, run.outcome) is None  # 20 s: not long
    long = Outcome(EndReason.DURATION, 200.0, run.legs, 0)  # the same events, the horizon 180 s later
    note = stall_note(data, long)
    assert note is not None and "no service was provided since t = " in note and "stuck" in note
    assert stall_note(data, Outcome(EndReason.CYCLES_DONE, 200.0, run.legs, 0)) is None


def test_sweep_guards_replay_range_and_output_before_running(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    import ltlcraft.sweep.engine as engine

    ran: list[int] = []
    monkeypatch.setattr(engine, "run_tasks", lambda tasks, **kw: ran.append(len(tasks)) or [])
    assert main(["sweep", str(PAPER), "--runs", "3", "--replay", "3", "--out", str(tmp_path / "s")]) == 2
    assert "--replay 3: this sweep has runs 0-2" in capsys.readouterr().err
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["sweep", str(PAPER), "--runs", "2", "--out", str(blocker / "sub")]) == 2
    assert "cannot write" in capsys.readouterr().err and not ran  # refused before any run
    if os.geteuid() != 0:  # root writes anywhere: a read-only folder stops only other users
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        assert main(["sweep", str(PAPER), "--runs", "2", "--out", str(ro)]) == 2 and not ran


def test_sweep_prints_its_table_even_when_saving_fails(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    import ltlcraft.commands.sweep as sweep
    from ltlcraft.errors import LtlcraftError

    def refuse(path, summary):
        raise LtlcraftError(f"{path}: cannot write (disk full)")

    monkeypatch.setattr(sweep, "write_json", refuse)
    assert main(["sweep", str(PAPER), "--runs", "1", "--workers", "1", "--duration", "5",
                 "--out", str(tmp_path / "s")]) == 2
    captured = capsys.readouterr()
    assert "runs" in captured.out and "1 runs in" in captured.out and "disk full" in captured.err


def test_replay_prints_plain_words_and_its_trace_records_the_seed_used(tmp_path: Path,
                                                                        capsys: pytest.CaptureFixture[str]) -> None:
    from ltlcraft.sweep.params import run_seed
    from ltlcraft.trace import read_trace

    out = tmp_path / "s"
    assert main(["sweep", str(PAPER), "--runs", "2", "--seed", "7", "--replay", "1", "--duration", "20",
                 "--fault", "bias:agent=G", "--out", str(out)]) in (0, 1)
    text = capsys.readouterr().out
    assert "{" not in text and "}" not in text and "provides A " in text, text
    header = read_trace(out / "run-1.jsonl.gz").header
    assert header.seed == run_seed(7, 1) == header.mission.simulation.seed


def test_empty_names_and_goals_are_called_empty(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = PAPER.read_text()
    cases = [(text.replace("name: paper-experiment", 'name: ""'), "name: expected a string, got an empty string"),
             (text.replace('goal: "GF pG2 & GF pG3"', 'goal: ""'), "agents.G.goal: expected an LTL formula (a string), "
                                                                   "got an empty string"),
             (text.replace('goal: "GF pG2 & GF pG3"', 'goal: "  "'), "blank string (only spaces; empty)"),
             (text.replace("P2: [pG2]", 'P2: [""]'), "agents.G.services.P2[0]: expected a service name, got an "
                                                     "empty string")]
    for k, (spec_text, message) in enumerate(cases):
        spec = tmp_path / f"m{k}.yaml"
        spec.write_text(spec_text)
        assert main(["compile", str(spec)]) == 2
        err = capsys.readouterr().err
        assert message in err and f"{spec}:" in err, err
    from dataclasses import replace

    from ltlcraft.mission.spec import load_mission
    from ltlcraft.mission.validate import problems

    m = load_mission(PAPER)
    assert [p.message for p in problems(replace(m, name=""))] == ["expected a name, got an empty one"]


def test_formulas_too_deep_for_the_translator_get_a_located_error_naming_the_limit(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from ltlcraft.nesting import TRANSLATOR_DEPTH, depth
    from ltlcraft.logic.parse import parse

    assert depth(parse(DEEP)) == 10_000 and depth(parse("a")) == 0 and depth(parse("G(a U Xb)")) == 3
    listing = tmp_path / "f.ltl"
    listing.write_text(f"GF a\n{DEEP}\n")
    assert main(["translate", "-F", str(listing), "--format", "stats"]) == 2
    err = capsys.readouterr().err
    assert f"{listing}:2: formula nested 10000 levels deep" in err and f"about {TRANSLATOR_DEPTH} levels" in err
    spec = tmp_path / "deep.yaml"
    spec.write_text(PAPER.read_text().replace('goal: "GF pG2 & GF pG3"', f'goal: "{DEEP.replace(" a", " pG2")} | GF pG2 & GF pG3"'))
    assert main(["compile", str(spec)]) == 2
    err = capsys.readouterr().err
    assert f"{spec}: agents.G.goal: formula nested 10001 levels deep" in err and "Traceback" not in err
    import ltlcraft

    with pytest.raises(ltlcraft.errors.SpecError, match="formula: formula nested 10000 levels deep"):
        ltlcraft.translate(DEEP)


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz is not installed")
def test_dot_output_renders_with_graphviz(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    import subprocess

    assert main(["translate", "--format", "dot", "a U b"]) == 0
    svg = subprocess.run(["dot", "-Tsvg"], input=capsys.readouterr().out, capture_output=True, text=True,
                         check=True, timeout=60).stdout
    assert "<svg" in svg
