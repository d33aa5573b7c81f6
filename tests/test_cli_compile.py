"""`ltlcraft compile` and `ltlcraft schema` through `main([...])`: output, files, exit codes."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from ltlcraft.cli import main
from ltlcraft.mission.plan import plan_from_json
from ltlcraft.mission.product import synthesize
from ltlcraft.mission.spec import _TOP_KEYS, load_mission

ROOT = Path(__file__).parents[1]
PAPER = ROOT / "specs" / "paper.yaml"


def test_text_output_one_line_per_agent(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["compile", str(PAPER)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 2
    assert out[0].startswith("A  prefix ε   suffix (P1:pA1 → P4:pA4 → P5:pA5)^ω   cost ")
    assert out[1].startswith("G  prefix ε   suffix (P2:pG2 → P3:pG3)^ω   cost ")
    assert all(line.endswith("  certified") for line in out)


def test_json_and_out_file_agree(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "plans.json"
    assert main(["compile", str(PAPER), "--json", "--out", str(target)]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert json.loads(target.read_text()) == printed
    assert printed["spec"] == "paper-experiment"
    mission = load_mission(PAPER)
    expected = synthesize(mission)
    for name, entry in printed["agents"].items():
        assert plan_from_json(entry, name, mission=mission) == expected[name]
        assert entry["certified"] is True
        assert entry["automaton"]["states"] >= 1 and entry["automaton"]["edges"] >= 1
        assert set(entry["cost"]) == {"prefix", "suffix", "total"}
    assert [p.name for p in tmp_path.iterdir()] == ["plans.json"]  # no temporary file left behind


def test_default_spec_is_relative_to_the_current_directory(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["compile"]) == 2
    err = capsys.readouterr().err
    assert "specs/paper.yaml: no such file" in err and str(tmp_path) in err
    (tmp_path / "specs").mkdir()
    shutil.copy(PAPER, tmp_path / "specs" / "paper.yaml")
    assert main(["compile"]) == 0
    assert capsys.readouterr().out.startswith("A  prefix")


def test_bad_spec_exits_2_with_location_and_writes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = tmp_path / "bad.yaml"
    spec.write_text(PAPER.read_text().replace("radius: 0.15}\n  P2", "radious: 0.15}\n  P2"))
    out = tmp_path / "plans.json"
    assert main(["compile", str(spec), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"ltlcraft compile: {spec}:6:")
    assert "did you mean 'radius'?" in err and "Traceback" not in err
    assert not out.exists()


def test_unsatisfiable_goal_exits_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = tmp_path / "unsat.yaml"
    spec.write_text(PAPER.read_text().replace('"GF pG2 & GF pG3"', '"F pG2 & G !pG2"'))
    assert main(["compile", str(spec)]) == 1
    assert "agent G: no plan satisfies the goal" in capsys.readouterr().err


def test_overlap_warning_goes_to_stderr(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = tmp_path / "overlap.yaml"
    spec.write_text(PAPER.read_text().replace("[3.48, 1.78]", "[2.40, 2.60]"))
    assert main(["compile", str(spec)]) == 0
    captured = capsys.readouterr()
    assert "warning:" in captured.err and "overlap" in captured.err
    assert "overlap" not in captured.out


def test_schema_lists_exactly_the_keys_the_loader_accepts(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert set(schema["properties"]) == set(_TOP_KEYS)
    assert schema["required"] == ["regions", "agents"]
    sim = schema["properties"]["simulation"]["properties"]
    assert sim["seed"]["type"] == "integer" and sim["dt"]["exclusiveMinimum"] == 0
    assert sim["noise"]["properties"]["force"]["minimum"] == 0
