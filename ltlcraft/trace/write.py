"""Writing a trace: `TraceWriter` (atomic, streaming) and `SampleEncoder`, the fast encoder of
samples, both built from the field table of `ltlcraft.trace.model`.

A trace is written to a temporary file and renamed into place on success, so no partial trace
is ever left behind. `sample_record` is the exact form of a sample (a dict through `json.dumps`);
`SampleEncoder` writes the same bytes at about a fifth of the cost (a Hypothesis test holds them
equal), and keeps the samples in memory, when asked, as whole blocks of arrays.
"""
from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np

from ltlcraft.errors import LtlcraftError
from ltlcraft.trace.columnar import MODES, SUFFIX, ColumnBuffer, Stored, codes, write_npz
from ltlcraft.trace.model import (
    AGENT_FIELDS,
    AGENT_LAYOUT,
    FORMAT,
    RUN_FIELDS,
    RUN_LAYOUT,
    VERSION,
    TraceEnd,
    TraceHeader,
)
from ltlcraft.trace.read import Trace, open_text, trace_from_stored
from ltlcraft.vocab import EndReason, EventKind

_KINDS = frozenset(EventKind)
#: The path of a trace kept in memory only (`TraceWriter(None, ...)`): its messages name it so.
MEMORY = Path("<memory>")


def _dumps(obj: Mapping[str, Any]) -> str:
    return json.dumps(obj, separators=(",", ":"), allow_nan=False)


class TraceWriter:
    """Writes a trace to `path` atomically: use as a context manager; `close(reason)` commits.

    The format follows the name: `.npz` is the columnar trace (`ltlcraft.trace.columnar`, kept in
    memory and written at `close`), anything else JSON Lines (gzip when it ends in `.gz`),
    streamed. With `keep` (always for `.npz`) the samples and events are also kept in memory as
    columns, so `trace()` gives the written trace without reading the file back. With no `path`
    the trace is only kept (as for `.npz`) and no file is written: a sweep's unkept runs, which
    are verified from memory, so writing one would be work nobody reads (`trace().path` is
    `MEMORY`).
    """

    def __init__(self, path: str | os.PathLike[str] | None, header: TraceHeader | Mapping[str, Any], *,
                 keep: bool = False) -> None:
        self.path = MEMORY if path is None else Path(path)
        self.columnar = path is None or self.path.suffix == SUFFIX
        # The temporary keeps the real suffix so gzip is chosen the same way.
        self._tmp = self.path.with_name(f".{self.path.name}.partial{self.path.suffix}")
        self._header = header if isinstance(header, TraceHeader) else None
        self._record = dict(header.to_json() if isinstance(header, TraceHeader) else header)
        self._fh: IO[str] | IO[bytes] | None = None
        if path is not None:
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                self._fh = self._tmp.open("wb") if self.columnar else open_text(self._tmp, "w")
            except OSError as err:
                raise LtlcraftError(f"{self.path}: cannot write the trace ({err.strerror or err})") from None
        if not self.columnar:
            self._text().write(_dumps({"format": FORMAT, "version": VERSION, **self._record}) + "\n")
        self.keep = keep or self.columnar
        self.buffer: ColumnBuffer | None = None
        self._events: list[tuple[int, str]] = []
        self._end: TraceEnd | None = None
        self._stored: Stored | None = None
        self.n_samples = 0
        self.n_events = 0
        self._closed = False

    def _text(self) -> IO[str]:
        return self._fh  # type: ignore[return-value]

    def _buffer(self, agents: tuple[str, ...]) -> ColumnBuffer:
        if self.buffer is None:
            self.buffer = ColumnBuffer(agents)
        return self.buffer

    def sample(self, record: Mapping[str, Any]) -> None:
        """Append one sample record (compact JSON, one line)."""
        if not self.columnar:
            self._text().write(_dumps(record) + "\n")
        if self.keep:
            agents = tuple(record["agents"])
            buf = self._buffer(agents)
            per = [record["agents"][a] for a in buf.agents]
            nums = [record["t"], *(a.get(f) for a in per for f in AGENT_FIELDS), *(record.get(f) for f in RUN_FIELDS)]
            violations = record.get("violations")
            buf.add((*(math.nan if v is None else float(v) for v in nums), *codes([record.get("leader")], buf.agents),
                     *codes([a.get("mode") for a in per], MODES), violations if type(violations) is int else -1))
        self.n_samples += 1

    def sample_lines(self, text: str, count: int) -> None:
        """Write `count` samples the caller already serialised: one compact JSON object without NaN
        or Infinity per line, each ending in a newline (what `sample` writes): the simulator's fast path."""
        self._text().write(text)
        self.n_samples += count

    def keep_block(self, agents: tuple[str, ...], floats: np.ndarray, f_d: float, codes: np.ndarray) -> None:
        """Keep samples the caller writes itself (`SampleEncoder`; `ColumnBuffer.add_block`); in the
        columnar format nothing else records them, so they are counted here."""
        self._buffer(agents).add_block(floats, f_d, codes)
        if self.columnar:
            self.n_samples += len(floats)

    def event(self, t: float, kind: str, agent: str, **data: Any) -> None:
        """Append one event at time `t`; `kind` must be an EventKind, so a typo fails at once."""
        if kind not in _KINDS:
            msg = f"unknown trace event kind {kind!r}"
            raise ValueError(msg)
        self.event_line(_dumps({"t": t, "event": kind, "agent": agent, **data}))

    def event_line(self, line: str) -> None:
        """Append one event record already serialised as compact JSON (no newline): conversion."""
        if not self.columnar:
            self._text().write(line + "\n")
        if self.keep:
            self._events.append((self.n_samples, line))
        self.n_events += 1

    def stored(self) -> Stored:
        """What has been written, as the columnar file stores it (needs `keep`); built once when
        the writer is closed (both `close` and `trace` need it)."""
        if self._stored is not None:
            return self._stored
        if self.buffer is None:
            buf = ColumnBuffer(())
        else:
            buf = self.buffer
        columns, violations = buf.columns()
        end = self._end or TraceEnd(EndReason.DURATION, self.n_samples, self.n_events)
        stored = Stored(self._record, columns, violations, tuple(line for _, line in self._events),
                        np.array([at for at, _ in self._events], dtype=np.int64), end.to_json())
        if self._end is not None:
            self._stored = stored
        return stored

    def close(self, reason: EndReason) -> None:
        """Write the end record and move the file into place (in memory: only the end record)."""
        self._end = TraceEnd(EndReason(reason), self.n_samples, self.n_events)
        fh = self._fh
        if fh is None:
            self._closed = True
            return
        try:
            if self.columnar:
                write_npz(fh, self.stored())  # type: ignore[arg-type]
            else:
                self._text().write(_dumps(self._end.to_json()) + "\n")
            fh.close()
            self._closed = True
            os.replace(self._tmp, self.path)
        except OSError as err:
            fh.close()
            self._closed = True
            self._tmp.unlink(missing_ok=True)
            raise LtlcraftError(f"{self.path}: cannot write the trace ({err.strerror or err})") from None

    def trace(self) -> Trace:
        """The trace written, from memory (needs `keep` and `close`): what `read_trace` would give."""
        if not (self.keep and self._end is not None):
            msg = "TraceWriter.trace() needs keep=True and a closed writer"
            raise ValueError(msg)
        return trace_from_stored(self.path, self.stored(), self._header)

    def abort(self) -> None:
        """Drop the partial file (on an exception)."""
        if not self._closed:
            if self._fh is not None:
                self._fh.close()
                self._tmp.unlink(missing_ok=True)
            self._closed = True

    def __enter__(self) -> TraceWriter:
        return self

    def __exit__(self, exc_type: object, *_: object) -> None:
        if exc_type is not None or not self._closed:
            self.abort()


