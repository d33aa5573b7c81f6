"""The trace format: atomic writing, structural checks on reading, and the columnar view."""
from __future__ import annotations

import gzip
import json
import math
from pathlib import Path

import numpy as np
import pytest

from ltlcraft.errors import TraceError
from ltlcraft.mission.spec import load_mission
from ltlcraft.trace import AGENT_FIELDS, MODES, RUN_FIELDS, TraceHeader, TraceWriter, read_trace

MISSION = load_mission(Path(__file__).parents[1] / "specs" / "paper.yaml")
HEADER = TraceHeader(MISSION, {}, 3, 0.001, 10.0, "test")


def sample(t: float, leader: str = "A", **run: float | None) -> dict:
    """A sample whose values encode (t, field, agent) so the columns can be checked exactly."""
    agents = {}
    for a, name in enumerate(("A", "G")):
        agents[name] = {f: t + 0.01 * j + 0.1 * a for j, f in enumerate(AGENT_FIELDS)}
        agents[name]["mode"] = "lead" if name == leader else "follow"
    return {"t": t, "agents": agents, "leader": leader,
            **{f: t + 100 + j for j, f in enumerate(RUN_FIELDS)}, **run}


def write(path: Path, n: int = 4) -> Path:
    with TraceWriter(path, HEADER) as w:
        for k in range(n):
            w.sample(sample(0.1 * k))
            w.event(0.1 * k, "provide", "A", region="P1", service="pA1")
        w.close("cycles_done")
    return path


def lines(path: Path) -> list[str]:
    return path.read_text().splitlines(keepends=True)


def test_round_trip_keeps_header_records_and_end(tmp_path: Path) -> None:
    path = write(tmp_path / "t.jsonl")
    first = json.loads(lines(path)[0])
    assert first["format"] == "ltlcraft-trace" and first["version"] == 1 and first["seed"] == 3
    tr = read_trace(path)
    assert tr.header == HEADER
    assert list(tr.columns.t) == pytest.approx([0.0, 0.1, 0.2, 0.3])
    assert [e.service for e in tr.events] == ["pA1"] * 4
    assert (tr.end.reason, tr.end.samples, tr.end.events) == ("cycles_done", 4, 4)


def test_gzip_round_trip(tmp_path: Path) -> None:
    path = write(tmp_path / "t.jsonl.gz")
    with gzip.open(path, "rt") as fh:
        assert json.loads(fh.readline())["format"] == "ltlcraft-trace"
    assert len(read_trace(path).columns) == 4


def test_writer_leaves_no_file_until_closed_and_none_on_error(tmp_path: Path) -> None:
    path = tmp_path / "t.jsonl"
    with pytest.raises(RuntimeError), TraceWriter(path, HEADER) as w:
        w.sample(sample(0.0))
        assert not path.exists()
        raise RuntimeError
    assert list(tmp_path.iterdir()) == []


def test_writer_rejects_unknown_event_kind(tmp_path: Path) -> None:
    with TraceWriter(tmp_path / "t.jsonl", HEADER) as w, pytest.raises(ValueError, match="teleport"):
        w.event(0.0, "teleport", "A")


