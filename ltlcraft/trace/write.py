"""Writing a trace: `TraceWriter` (atomic, streaming) and `SampleEncoder`, the fast encoder of
samples, both built from the field table of `ltlcraft.trace.model`.

A trace is written to a temporary file and renamed into place on success, so no partial trace
is ever left behind. `sample_record` is the exact form of a sample (a dict through `json.dumps`);
`SampleEncoder` writes the same bytes at a third of the cost (a Hypothesis test holds them equal).
"""
from __future__ import annotations

import json
import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ltlcraft.errors import LtlcraftError
from ltlcraft.trace.model import (
    AGENT_LAYOUT,
    FORMAT,
    RUN_LAYOUT,
    VERSION,
    TraceEnd,
    TraceHeader,
)
from ltlcraft.trace.read import open_text
from ltlcraft.vocab import EndReason, EventKind

_KINDS = frozenset(EventKind)


def _dumps(obj: Mapping[str, Any]) -> str:
    return json.dumps(obj, separators=(",", ":"), allow_nan=False)


class TraceWriter:
    """Streams a trace to `path` atomically: use as a context manager; `close(reason)` commits."""

    def __init__(self, path: str | os.PathLike[str], header: TraceHeader | Mapping[str, Any]) -> None:
        self.path = Path(path)
        # The temporary keeps the real suffix so gzip is chosen the same way.
        self._tmp = self.path.with_name(f".{self.path.name}.partial{self.path.suffix}")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._fh = open_text(self._tmp, "w")
        except OSError as err:
            raise LtlcraftError(f"{self.path}: cannot write the trace ({err.strerror or err})") from None
        record = header.to_json() if isinstance(header, TraceHeader) else header
        self._fh.write(_dumps({"format": FORMAT, "version": VERSION, **record}) + "\n")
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
        """Append one event at time `t`; `kind` must be an EventKind, so a typo fails at once."""
        if kind not in _KINDS:
            msg = f"unknown trace event kind {kind!r}"
            raise ValueError(msg)
        self._fh.write(_dumps({"t": t, "event": kind, "agent": agent, **data}) + "\n")
        self.n_events += 1

    def close(self, reason: EndReason) -> None:
        """Write the end record and move the file into place."""
        end = TraceEnd(EndReason(reason), self.n_samples, self.n_events)
        self._fh.write(_dumps(end.to_json()) + "\n")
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


def _fields(layout: Sequence[tuple[str, str]]) -> str:
    return ",".join(f'"{name}":{"NUM" if how == "num" else "STR"}' for name, how in layout)


#: A sample's text with its JSON texts at STR and its floats at NUM, from the field table.
_AGENT = "{" + _fields(AGENT_LAYOUT) + "}"
_LAYOUT = '{"t":NUM,"agents":{STR:' + _AGENT + ",STR:" + _AGENT + '},"leader":STR,' + _fields(RUN_LAYOUT) + "}"
#: '%f|' (= '%.6f|') text to repr's: drop trailing zeros (runs of 5 to 2, then a single one unless
#: it is the zero of "x.0"), then the end marks "|".
_STRIP = (("00000|", "|"), ("0000|", "|"), ("000|", "|"), ("00|", "|"), (".0|", ".0"), ("0|", ""), ("|", ""))
#: 0 < |x| < 1e-4 prints with an exponent in repr (1e-05): the 6-decimal texts that need it.
_SMALL = re.compile(r":-?0\.0000\d+")
_SMALL_REPR = {f"{sign}{v:.6f}".rstrip("0"): f"{sign}{v!r}"
               for sign in (":", ":-") for v in (i / 1e6 for i in range(1, 100))}
_FLOATS = {float}
#: Samples formatted before they are written in one go; templates kept per (leader, modes, violations).
_BATCH = 50
_MAX_TEMPLATES = 1024


def _rounded(data: Mapping[str, Any]) -> dict[str, Any]:
    return {k: round(v, 6) if isinstance(v, float) else v for k, v in data.items()}