def _fields(layout: Sequence[tuple[str, str]]) -> str:
    return ",".join(f'"{name}":{"NUM" if how == "num" else "STR"}' for name, how in layout)


#: A sample's text with its JSON texts at STR and its floats at NUM, from the field table.
_AGENT = "{" + _fields(AGENT_LAYOUT) + "}"
_LAYOUT = '{"t":NUM,"agents":{STR:' + _AGENT + ",STR:" + _AGENT + '},"leader":STR,' + _fields(RUN_LAYOUT) + "}"
#: The floats of one sample (each one '%f|' conversion of the fast template).
_PER_SAMPLE = _LAYOUT.count("NUM")
#: Samples formatted before they are finished and written in one go (~0.3 MB of text at most);
#: templates kept per (leader, modes, violations).
_BATCH = 500
_MAX_TEMPLATES = 1024
_FLOATS = {float}
_MARK, _ZERO, _DIGIT = np.uint8(ord("|")), np.uint8(ord("0")), np.uint8(10)
#: 0 < |x| < 1e-4 prints with an exponent in repr (1e-05): for a = 1..99 (the 6-decimal text
#: "0.0000dd" of a·1e-6), repr's text left-aligned in those 8 bytes, and which of them to keep.
_SMALL_TEXT = np.zeros((100, 8), dtype=np.uint8)
_SMALL_KEEP = np.zeros((100, 8), dtype=bool)
for _a in range(1, 100):
    _r = repr(_a / 1e6).encode()
    _SMALL_TEXT[_a, :len(_r)] = np.frombuffer(_r, dtype=np.uint8)
    _SMALL_KEEP[_a, :len(_r)] = True


