"""The trace format (JSON Lines, gzip when the name ends in `.gz`), written by every backend.

Line 1 is a header `{"format": "ltlcraft-trace", "version": 1, "mission": ..., "plans": ...,
"seed": s, "dt": ..., "sample_rate": ...}`; then samples (`{"t": ..., "agents": {...}, ...}`) and
events (`{"t": ..., "event": KIND, "agent": ID, ...}`) in time order; the last line is
`{"end": true, "reason": ..., "samples": n, "events": m}`. A trace is written to a temporary file
and renamed into place on success, so no partial trace is ever left behind. `read_trace` gives the
records; `read_columnar` (same checks) gives the samples as numpy columns for vectorised checks.
"""
from __future__ import annotations

import gzip
import json
import os
import reprlib
import zlib
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from operator import itemgetter
from pathlib import Path
from typing import IO, Any

import numpy as np

from ltlcraft.errors import LtlcraftError, TraceError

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
        # The temporary keeps the real suffix so gzip is chosen the same way.
        self._tmp = self.path.with_name(f".{self.path.name}.partial{self.path.suffix}")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._fh = _open(self._tmp, "w")
        except OSError as err:
            raise LtlcraftError(f"{self.path}: cannot write the trace ({err.strerror or err})") from None
        self._fh.write(_dumps({"format": FORMAT, "version": VERSION, **header}) + "\n")
        self.n_samples = 0
        self.n_events = 0
        self._closed = False

    def sample(self, record: Mapping[str, Any]) -> None:
        """Append one sample record (compact JSON, one line)."""
        self._fh.write(_dumps(record) + "\n")
        self.n_samples += 1

    def sample_lines(self, text: str, count: int) -> None:
        """Write `count` samples the caller already serialised: one compact JSON object without NaN
        or Infinity per line, each ending in a newline (what `sample` writes): the simulator's fast path."""
        self._fh.write(text)
        self.n_samples += count

    def event(self, t: float, kind: str, agent: str, **data: Any) -> None:
        """Append one event at time `t`; `kind` must be one of EVENT_KINDS, so a typo fails at once."""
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
        try:
            os.replace(self._tmp, self.path)
        except OSError as err:
            self._tmp.unlink(missing_ok=True)
            raise LtlcraftError(f"{self.path}: cannot write the trace ({err.strerror or err})") from None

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


class _BadValue(ValueError):
    """A JSON value the trace format does not allow; the message says which."""


def _no_constant(name: str) -> None:
    """`json.loads` hook: the writer never emits NaN or Infinity (a missing value is null)."""
    msg = f"{name} is not a valid trace value (missing values are written as null)"
    raise _BadValue(msg)


_DECODER = json.JSONDecoder(parse_constant=_no_constant)  # one instance: `json.loads(kw=...)` builds one per call


def iter_records(path: str | os.PathLike[str]) -> Iterator[tuple[int, dict[str, Any]]]:
    """(line number, record) for every line, raising TraceError on a malformed line."""
    p = Path(path)
    try:
        with _open(p, "r") as fh:
            for lineno, line in enumerate(fh, 1):
                if not line.strip():
                    continue  # a blank line (an editor's trailing newline) holds no record
                if not line.endswith("\n"):
                    msg = f"{p}:{lineno}: truncated line (no newline at end of file)"
                    raise TraceError(msg)
                try:
                    rec = _DECODER.decode(line)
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


def _checked_records(p: Path) -> Iterator[tuple[int, str, dict[str, Any]]]:
    """(line, kind, record) with kind "header" | "sample" | "event", in file order, after the
    structural checks of `read_trace`; the end record is checked (counts included), not yielded."""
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
        if t < last_t:
            msg = f"{p}:{lineno}: time goes backwards ({t} after {last_t})"
            raise TraceError(msg)
        last_t = t
        if "event" in rec:
            if rec["event"] not in EVENT_KINDS:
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