def _small_repr(m: re.Match[str]) -> str:
    return _SMALL_REPR[m[0]]


def _json_number(v: float) -> str:
    """What the sample dict's `json.dumps` printed for v (it refuses inf and nan with a ValueError)."""
    return json.dumps(round(v, 6), allow_nan=False)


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
    (same keys, same order; floats as `json.dumps` prints round(x, 6), i.e. repr), at a third
    of the cost: round() and repr() cost ~1 µs a float, and a sample has 25.

    Fast path: the floats through one '%.6f' format ('%f') into a template that already holds the
    sample's strings (cached per leader, modes and violation count, which rarely change): the
    same correctly rounded decimal that round(x, 6) converts back to a float. Batches of lines
    then get their trailing zeros stripped and 0 < |x| < 1e-4 given repr's exponent form. For
    1e-4 ≤ |x| < 1e9 the stripped text has ≤ 15 significant digits, so it is the shortest that
    reads back as round(x, 6): repr's text. Anything else (an int, |x| ≥ 1e9, inf, nan, or a
    name holding "|" or ":", which the stripping could touch) takes the exact path, json itself.
    Events go through `event`, which writes the pending samples first, so the order is kept.
    """

    __slots__ = ("_f_d", "_names", "_pending", "_templates", "_writer")

    def __init__(self, writer: TraceWriter, names: tuple[str, str], f_d: float) -> None:
        """Samples of agents `names` into `writer`; `f_d` is the run's constant desired force."""
        self._writer = writer
        self._names = (json.dumps(names[0]), json.dumps(names[1]))
        self._f_d = json.dumps(f_d, allow_nan=False)
        self._templates: dict[tuple[int, str, str, int], tuple[str, str | None]] = {}
        self._pending: list[str] = []

    def _new_templates(self, key: tuple[int, str, str, int]) -> tuple[str, str | None]:
        """(exact template, fast template or None) for (leader, mode 0, mode 1, violations)."""
        leader, m0, m1, violations = key
        n0, n1 = self._names
        strings = (n0, json.dumps(m0), n1, json.dumps(m1), self._names[leader], self._f_d, json.dumps(violations))
        plain = not any("|" in s or ":" in s for s in strings)
        if len(self._templates) >= _MAX_TEMPLATES:
            self._templates.clear()
        fast = _template("%f|", strings) if plain else None     # %f is %.6f, and parses faster
        pair = self._templates[key] = (_template("%s", strings), fast)
        return pair

    def sample(self, values: tuple[float, ...], leader: int, mode0: str, mode1: str, violations: int) -> None:
        """One sample: the field table's floats in order (t, each agent's, the run's), the leader's
        index, both agents' modes and the violation count."""
        key = (leader, mode0, mode1, violations)
        exact, fast = self._templates.get(key) or self._new_templates(key)
        if (fast is not None and {*map(type, values)} == _FLOATS and -1e9 < min(values) and max(values) < 1e9
                and "n|" not in (text := fast % values)):           # "nan|": min and max may miss a nan
            self._pending.append(text)
            if len(self._pending) >= _BATCH:
                self.flush()
        else:
            line = exact % tuple(map(_json_number, values))
            self.flush()
            self._writer.sample_lines(line + "\n", 1)

    def flush(self) -> None:
        """Finish and write the pending fast-path lines."""
        pending = self._pending
        if pending:
            text = "\n".join(pending) + "\n"
            for old, new in _STRIP:
                text = text.replace(old, new)
            text = _SMALL.sub(_small_repr, text)     # (most batches hold one: no `in` test first)
            self._writer.sample_lines(text, len(pending))
            pending.clear()

    def event(self, t: float, kind: str, agent: str, data: Mapping[str, Any]) -> None:
        """An event record (t and floats rounded to 6 decimals), after the samples before it."""
        self.flush()
        self._writer.event(round(t, 6), kind, agent, **_rounded(data))