@pytest.mark.parametrize(("edit", "fragment"), [
    (lambda ls: ls[:-1] + [ls[-1][:-1]], "t.jsonl:10: truncated line"),
    (lambda ls: ls[:5] + [ls[5][:20]], "t.jsonl:6: truncated line"),
    (lambda ls: ls[:5] + [ls[5][:20] + "\n"], "t.jsonl:6:"),
    (lambda ls: ls[:-1], "truncated trace: no end record"),
    (lambda ls: ls[:3] + ls[4:], "end record counts 4 samples and 4 events, file holds 3 and 4"),
    (lambda ls: [ls[0].replace('"version":1', '"version":2')] + ls[1:], "unsupported trace version 2"),
    (lambda ls: [ls[0].replace("ltlcraft-trace", "other")] + ls[1:], "not an ltlcraft trace"),
    (lambda ls: ls[:2] + [ls[4], ls[3], ls[2]] + ls[5:], "t.jsonl:5: event time goes backwards (0.0 after 0.1)"),
    (lambda ls: ls + [ls[1]], "t.jsonl:11: data after the end record"),
    (lambda ls: ls[:2] + [ls[2].replace("provide", "teleport")] + ls[3:], "t.jsonl:3: unknown event kind 'teleport'"),
    (lambda ls: ls[:1] + ['{"t": 0.0}\n'] + ls[1:], "t.jsonl:2: record is neither a sample nor an event"),
    (lambda ls: ls[:1] + ['[1, 2]\n'] + ls[1:], "t.jsonl:2: expected a JSON object"),
    (lambda ls: [], "empty trace"),
])
def test_structural_errors_name_the_line(tmp_path: Path, edit, fragment: str) -> None:
    path = write(tmp_path / "t.jsonl")
    path.write_text("".join(edit(lines(path))))
    with pytest.raises(TraceError) as err:
        read_trace(path)
    assert fragment in str(err.value)


def test_missing_file_is_a_trace_error(tmp_path: Path) -> None:
    with pytest.raises(TraceError, match="no such trace file"):
        read_trace(tmp_path / "absent.jsonl")


def test_columns_hold_every_field_of_every_sample(tmp_path: Path) -> None:
    tr = read_trace(write(tmp_path / "t.jsonl"))
    c = tr.columns
    assert c.agents == ("A", "G") and len(c) == 4
    t = np.array([0.0, 0.1, 0.2, 0.3])
    np.testing.assert_allclose(c.t, t)
    for j, f in enumerate(RUN_FIELDS):
        np.testing.assert_allclose(c.value(f), t + 100 + j)
    for j, f in enumerate(AGENT_FIELDS):
        np.testing.assert_allclose(c.per_agent(f), np.stack([t + 0.01 * j, t + 0.01 * j + 0.1], axis=1))
    assert (c.leader == 0).all()
    assert (c.mode == [[MODES.index("lead"), MODES.index("follow")]] * 4).all()
    assert len(tr.events) == 4 and tr.end.samples == 4


def test_columns_read_null_as_nan_and_unknown_names_as_minus_one(tmp_path: Path) -> None:
    path = tmp_path / "t.jsonl"
    with TraceWriter(path, HEADER) as w:
        w.sample(sample(0.0, rho_f=None))
        w.sample(sample(0.1, leader="Z"))
        w.close("duration")
    c = read_trace(path).columns
    assert math.isnan(c.value("rho_f")[0]) and c.value("rho_f")[1] == pytest.approx(106.1)
    assert list(c.leader) == [0, -1]


@pytest.mark.parametrize(("change", "fragment"), [
    (lambda s: s.pop("rho_tau"), "t.jsonl:3: sample 2 lacks field 'rho_tau'"),
    (lambda s: s["agents"]["G"].pop("lateral"), "t.jsonl:3: sample 2 lacks field 'agents.G.lateral'"),
    (lambda s: s["agents"].pop("G"), "t.jsonl:3: sample has agents ['A'], the first had ['A', 'G']"),
    (lambda s: s.update(F="strong"), "t.jsonl:3: sample field has a non-numeric value 'strong'"),
    (lambda s: s["agents"].update(G=[1, 2]), "t.jsonl:3: sample is not shaped as"),
])
def test_columns_reject_malformed_samples_naming_the_line(tmp_path: Path, change, fragment: str) -> None:
    path = tmp_path / "t.jsonl"
    bad = sample(0.1)
    change(bad)
    with TraceWriter(path, HEADER) as w:
        w.sample(sample(0.0))
        w.sample(bad)
        w.close("duration")
    with pytest.raises(TraceError) as err:
        read_trace(path)
    assert fragment in str(err.value)
