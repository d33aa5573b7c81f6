"""The trace's typed model: the fast sample encoder writes exactly what the exact JSON path
writes, and the report, the verifier and sweeps read traces through the one reader."""
from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

from hypothesis import given
from hypothesis import strategies as st

import ltlcraft.trace.read as trace_read
from ltlcraft.mission.spec import load_mission
from ltlcraft.report.build import build_report
from ltlcraft.report.data import load_run
from ltlcraft.sweep.engine import Task, run_task
from ltlcraft.trace import AGENT_LAYOUT, RUN_LAYOUT, SampleEncoder, sample_record
from ltlcraft.verify import verify_trace
from ltlcraft.vocab import Mode

N_FLOATS = 1 + 2 * sum(how == "num" for _, how in AGENT_LAYOUT) + sum(how == "num" for _, how in RUN_LAYOUT)


class _Sink:
    """Stands in for TraceWriter: collects what the encoder writes."""

    keep = columnar = False

    def __init__(self) -> None:
        self.text = ""
        self.count = 0

    def sample_lines(self, text: str, count: int) -> None:
        self.text += text
        self.count += count


numbers = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False),
    st.floats(-1e-3, 1e-3), st.floats(-2e9, 2e9), st.integers(-10**12, 10**12),
    st.sampled_from([0.0, -0.0, 1e-5, -9.9e-5, 0.00015, 123456.0000004, 999999999.9999995, 1e9]),
)
names = st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), min_size=1, max_size=4)


@given(st.lists(st.tuples(*[numbers] * N_FLOATS), min_size=1, max_size=60),
       st.lists(names, min_size=2, max_size=2, unique=True), st.sampled_from(list(Mode)),
       st.sampled_from(list(Mode)), st.integers(0, 1), st.integers(0, 10**6), st.floats(0.0, 100.0))
def test_fast_encoder_equals_the_exact_json_path(rows, agents, m0, m1, leader, violations, f_d) -> None:
    names2 = (agents[0], agents[1])
    sink = _Sink()
    enc = SampleEncoder(sink, names2, f_d)  # type: ignore[arg-type]
    for values in rows:
        enc.sample(tuple(values), leader, m0, m1, violations)
    enc.flush()
    exact = "".join(json.dumps(sample_record(names2, values, (m0, m1), leader, f_d, violations),
                               separators=(",", ":"), allow_nan=False) + "\n" for values in rows)
    assert sink.text == exact and sink.count == len(rows)


def test_report_verify_and_sweep_read_through_the_one_reader(tmp_path: Path, monkeypatch) -> None:
    """Every read of a JSON Lines trace goes through `read_jsonl` (behind `read_trace`: the fast
    reader, or `checked_records` when it falls back); the report and its verification share one
    read, and the sweep reads none: it verifies the `Trace` its run's writer kept (equal to what
    reading the file gives, tests/test_trace_columnar.py)."""
    calls: list[Path] = []
    inner = trace_read.read_jsonl

    def counting(p: Path):
        calls.append(p)
        return inner(p)

    monkeypatch.setattr(trace_read, "read_jsonl", counting)
    mission = load_mission(Path(__file__).parents[1] / "specs" / "paper.yaml")
    trace = tmp_path / "run.jsonl"
    short = replace(mission, simulation=replace(mission.simulation, duration=12.0, cycles=1))
    record = run_task(Task(short, 0, 7, trace=str(trace)))
    assert record.outcome == "timeout" and calls == []               # sweep: the kept trace, no read
    calls.clear()
    result = verify_trace(trace, min_cycles=1)
    assert calls == [trace]                                            # verify: one read
    assert {a.agent: a.verdict for a in result.agents} == record.verdicts   # the kept trace is the file
    calls.clear()
    run = load_run(trace)
    build_report(trace, tmp_path / "report", run=run)
    assert calls == [trace]                                            # report + its verdicts: one read
