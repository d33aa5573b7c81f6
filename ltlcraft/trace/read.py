"""Reading a trace: one function, `read_trace`, gives the typed `Trace` every consumer uses.

The report, the verifier and sweeps all read through `read_trace`: the header as a
`TraceHeader` (mission validated, plans certified afresh), the samples as numpy `Columns`, the
events as typed payloads, and the end record. Every structural problem is a TraceError naming
the file and, where there is one, the line.
"""
from __future__ import annotations

import gzip
import io
import json
import math
import os
import reprlib
import zlib
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from operator import itemgetter
from pathlib import Path
from typing import IO, Any

import numpy as np

from ltlcraft.errors import TraceError
from ltlcraft.trace.columnar import MODES, SUFFIX, Columns, Stored, read_npz
from ltlcraft.trace.model import (
    AGENT_FIELDS,
    FORMAT,
    RUN_FIELDS,
    VERSION,
    Event,
    TraceEnd,
    TraceHeader,
    event_from_json,
)
from ltlcraft.vocab import EndReason, EventKind

_KINDS = frozenset(EventKind)


def open_text(path: Path, mode: str) -> IO[str]:
    """A trace file as text, gzip-compressed when its name ends in `.gz` (with a zero time stamp
    in the gzip header, so the same trace gives the same bytes)."""
    if path.suffix == ".gz":
        return io.TextIOWrapper(gzip.GzipFile(path, mode + "b", compresslevel=6, mtime=0), encoding="utf-8")
    return path.open(mode, encoding="utf-8")


class _BadValue(ValueError):
    """A JSON value the trace format does not allow; the message says which."""


def _no_constant(name: str) -> None:
    """`json.loads` hook: the writer never emits NaN or Infinity (a missing value is null)."""
    msg = f"{name} is not a valid trace value (missing values are written as null)"
    raise _BadValue(msg)


def _finite_float(text: str) -> float:
    """`json.loads` hook: a float literal beyond float range (1e999) would read as infinity,
    which the writer never emits; refused like the Infinity literal."""
    value = float(text)
    if not math.isfinite(value):
        msg = f"{reprlib.repr(text)} is beyond float range (not a valid trace value)"
        raise _BadValue(msg)
    return value


def finite_number(value: Any) -> bool:
    """Is `value` a JSON number (not a boolean) that converts to a finite float?"""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:   # an integer of hundreds of digits
        return False


#: The UTF-8 byte-order mark some editors put first in a text file; JSON allows a reader to skip
#: it (RFC 8259, 8.1), and the exact reader does (the fast one leaves such a file to it).
BOM = "\ufeff"
# One instance: `json.loads(kw=...)` builds one per call.
DECODER = json.JSONDecoder(parse_constant=_no_constant, parse_float=_finite_float)


def iter_records(path: str | os.PathLike[str]) -> Iterator[tuple[int, dict[str, Any]]]:
    """(line number, record) for every line, raising TraceError on a malformed line."""
    p = Path(path)
    try:
        with open_text(p, "r") as fh:
            for lineno, line in enumerate(fh, 1):
                if lineno == 1 and line.startswith(BOM):
                    line = line[len(BOM):]   # (an editor's byte-order mark: no part of the JSON)
                if not line.strip():
                    continue  # a blank line (an editor's trailing newline) holds no record
                if not line.endswith("\n"):
                    msg = f"{p}:{lineno}: truncated line (no newline at end of file)"
                    raise TraceError(msg)
                try:
                    rec = DECODER.decode(line)
                except json.JSONDecodeError as err:
                    msg = f"{p}:{lineno}:{err.colno}: not valid JSON: {err.msg}"
                    raise TraceError(msg) from None
                except RecursionError:
                    msg = f"{p}:{lineno}: JSON nested too deeply to be a trace record"
                    raise TraceError(msg) from None
                except ValueError as err:  # NaN/Infinity, or an integer too long to convert
                    why = err if isinstance(err, _BadValue) else "a number has too many digits"
                    msg = f"{p}:{lineno}: {why}"
                    raise TraceError(msg) from None
                if not isinstance(rec, dict):
                    msg = f"{p}:{lineno}: expected a JSON object"
                    raise TraceError(msg)
                yield lineno, rec
    except FileNotFoundError:
        msg = f"{p}: no such trace file"
        raise TraceError(msg) from None
    except IsADirectoryError:
        msg = f"{p}: is a directory, not a trace file"
        raise TraceError(msg) from None
    except EOFError:
        msg = f"{p}: truncated trace: the gzip stream ends early (the file was cut)"
        raise TraceError(msg) from None
    except (gzip.BadGzipFile, zlib.error) as err:
        msg = f"{p}: corrupt gzip data ({err}); a .gz trace must be one complete gzip stream"
        raise TraceError(msg) from None
    except UnicodeDecodeError:
        gz = " (it is gzip data: name it .gz)" if _is_gzip(p) else ""
        msg = f"{p}: not a trace: not UTF-8 text{gz}"
        raise TraceError(msg) from None
    except OSError as err:
        msg = f"{p}: cannot read trace ({err.strerror or err})"
        raise TraceError(msg) from None


