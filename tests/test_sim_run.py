"""`ltlcraft run`: files written, legs printed, exit codes."""
from __future__ import annotations

import json
from pathlib import Path

from ltlcraft.cli import main
from ltlcraft.mission.plan import plans_from_json
from ltlcraft.mission.spec import load_mission
from ltlcraft.sim import leader
from ltlcraft.trace import read_trace

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "specs" / "paper.yaml"


def test_run_writes_trace_and_plans_and_prints_the_legs(tmp_path, capsys):
    assert main(["run", str(PAPER), "--out", str(tmp_path), "--duration", "30", "--seed", "3", "--no-report"]) == 0
    out = capsys.readouterr().out
    plans = plans_from_json(json.loads((tmp_path / "plan.json").read_text()), load_mission(PAPER))
    assert [w.region for w in plans["A"].suffix] == ["P1", "P4", "P5"]
    tr = read_trace(tmp_path / "trace.jsonl")
    assert tr.header.seed == 3 and tr.end.reason == "duration"
    lines = out.splitlines()
    assert lines[0].split()[:4] == ["leg", "leader", "waypoint", "service"]
    first = lines[1].split()
    assert first[:4] == ["1", "A", "P1", "pA1"] and first[-1] == "A"   # A wins the first election
    arrive = next(e for e in tr.events if e.kind == "arrive")
    assert float(first[4]) == round(arrive.t, 2)
    assert lines[-2].startswith("end: duration at t = 30.00 s")
    # verified once, from the trace in memory: the same verdict as `ltlcraft verify` gives
    from ltlcraft.commands.verify import summary
    from ltlcraft.verify import verify_trace

    assert lines[-1] == f"verify: {summary(verify_trace(tmp_path / 'trace.jsonl'), named=True)}"
    assert not list(tmp_path.glob("*.html"))


def test_run_with_lost_contact_exits_1_and_says_why(tmp_path, capsys, monkeypatch):
    # A follower capped at 5 cm/s cannot keep up with a 25 cm/s leader. The leader's force guard
    # would brake in time (compile refuses the missions that would not hold the object), so the
    # guard is set to stop only 9 N below F_d (past the point where the contact opens): the object
    # falls, and the run says so.
    monkeypatch.setattr(leader, "GUARD_STOP", -0.5)
    text = PAPER.read_text().replace("controllers: {}", "controllers: {uf_max: 0.05, f_d: 0.5}")
    spec = tmp_path / "apart.yaml"
    spec.write_text(text)
    assert main(["run", str(spec), "--out", str(tmp_path / "o"), "--duration", "30", "--no-report"]) == 1
    assert "contact lost" in capsys.readouterr().err
    assert read_trace(tmp_path / "o" / "trace.jsonl").end.reason == "contact_lost"


def test_run_rejects_bad_arguments_with_exit_2(tmp_path, capsys):
    assert main(["run", str(tmp_path / "missing.yaml"), "--no-report"]) == 2
    assert "ltlcraft run:" in capsys.readouterr().err
    try:
        main(["run", str(PAPER), "--cycles", "0"])
    except SystemExit as exc:
        assert exc.code == 2
    else:
        raise AssertionError("--cycles 0 accepted")


def test_progress_bar_redraws_one_line():
    import io

    from ltlcraft.commands.run import ProgressBar

    buf = io.StringIO()
    bar = ProgressBar(buf, 100.0, legs=10, width=10)
    bar(20.0, 5)    # half the legs the cycles need: half way, although only 20 % of the horizon
    bar(30.0, 10)   # every leg done: full, long before the horizon
    bar.clear()
    first, second, last = buf.getvalue().split("\r")[1:]
    assert first.startswith("\033[K[#####-----]  50 %  leg 5/10") and "t =   20.0 s (horizon 100 s)" in first
    assert second.startswith("\033[K[##########] 100 %  leg 10/10")
    assert last == "\033[K"  # the bar is erased when the run is over