def _digit(buf: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Whether the bytes of `buf` at `at` are ASCII digits (uint8 arithmetic wraps below '0')."""
    return (buf[at] - _ZERO) < _DIGIT


def _finish(text: str) -> tuple[str, np.ndarray]:
    """Batch text of fast templates ('%f|' numbers) to repr's texts, and the marks (the numbers,
    in order) the fast path cannot write: nan, inf, or ten or more integer digits.

    '%f' always prints six decimals, so the point sits 7 bytes before each mark: the mark goes,
    each number loses its trailing zeros but one after the point, and "[-]0.0000dd" (a ≠ 0)
    becomes repr's exponent form from `_SMALL_TEXT`. All of it is a few NumPy passes over the
    batch's bytes instead of Python work per number."""
    buf = np.frombuffer(bytearray(text, "utf-8"), dtype=np.uint8)
    m = np.flatnonzero(buf == _MARK)
    keep = np.ones(buf.size, dtype=bool)
    keep[m] = False
    bad = ~_digit(buf, m - 1)                                   # "nan|", "inf|"
    far = np.flatnonzero(_digit(buf, m - 17))                   # m - 17 ≥ -4: it never leaves the buffer
    for k in range(8, 17):                                      # (a negative index is the batch's end: the
        far = far[_digit(buf, m[far] - k)]                      # ':' before the number stops the run first)
    bad[far] = True
    z = m
    for k in range(1, 6):                                       # at most 5 of the 6 decimals go: "x.0" stays
        z = z[buf[z - k] == _ZERO]
        keep[z - k] = False
    small = np.flatnonzero((buf[m - 3] == _ZERO) & (buf[m - 6] == _ZERO) & ~bad)
    for k in (4, 5, 8):
        small = small[buf[m[small] - k] == _ZERO]
    small = small[~_digit(buf, m[small] - 9)]
    at = m[small]
    a = (buf[at - 2] - _ZERO).astype(np.intp) * 10 + (buf[at - 1] - _ZERO)
    at, a = at[a > 0], a[a > 0]
    window = at[:, None] + np.arange(-8, 0)
    buf[window] = _SMALL_TEXT[a]
    keep[window] = _SMALL_KEEP[a]
    return buf[keep].tobytes().decode("utf-8"), np.flatnonzero(bad)


def _rounded(data: Mapping[str, Any]) -> dict[str, Any]:
    return {k: round(v, 6) if isinstance(v, float) else v for k, v in data.items()}


def _json_number(v: float) -> str:
    """What the sample dict's `json.dumps` printed for v (it refuses inf and nan with a ValueError)."""
    return json.dumps(round(v, 6), allow_nan=False)


def _exact(template: str, values: Sequence[float]) -> str:
    """The sample line through json itself: `template` (its NUMs '%s') with each float's JSON."""
    return template % tuple(map(_json_number, values))


def _template(num: str, strings: Sequence[str]) -> str:
    """_LAYOUT with the JSON texts in place (their % escaped) and each NUM a `num` conversion."""
    parts = [p.replace("NUM", num) for p in _LAYOUT.split("STR")]
    return parts[0] + "".join(s.replace("%", "%%") + p for s, p in zip(strings, parts[1:], strict=True))


def sample_record(names: tuple[str, str], values: Sequence[float], modes: tuple[str, str], leader: int,
                  f_d: float, violations: int) -> dict[str, Any]:
    """The exact sample record for the field table's floats `values` (t, then each agent's, then
    the run's, in table order; rounded to 6 decimals here) and its texts: what `SampleEncoder`
    writes, through a dict."""
    nums = iter(round(v, 6) for v in values)
    texts = {"F_d": f_d, "violations": violations}
    rec: dict[str, Any] = {"t": next(nums), "agents": {}}
    for name, mode in zip(names, modes, strict=True):
        rec["agents"][name] = {k: (mode if how == "text" else next(nums)) for k, how in AGENT_LAYOUT}
    rec["leader"] = names[leader]
    rec.update({k: (texts[k] if how == "text" else next(nums)) for k, how in RUN_LAYOUT})
    return rec


