"""Converting a trace between its formats, chosen by the file names: `.jsonl`, `.jsonl.gz` (JSON
Lines, the default and interchange format) and `.npz` (columnar, `ltlcraft.trace.columnar`).

The input is read and checked in full first (`read_trace`: a bad trace is refused as it would be by
`ltlcraft verify`), the output written atomically. A trace the simulator wrote converts to `.npz`
and back byte for byte: the columnar file keeps the header and event records as written and the
samples' floats exactly.
"""
from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np

from ltlcraft.errors import LtlcraftError, TraceError
from ltlcraft.fsutil import check_output, write_atomic
from ltlcraft.trace.columnar import MODES, SUFFIX, Stored, read_npz, write_npz
from ltlcraft.trace.model import AGENT_FIELDS, AGENT_LAYOUT, RUN_FIELDS, RUN_LAYOUT
from ltlcraft.trace.read import checked_records, read_trace
from ltlcraft.trace.write import SampleEncoder, TraceWriter, _dumps
from ltlcraft.vocab import EndReason

#: The formats by the suffixes that name them.
FORMATS = {"jsonl": (".jsonl", ".jsonl.gz"), "npz": (SUFFIX,)}


def trace_format(path: str | os.PathLike[str]) -> str:
    """"jsonl" or "npz" from the file name; TraceError for any other name."""
    name = Path(path).name
    for fmt, suffixes in FORMATS.items():
        if name.endswith(suffixes):
            return fmt
    known = ", ".join(s for ss in FORMATS.values() for s in ss)
    raise TraceError(f"{path}: unknown trace format; name the file with one of {known}")


def stored(path: str | os.PathLike[str]) -> Stored:
    """The stored form of a checked trace of either format."""
    p = Path(path)
    fmt = trace_format(p)
    trace = read_trace(p)   # every check, with the reader's messages
    if fmt == "npz":
        return read_npz(p)
    header: dict[str, object] = {}
    events: list[str] = []
    at: list[int] = []
    violations: list[int] = []
    for _, kind, rec in checked_records(p):
        if kind == "header":
            header = {k: v for k, v in rec.items() if k not in ("format", "version")}
        elif kind == "sample":
            v = rec.get("violations")
            violations.append(v if type(v) is int else -1)
        elif kind == "event":
            at.append(len(violations))
            events.append(_dumps(rec))
    return Stored(header, trace.columns, np.array(violations, dtype=np.int64), tuple(events),
                  np.array(at, dtype=np.int64), trace.end.to_json())


def write_stored(path: str | os.PathLike[str], data: Stored) -> None:
    """Write a stored trace in the format its name says, atomically."""
    p = Path(path)
    if trace_format(p) == "npz":
        buf = io.BytesIO()
        write_npz(buf, data)
        write_atomic(p, buf.getvalue())
        return
    c = data.columns
    with TraceWriter(p, data.header) as w:
        f_d = c.value("F_d")
        known = (len(c.agents) == 2 and bool((c.leader >= 0).all() and (c.mode >= 0).all())
                 and bool((data.violations >= 0).all()) and len(f_d) > 0 and bool((f_d == f_d[0]).all()))
        encoder = SampleEncoder(w, (c.agents[0], c.agents[1]), float(f_d[0])) if known else None
        run_cols = [i for i, name in enumerate(RUN_FIELDS) if name != "F_d"]
        nums = np.concatenate([c.t[:, None], c.agent.reshape(len(c), -1), c.run[:, run_cols]], axis=1)
        k = 0
        for i, values in enumerate(nums.tolist()):
            while k < len(data.events) and data.event_at[k] <= i:
                if encoder is not None:
                    encoder.flush()
                w.event_line(data.events[k])
                k += 1
            if encoder is not None:
                m0, m1 = c.mode[i]
                encoder.sample(tuple(values), int(c.leader[i]), MODES[m0], MODES[m1], int(data.violations[i]))
            else:
                w.sample(_record(data, i))
        if encoder is not None:
            encoder.flush()
        for line in data.events[k:]:
            w.event_line(line)
        w.close(EndReason(data.end["reason"]))


def _record(data: Stored, i: int) -> dict[str, object]:
    """Sample i as a record (the exact path: unknown names as null, F_d as stored), keys in the
    field table's order."""
    def num(v: float) -> float | None:
        return None if np.isnan(v) else float(v)

    c = data.columns
    agents: dict[str, object] = {}
    for a, name in enumerate(c.agents):
        code = int(c.mode[i, a])
        agents[name] = {f: (str(MODES[code]) if code >= 0 else None) if f == "mode" else
                        num(c.agent[i, a, AGENT_FIELDS.index(f)]) for f, _ in AGENT_LAYOUT}
    leader = int(c.leader[i])
    rec: dict[str, object] = {"t": float(c.t[i]), "agents": agents,
                              "leader": c.agents[leader] if leader >= 0 else None}
    for f, _ in RUN_LAYOUT:
        if f != "violations":
            rec[f] = num(c.run[i, RUN_FIELDS.index(f)])
        elif data.violations[i] >= 0:
            rec[f] = int(data.violations[i])
    return rec


def convert(src: str | os.PathLike[str], dst: str | os.PathLike[str]) -> Path:
    """Convert the trace `src` to `dst` (formats from their names); returns `dst`."""
    trace_format(dst)
    check_output(dst, [src])
    if Path(dst).exists() and Path(dst).is_dir():
        raise LtlcraftError(f"{dst}: is a directory; give a file name")
    write_stored(dst, stored(src))
    return Path(dst)
