"""The trace format (JSON Lines, gzip when the name ends in `.gz`), written by every backend.

Line 1 is a header `{"format": "ltlcraft-trace", "version": 1, "mission": ..., "plans": ...,
"seed": s, "dt": ..., "sample_rate": ...}`; then samples (`{"t": ..., "agents": {...}, ...}`) and
events (`{"t": ..., "event": KIND, "agent": ID, ...}`) in time order; the last line is
`{"end": true, "reason": ..., "samples": n, "events": m}`. A trace is written to a temporary file
and renamed into place on success, so no partial trace is ever left behind.
"""
from __future__ import annotations

import gzip
import json
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from ltlcraft.errors import TraceError

FORMAT = "ltlcraft-trace"
VERSION = 1
EVENT_KINDS = frozenset({
    "lead", "arrive", "provide", "spin_start", "spin_end", "sync_detected",
    "claim", "yield", "contact_lost",
})


@dataclass(frozen=True, slots=True)
class Trace:
    """A whole trace in memory: header, samples and events in file order, and the end record."""

    header: Mapping[str, Any]
    samples: tuple[Mapping[str, Any], ...]
    events: tuple[Mapping[str, Any], ...]
    end: Mapping[str, Any]


def _open(path: Path, mode: str) -> IO[str]:
    if path.suffix == ".gz":
        return gzip.open(path, mode + "t", encoding="utf-8", compresslevel=6)  # type: ignore[return-value]
    return path.open(mode, encoding="utf-8")


def _dumps(obj: Mapping[str, Any]) -> str:
    return json.dumps(obj, separators=(",", ":"), allow_nan=False)


class TraceWriter:
    """Streams a trace to `path` atomically: use as a context manager; `close(reason)` commits."""

    def __init__(self, path: str | os.PathLike[str], header: Mapping[str, Any]) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        # The temporary keeps the real suffix so gzip is chosen the same way.
        self._tmp = self.path.with_name(f".{self.path.name}.partial{self.path.suffix}")
        self._fh = _open(self._tmp, "w")
        self._fh.write(_dumps({"format": FORMAT, "version": VERSION, **header}) + "\n")
        self.n_samples = 0
        self.n_events = 0
        self._closed = False

    def sample(self, record: Mapping[str, Any]) -> None:
        self._fh.write(_dumps(record) + "\n")
        self.n_samples += 1

    def event(self, t: float, kind: str, agent: str, **data: Any) -> None:
        if kind not in EVENT_KINDS:
            msg = f"unknown trace event kind {kind!r}"
            raise ValueError(msg)
        self._fh.write(_dumps({"t": t, "event": kind, "agent": agent, **data}) + "\n")
        self.n_events += 1

    def close(self, reason: str) -> None:
        """Write the end record and move the file into place."""
        end = {"end": True, "reason": reason, "samples": self.n_samples, "events": self.n_events}
        self._fh.write(_dumps(end) + "\n")
        self._fh.close()
        self._closed = True
        os.replace(self._tmp, self.path)

    def abort(self) -> None:
        """Drop the partial file (on an exception)."""
        if not self._closed:
            self._fh.close()
            self._tmp.unlink(missing_ok=True)
            self._closed = True

    def __enter__(self) -> TraceWriter:
        return self

    def __exit__(self, exc_type: object, *_: object) -> None:
        if exc_type is not None or not self._closed:
            self.abort()


def iter_records(path: str | os.PathLike[str]) -> Iterator[tuple[int, dict[str, Any]]]:
    """(line number, record) for every line, raising TraceError on a malformed line."""
    p = Path(path)
    try:
        with _open(p, "r") as fh:
            for lineno, line in enumerate(fh, 1):
                if not line.endswith("\n"):
                    msg = f"{p}:{lineno}: truncated line (no newline at end of file)"
                    raise TraceError(msg)
                try:
                    rec = json.loads(line)
                except json.JSONDecodeError as err:
                    msg = f"{p}:{lineno}:{err.colno}: not valid JSON: {err.msg}"
                    raise TraceError(msg) from None
                if not isinstance(rec, dict):
                    msg = f"{p}:{lineno}: expected a JSON object"
                    raise TraceError(msg)
                yield lineno, rec
    except FileNotFoundError:
        msg = f"{p}: no such trace file"
        raise TraceError(msg) from None
    except (OSError, EOFError, UnicodeDecodeError) as err:
        msg = f"{p}: cannot read trace: {err}"
        raise TraceError(msg) from None


def read_trace(path: str | os.PathLike[str]) -> Trace:
    """Read and structurally check a whole trace (header, time order, end record and counts)."""
    p = Path(path)
    header: dict[str, Any] | None = None
    samples: list[dict[str, Any]] = []
    events: list[dict[str, Any]] = []
    end: dict[str, Any] | None = None
    last_t = float("-inf")
    for lineno, rec in iter_records(p):
        if header is None:
            if rec.get("format") != FORMAT:
                msg = f"{p}:{lineno}: not an ltlcraft trace (header 'format' is {rec.get('format')!r})"
                raise TraceError(msg)
            if rec.get("version") != VERSION:
                msg = f"{p}:{lineno}: unsupported trace version {rec.get('version')!r} (this ltlcraft reads {VERSION})"
                raise TraceError(msg)
            header = rec
            continue
        if end is not None:
            msg = f"{p}:{lineno}: data after the end record"
            raise TraceError(msg)
        if rec.get("end") is True:
            end = rec
            continue
        t = rec.get("t")
        if not isinstance(t, (int, float)):
            msg = f"{p}:{lineno}: record has no numeric time 't'"
            raise TraceError(msg)
        if t < last_t:
            msg = f"{p}:{lineno}: time goes backwards ({t} after {last_t})"
            raise TraceError(msg)
        last_t = t
        if "event" in rec:
            if rec["event"] not in EVENT_KINDS:
                msg = f"{p}:{lineno}: unknown event kind {rec['event']!r}"
                raise TraceError(msg)
            events.append(rec)
        elif "agents" in rec:
            samples.append(rec)
        else:
            msg = f"{p}:{lineno}: record is neither a sample nor an event"
            raise TraceError(msg)
    if header is None:
        msg = f"{p}: empty trace"
        raise TraceError(msg)
    if end is None:
        msg = f"{p}: truncated trace: no end record (last line read: {len(samples) + len(events) + 1})"
        raise TraceError(msg)
    if end.get("samples") != len(samples) or end.get("events") != len(events):
        msg = (f"{p}: end record counts {end.get('samples')} samples and {end.get('events')} events, "
               f"file holds {len(samples)} and {len(events)}")
        raise TraceError(msg)
    return Trace(header, tuple(samples), tuple(events), end)