def read_trace(path: str | os.PathLike[str]) -> Trace:
    """Read and structurally check a whole trace (header, time order, end record and counts)."""
    parts: dict[str, list[dict[str, Any]]] = {"header": [], "sample": [], "event": [], "end": []}
    for _, kind, rec in _checked_records(Path(path)):
        parts[kind].append(rec)
    return Trace(parts["header"][0], tuple(parts["sample"]), tuple(parts["event"]), parts["end"][0])


# Sample fields: run-level true values, and each agent's own pose, command, mode and sensed values.
RUN_FIELDS = ("L", "F", "T_f", "phi_f", "phi_l", "F_d", "rho_f", "rho_tau", "c_ml")
AGENT_FIELDS = ("x", "y", "theta", "u", "r", "F", "T", "lateral")
MODES = ("lead", "align", "spin", "wait", "follow")


@dataclass(frozen=True, slots=True)
class Columns:
    """All samples as numpy arrays (row i = sample i), for vectorised checks.

    `leader[i]` and `mode[i, a]` are indices into `agents` and `MODES` (-1: absent or unknown);
    a JSON null in a numeric field reads as NaN.
    """

    agents: tuple[str, ...]
    t: np.ndarray
    leader: np.ndarray
    mode: np.ndarray
    run: np.ndarray
    agent: np.ndarray

    def __len__(self) -> int:
        return len(self.t)

    def value(self, name: str) -> np.ndarray:
        """A run-level column (one of RUN_FIELDS), shape (n,)."""
        return self.run[:, RUN_FIELDS.index(name)]

    def per_agent(self, name: str) -> np.ndarray:
        """A per-agent column (one of AGENT_FIELDS), shape (n, len(agents))."""
        return self.agent[:, :, AGENT_FIELDS.index(name)]


@dataclass(frozen=True, slots=True)
class ColumnarTrace:
    """A trace with its samples as `Columns` instead of records (a fraction of the memory)."""

    header: Mapping[str, Any]
    columns: Columns
    events: tuple[Mapping[str, Any], ...]
    end: Mapping[str, Any]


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


def read_columnar(path: str | os.PathLike[str]) -> ColumnarTrace:
    """Read a trace as `read_trace` does (same checks), keeping the samples as `Columns`.

    The agents are those of the first sample, in its order; every sample must have the same ones
    and every field of RUN_FIELDS, AGENT_FIELDS, `leader` and `mode`.
    """
    p = Path(path)
    header: Mapping[str, Any] = {}
    end: Mapping[str, Any] = {}
    events: list[dict[str, Any]] = []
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
    for lineno, kind, rec in _checked_records(p):
        if kind == "sample":
            try:
                per_agent = rec["agents"]
                if not agents:
                    agents = tuple(per_agent)
                    if not agents:
                        msg = f"{p}:{lineno}: sample has no agents"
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
            except KeyError as err:
                msg = f"{p}:{lineno}: sample lacks field {err.args[0]!r}"
                raise TraceError(msg) from None
            except TypeError:
                msg = f"{p}:{lineno}: sample is not shaped as {{'agents': {{ID: {{...}}}}, ...}}"
                raise TraceError(msg) from None
            t.append(rec["t"])
            lines.append(lineno)
        elif kind == "event":
            events.append(rec)
        elif kind == "header":
            header = rec
        else:
            end = rec
    n, m = len(t), max(len(agents), 1)
    columns = Columns(
        agents=agents,
        t=np.asarray(t, dtype=float),
        leader=_codes(leaders, agents),
        mode=_codes(modes, MODES).reshape(n, len(agents)),
        run=_floats(p, run_rows, lines, 1, len(RUN_FIELDS)),
        agent=_floats(p, agent_rows, lines, m, len(AGENT_FIELDS)).reshape(n, len(agents), len(AGENT_FIELDS)),
    )
    return ColumnarTrace(header, columns, tuple(events), end)
