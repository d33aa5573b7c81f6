"""`ltlcraft monitor`: verdict changes as JSON lines, the exit code, and located bad input."""
from __future__ import annotations

import io
import itertools
import json
import subprocess
import sys
from pathlib import Path

import pytest
from oracles import bad_prefix

from ltlcraft.cli import main
from ltlcraft.logic.translate import translate
from ltlcraft.mission.spec import load_mission

ROOT = Path(__file__).parents[1]
SPEC = str(ROOT / "specs" / "until.yaml")
MISSION = load_mission(SPEC)


def _events(*items: tuple[float, str, str]) -> str:
    return "".join(json.dumps({"t": t, "agent": a, "service": s}) + "\n" for t, a, s in items)


def _monitor(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
             text: str) -> tuple[int, list[dict], str]:
    monkeypatch.setattr(sys, "stdin", io.StringIO(text))
    code = main(["monitor", SPEC])
    out, err = capsys.readouterr()
    return code, [json.loads(line) for line in out.splitlines()], err


def _oracle(agent: str, word: list[str]) -> int | None:
    a = next(x for x in MISSION.agents if x.name == agent)
    goal = a.goal
    return bad_prefix(translate(goal, exclusive=True, atoms=sorted(a.service_names | goal.atoms())), word)


def test_a_bad_prefix_is_reported_where_the_oracle_finds_it_and_exits_1(monkeypatch, capsys) -> None:
    word_a = ["charge", "deliver", "fetch"]
    text = _events((1.0, "A", word_a[0]), (2.0, "B", "unlock"), (3.0, "A", word_a[1]), (4.0, "B", "open"),
                   (5.0, "A", word_a[2]))
    code, lines, _ = _monitor(monkeypatch, capsys, text)
    k = _oracle("A", word_a)
    assert k is not None and code == 1
    first_violated = next(x for x in lines if x["agent"] == "A" and x["verdict"] == "violated")
    assert first_violated["step"] == first_violated["bad_prefix"] == k
    assert first_violated["t"] == [1.0, 3.0, 5.0][k - 1]
    assert [x["verdict"] for x in lines if x["agent"] == "B"][-1] == "inconclusive"


def test_one_line_per_change_starting_with_each_agents_initial_verdict(monkeypatch, capsys) -> None:
    word = ["fetch", "deliver", "charge"] * 4
    code, lines, _ = _monitor(monkeypatch, capsys, _events(*((float(i), "A", s) for i, s in enumerate(word))))
    assert code == 0 and _oracle("A", word) is None
    assert [(x["agent"], x["step"], x["t"]) for x in lines[:2]] == [("A", 0, None), ("B", 0, None)]
    a = [x for x in lines if x["agent"] == "A"]
    assert all((x["verdict"], x["progress"]) != (y["verdict"], y["progress"]) for x, y in itertools.pairwise(a))
    assert any(x["lap"] for x in a) and len(a) <= len(word) + 1


def test_events_other_than_provide_are_skipped(monkeypatch, capsys) -> None:
    text = (json.dumps({"t": 0.5, "event": "lead", "agent": "A"}) + "\n\n"
            + json.dumps({"t": 1.0, "event": "provide", "agent": "A", "region": "U2", "service": "deliver"}) + "\n")
    code, lines, _ = _monitor(monkeypatch, capsys, text)
    assert code == 1 and lines[-1]["step"] == 1 and lines[-1]["verdict"] == "violated"


@pytest.mark.parametrize(("text", "fragment"), [
    ('{"t": 1, "agent": "A", "service": "fetch"}\n{"t": 1, "agent"\n', "<stdin>:2:"),
    ('[1, 2]\n', "<stdin>:1: expected a JSON object"),
    ('{"t": 1, "agent": "Z", "service": "fetch"}\n', "<stdin>:1: 'agent' is \"Z\""),
    ('{"t": true, "agent": "A", "service": "fetch"}\n', "<stdin>:1: expected a finite number 't'"),
    ('{"t": 1, "agent": "A"}\n', "<stdin>:1: expected a string 'service'"),
    ('{"t": 2, "agent": "A", "service": "fetch"}\n{"t": 1, "agent": "B", "service": "unlock"}\n',
     "<stdin>:2: time goes backwards"),
])
def test_bad_input_names_the_line_and_exits_2(monkeypatch, capsys, text: str, fragment: str) -> None:
    code, _, err = _monitor(monkeypatch, capsys, text)
    assert code == 2 and fragment in err and "Traceback" not in err


def test_works_at_the_end_of_a_pipe() -> None:
    proc = subprocess.run([sys.executable, "-m", "ltlcraft", "monitor", SPEC], cwd=ROOT, capture_output=True,
                          text=True, check=False, input=_events((1.0, "B", "open")), timeout=60)
    assert proc.returncode == 1
    assert json.loads(proc.stdout.splitlines()[-1])["verdict"] == "violated"