def _is_gzip(p: Path) -> bool:
    with p.open("rb") as fh:
        return fh.read(2) == b"\x1f\x8b"


def checked_records(p: Path) -> Iterator[tuple[int, str, dict[str, Any]]]:
    """(line, kind, record) with kind "header" | "sample" | "event" | "end", in file order, after
    the structural checks (header format and version, events in time order, end record and its
    counts). Sample times are left to the verifier, whose `time.order` check says where they fail."""
    header_seen = False
    end: dict[str, Any] | None = None
    n_samples = n_events = 0
    last_t = float("-inf")
    for lineno, rec in iter_records(p):
        if not header_seen:
            if rec.get("format") != FORMAT:
                msg = f"{p}:{lineno}: not an ltlcraft trace (header 'format' is {rec.get('format')!r})"
                raise TraceError(msg)
            if rec.get("version") != VERSION:
                msg = f"{p}:{lineno}: unsupported trace version {rec.get('version')!r} (this ltlcraft reads {VERSION})"
                raise TraceError(msg)
            header_seen = True
            yield lineno, "header", rec
            continue
        if end is not None:
            msg = f"{p}:{lineno}: data after the end record"
            raise TraceError(msg)
        if rec.get("end") is True:
            end = rec
            continue
        t = rec.get("t")
        if not isinstance(t, (int, float)) or isinstance(t, bool):
            msg = f"{p}:{lineno}: record has no numeric time 't'"
            raise TraceError(msg)
        if not finite_number(t):
            msg = f"{p}:{lineno}: time 't' = {reprlib.repr(t)} is beyond float range"
            raise TraceError(msg)
        if "event" in rec:
            if t < last_t:
                msg = f"{p}:{lineno}: event time goes backwards ({t} after {last_t})"
                raise TraceError(msg)
            last_t = t
            if rec["event"] not in _KINDS:
                msg = f"{p}:{lineno}: unknown event kind {rec['event']!r}"
                raise TraceError(msg)
            n_events += 1
            yield lineno, "event", rec
        elif "agents" in rec:
            n_samples += 1
            yield lineno, "sample", rec
        else:
            msg = f"{p}:{lineno}: record is neither a sample nor an event"
            raise TraceError(msg)
    if not header_seen:
        msg = f"{p}: empty trace"
        raise TraceError(msg)
    if end is None:
        msg = f"{p}: truncated trace: no end record (last line read: {n_samples + n_events + 1})"
        raise TraceError(msg)
    if not isinstance(end.get("reason"), str):
        msg = f"{p}: the end record has no 'reason' string"
        raise TraceError(msg)
    if end.get("samples") != n_samples or end.get("events") != n_events:
        msg = (f"{p}: end record counts {end.get('samples')} samples and {end.get('events')} events, "
               f"file holds {n_samples} and {n_events}")
        raise TraceError(msg)
    yield 0, "end", end