class SampleEncoder:
    """The trace's samples, byte for byte what `TraceWriter.sample` writes for `sample_record`
    (same keys, same order; floats as `json.dumps` prints round(x, 6), i.e. repr), at a fraction
    of the cost: round() and repr() cost ~1 µs a float, and a sample has 29.

    Fast path: the floats through one '%.6f' format ('%f') into a template that already holds the
    sample's strings (cached per leader, modes and violation count, which rarely change): the
    same correctly rounded decimal that round(x, 6) converts back to a float. Batches of lines
    are then finished on their bytes (`_finish`): trailing zeros stripped, 0 < |x| < 1e-4 given
    repr's exponent form. With at most 9 integer digits the stripped text has ≤ 15 significant
    digits, so it is the shortest that reads back as round(x, 6): repr's text. Anything else
    takes the exact path, json itself: an int (at `sample`), a name holding "|" (the template's
    number mark), and nan, inf or 10 integer digits (found in the batch; those lines redone).
    Events go through `event`, which writes the pending samples first, so the order is kept.
    """

    __slots__ = ("_agents", "_codes", "_f_d", "_f_d_value", "_kept", "_modes", "_names", "_pending", "_rows",
                 "_templates", "_writer")

    def __init__(self, writer: TraceWriter, names: tuple[str, str], f_d: float) -> None:
        """Samples of agents `names` into `writer`; `f_d` is the run's constant desired force."""
        self._writer = writer
        self._agents = names
        self._names = (json.dumps(names[0]), json.dumps(names[1]))
        self._f_d = json.dumps(f_d, allow_nan=False)
        self._f_d_value = f_d
        self._modes: dict[str, int] = {str(m): i for i, m in enumerate(MODES)}
        self._templates: dict[tuple[int, str, str, int], tuple[str, str | None]] = {}
        self._pending: list[str] = []                              # fast-path lines, unfinished
        self._rows: list[tuple[tuple[float, ...], str]] = []       # their floats and exact template
        self._kept: list[tuple[float, ...]] = []                   # with `writer.keep`: the floats,
        self._codes: list[tuple[int, int, int, int]] = []          # leader, mode codes, violations

    def _new_templates(self, key: tuple[int, str, str, int]) -> tuple[str, str | None]:
        """(exact template, fast template or None) for (leader, mode 0, mode 1, violations)."""
        leader, m0, m1, violations = key
        n0, n1 = self._names
        strings = (n0, json.dumps(m0), n1, json.dumps(m1), self._names[leader], self._f_d, json.dumps(violations))
        plain = not any("|" in s for s in strings)
        if len(self._templates) >= _MAX_TEMPLATES:
            self._templates.clear()
        fast = _template("%f|", strings) if plain else None     # %f is %.6f, and parses faster
        pair = self._templates[key] = (_template("%s", strings), fast)
        return pair

    def sample(self, values: tuple[float, ...], leader: int, mode0: str, mode1: str, violations: int) -> None:
        """One sample: the field table's floats in order (t, each agent's, the run's), the leader's
        index, both agents' modes and the violation count."""
        writer = self._writer
        if writer.keep:   # the columns in memory, handed over at `flush`
            kept = self._kept
            kept.append(values)
            self._codes.append((leader, self._modes.get(mode0, -1), self._modes.get(mode1, -1), violations))
            if writer.columnar:
                if len(kept) >= _BATCH:
                    self.flush()
                return
        key = (leader, mode0, mode1, violations)
        exact, fast = self._templates.get(key) or self._new_templates(key)
        if fast is not None and {*map(type, values)} == _FLOATS:
            self._pending.append(fast % values)
            self._rows.append((values, exact))
            if len(self._pending) >= _BATCH:
                self.flush()
        else:
            self.flush()
            self._writer.sample_lines(_exact(exact, values) + "\n", 1)

    def sample_block(self, floats: np.ndarray, codes: np.ndarray) -> None:
        """Samples as arrays, as the compiled loop records them: the field table's floats (n, 29)
        and (leader, mode 0, mode 1, violations) codes (n, 4), modes as indices into MODES. A
        columnar trace takes them as they are; text goes sample by sample through `sample`."""
        if self._writer.columnar:
            self.flush()
            self._writer.keep_block(self._agents, floats, self._f_d_value, codes.astype(np.int64))
            return
        for values, (leader, m0, m1, violations) in zip(floats.tolist(), codes.astype(np.int64).tolist(), strict=True):
            self.sample(tuple(values), leader, MODES[m0], MODES[m1], violations)

    def flush(self) -> None:
        """Hand the kept samples to the writer; finish and write the pending fast-path lines (any
        the fast path cannot write redone exactly)."""
        if self._kept:
            self._writer.keep_block(self._agents, np.array(self._kept, dtype=np.float64), self._f_d_value,
                                    np.array(self._codes, dtype=np.int64))
            self._kept.clear()
            self._codes.clear()
        pending = self._pending
        if pending:
            text, bad = _finish("\n".join(pending) + "\n")
            if bad.size:
                lines = text.split("\n")              # JSON texts hold no raw newline
                for i in {int(j) for j in bad // _PER_SAMPLE}:
                    values, exact = self._rows[i]
                    lines[i] = _exact(exact, values)
                text = "\n".join(lines)
            self._writer.sample_lines(text, len(pending))
            pending.clear()
            self._rows.clear()

    def event(self, t: float, kind: str, agent: str, data: Mapping[str, Any]) -> None:
        """An event record (t and floats rounded to 6 decimals), after the samples before it."""
        self.flush()
        self._writer.event(round(t, 6), kind, agent, **_rounded(data))