def sample_line(path: str | os.PathLike[str], index: int) -> int | None:
    """The line of sample `index` (from 0) of a JSON Lines trace, for a message about it; None for
    any other file (a columnar trace, a robot log: no lines) or when it does not hold that sample."""
    p = Path(path)
    if not p.name.endswith((".jsonl", ".jsonl.gz")):
        return None
    seen = 0
    try:
        for lineno, kind, _ in checked_records(p):
            if kind == "sample":
                if seen == index:
                    return lineno
                seen += 1
    except TraceError:
        return None
    return None


@dataclass(frozen=True, slots=True, eq=False)
class Trace:
    """A whole trace: where it was read from, its header, samples as columns, events, end record."""

    path: Path
    header: TraceHeader
    columns: Columns
    events: tuple[Event, ...]
    end: TraceEnd

    def events_of(self, *kinds: EventKind) -> list[Event]:
        """The events of the given kinds, in trace order."""
        return [e for e in self.events if e.kind in kinds]


def _tuple_getter(keys: tuple[str, ...]) -> Callable[[Mapping[str, Any]], tuple[Any, ...]]:
    """itemgetter that always returns a tuple, even for one key."""
    if len(keys) == 1:
        return lambda d: (d[keys[0]],)
    return itemgetter(*keys)


def _codes(values: list[Any], names: tuple[str, ...]) -> np.ndarray:
    index = {n: i for i, n in enumerate(names)}
    return np.fromiter((index.get(v, -1) if isinstance(v, str) else -1 for v in values),
                       dtype=np.int64, count=len(values))


def _floats(p: Path, rows: list[tuple[Any, ...]], lines: list[int], per_line: int, width: int) -> np.ndarray:
    """rows -> float array (n, width); null -> NaN; a non-number (a string, a boolean, an integer
    beyond float range) names its line."""
    if {type(v) for row in rows for v in row} <= {int, float}:
        try:
            return np.array(rows, dtype=float).reshape(len(rows), width)
        except OverflowError:
            pass
    out = np.empty((len(rows), width))
    for i, row in enumerate(rows):
        for j, v in enumerate(row):
            if v is None:
                out[i, j] = np.nan
            elif type(v) is float or (type(v) is int and abs(v) < 2.0**1023):
                out[i, j] = v
            else:
                msg = f"{p}:{lines[i // per_line]}: sample field has a non-numeric value {reprlib.repr(v)}"
                raise TraceError(msg)
    return out


def _missing(rec: Mapping[str, Any], agents: tuple[str, ...]) -> str:
    """The dotted name of the first field of the sample layout that `rec` lacks."""
    for name in (*RUN_FIELDS, "leader"):
        if name not in rec:
            return name
    for a in agents:
        if a not in rec["agents"]:
            return f"agents.{a}"
        for name in (*AGENT_FIELDS, "mode"):
            if name not in rec["agents"][a]:
                return f"agents.{a}.{name}"
    return "?"


def read_trace(path: str | os.PathLike[str]) -> Trace:
    """Read and check a whole trace, JSON Lines (`.jsonl`, `.jsonl.gz`) or columnar (`.npz`): its
    structure (header, events in time order, end record and counts), the header's mission and
    plans, every sample's fields (agents: the mission's, in the first sample's order) and every
    event's agent and payload."""
    p = Path(path)
    if p.suffix == SUFFIX:
        return trace_from_stored(p, read_npz(p))
    return read_jsonl(p)


def read_jsonl(p: Path) -> Trace:
    """`read_trace` of a JSON Lines trace: the fast vectorised reader for the writer's own layout
    (`ltlcraft.trace.fastjson`), the exact one (`json` on every line) for anything else."""
    from ltlcraft.trace.fastjson import read_fast

    fast = read_fast(p)
    if fast is not None:
        record, columns, events, end = fast
        header = _header(p, record)
        if set(columns.agents) == {a.name for a in header.mission.agents}:
            return Trace(p, header, columns, events, end)
    return read_exact(p)


def read_exact(p: Path) -> Trace:
    """`read_trace` of a JSON Lines trace through `json` on every line (every check, with line numbers)."""
    header: TraceHeader | None = None
    end: TraceEnd | None = None
    names: set[str] = set()
    events: list[Event] = []
    agents: tuple[str, ...] = ()
    t: list[float] = []
    leaders: list[Any] = []
    modes: list[Any] = []
    run_rows: list[tuple[Any, ...]] = []
    agent_rows: list[tuple[Any, ...]] = []
    lines: list[int] = []
    run_get = _tuple_getter(RUN_FIELDS)
    agent_get = _tuple_getter(AGENT_FIELDS)
    agents_get = _tuple_getter(("",))
    for lineno, kind, rec in checked_records(p):
        if kind == "sample":
            try:
                per_agent = rec["agents"]
                if not agents:
                    agents = tuple(per_agent)
                    if set(agents) != names:
                        msg = f"{p}:{lineno}: samples record agents {sorted(agents)}, the mission has {sorted(names)}"
                        raise TraceError(msg)
                    agents_get = _tuple_getter(agents)
                if len(per_agent) != len(agents):
                    msg = f"{p}:{lineno}: sample has agents {sorted(per_agent)}, the first had {sorted(agents)}"
                    raise TraceError(msg)
                run_rows.append(run_get(rec))
                leaders.append(rec["leader"])
                for a in agents_get(per_agent):
                    agent_rows.append(agent_get(a))
                    modes.append(a["mode"])
            except KeyError:
                msg = f"{p}:{lineno}: sample {len(t) + 1} lacks field {_missing(rec, agents)!r}"
                raise TraceError(msg) from None
            except TypeError:
                msg = f"{p}:{lineno}: sample is not shaped as {{'agents': {{ID: {{...}}}}, ...}}"
                raise TraceError(msg) from None
            t.append(rec["t"])
            lines.append(lineno)
        elif kind == "event":
            where = f"event {len(events) + 1} ({rec['event']} at t = {rec['t']})"
            if not isinstance(rec.get("agent"), str) or rec["agent"] not in names:
                msg = f"{p}: {where} names agent {rec.get('agent')!r}, not one of the mission's {sorted(names)}"
                raise TraceError(msg)
            try:
                events.append(event_from_json(rec))
            except ValueError as err:
                raise TraceError(f"{p}:{lineno}: {where} {err}") from None
        elif kind == "header":
            header = _header(p, rec)
            names = {a.name for a in header.mission.agents}
        else:
            try:
                end = TraceEnd(EndReason(rec["reason"]), rec["samples"], rec["events"])
            except ValueError:
                raise TraceError(f"{p}: the end record's reason {rec['reason']!r} is not one of "
                                 f"{', '.join(EndReason)}") from None
    assert header is not None and end is not None  # checked_records guarantees both
    if not t:
        raise TraceError(f"{p}: the trace holds no samples")
    n, m = len(t), len(agents)
    mode = _codes(modes, MODES).reshape(n, m)
    unknown = np.flatnonzero((mode < 0).any(axis=1))
    if unknown.size:
        i = int(unknown[0])
        a = int(np.flatnonzero(mode[i] < 0)[0])
        msg = (f"{p}:{lines[i]}: sample {i + 1}: agents.{agents[a]}.mode is {reprlib.repr(modes[i * m + a])}, "
               f"not one of {', '.join(MODES)}")
        raise TraceError(msg)
    columns = Columns(
        agents=agents,
        t=np.asarray(t, dtype=float),
        leader=_codes(leaders, agents),
        mode=mode,
        run=_floats(p, run_rows, lines, 1, len(RUN_FIELDS)),
        agent=_floats(p, agent_rows, lines, m, len(AGENT_FIELDS)).reshape(n, m, len(AGENT_FIELDS)),
    )
    return Trace(p, header, columns, tuple(events), end)


def trace_from_stored(p: Path, stored: Stored, header: TraceHeader | None = None) -> Trace:
    """The typed trace of a stored one (a columnar file, or a writer's memory), held to the rules
    the JSON Lines reader applies; `header` skips re-reading a header the caller already has."""
    if header is None:
        if stored.header.get("format", FORMAT) != FORMAT or stored.header.get("version", VERSION) != VERSION:
            raise TraceError(f"{p}: the stored header is not an ltlcraft trace header of version {VERSION}")
        header = _header(p, stored.header)
    names = {a.name for a in header.mission.agents}
    agents = stored.columns.agents
    if not len(stored.columns):
        raise TraceError(f"{p}: the trace holds no samples")
    if set(agents) != names or len(agents) != len(names):
        raise TraceError(f"{p}: samples record agents {sorted(agents)}, the mission has {sorted(names)}")
    _check_codes(p, stored.columns)
    events: list[Event] = []
    last_t = float("-inf")
    for k, line in enumerate(stored.events):
        try:
            rec = DECODER.decode(line)
        except ValueError as err:
            raise TraceError(f"{p}: event {k + 1} is not valid JSON ({err})") from None
        if not isinstance(rec, dict) or rec.get("event") not in _KINDS:
            raise TraceError(f"{p}: event {k + 1} is not an event record of a known kind")
        if not finite_number(rec.get("t")):
            raise TraceError(f"{p}: event {k + 1} has no numeric time 't' of float range")
        t = float(rec["t"])
        if t < last_t:
            raise TraceError(f"{p}: event {k + 1}: event time goes backwards ({t} after {last_t})")
        last_t = t
        if not isinstance(rec.get("agent"), str) or rec["agent"] not in names:
            raise TraceError(f"{p}: {_where(k, rec, t)} names agent {rec.get('agent')!r}, not one of the mission's "
                             f"{sorted(names)}")
        try:
            events.append(event_from_json(rec))
        except ValueError as err:
            raise TraceError(f"{p}: {_where(k, rec, t)} {err}") from None
    end_rec = stored.end
    try:
        end = TraceEnd(EndReason(str(end_rec.get("reason"))), int(end_rec.get("samples", -1)),
                       int(end_rec.get("events", -1)))
    except (TypeError, ValueError):
        raise TraceError(f"{p}: the end record's reason {end_rec.get('reason')!r} is not one of "
                         f"{', '.join(EndReason)}") from None
    n = len(stored.columns)
    if (end.samples, end.events) != (n, len(events)):
        raise TraceError(f"{p}: end record counts {end.samples} samples and {end.events} events, "
                         f"file holds {n} and {len(events)}")
    return Trace(p, header, stored.columns, tuple(events), end)


def _where(k: int, rec: Mapping[str, Any], t: float) -> str:
    """Which stored event a message is about (k from 0)."""
    return f"event {k + 1} ({rec['event']} at t = {t})"


def _check_codes(p: Path, c: Columns) -> None:
    """Stored leader codes must name an agent or none (-1), mode codes a mode: TraceError naming
    the first sample that does not (looked for only when the least or the largest code is out)."""
    for name, codes, top, lowest in (("leader", c.leader, len(c.agents), -1), ("mode", c.mode, len(MODES), 0)):
        if not codes.size or (int(codes.min()) >= lowest and int(codes.max()) < top):
            continue
        bad = np.flatnonzero(((codes < lowest) | (codes >= top)).reshape(len(codes), -1).any(axis=1))
        if bad.size:
            i = int(bad[0])
            raise TraceError(f"{p}: sample {i + 1} (t = {c.t[i]:.6g} s): {name} code "
                             f"{reprlib.repr(codes[i].tolist())} is out of range ({lowest} .. {top - 1})")


def _header(p: Path, rec: Mapping[str, Any]) -> TraceHeader:
    try:
        return TraceHeader.from_json(rec)
    except TraceError as err:
        raise TraceError(f"{p}: {err}") from None
