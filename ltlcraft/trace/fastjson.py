"""A fast reader for JSON Lines traces in the exact layout the writer produces, vectorised with NumPy.

`read_fast(path)` returns the same `Trace` as the exact reader (`read.read_jsonl`: `json` on every
line) or None when anything is unexpected, and the caller then takes the exact path, which gives
the precise error or the result. Identical results are the contract (a Hypothesis test holds it).

How: the sample lines are cut into value spans at their colons (each value runs to the next `,`
or `}`); with the spans removed every line must be byte for byte the skeleton of the field table
(keys, order, punctuation, the first sample's agent names), so a line with a different key, order,
spacing or escape falls back. The three string slots must be one of the known JSON texts (a mode,
an agent name); every numeric slot must be a JSON number (digits, sign, one point with digits
either side, exponent; no leading zero), and all of them are converted at once, exactly: the
digits as an int64 divided by 10^decimals, one correctly rounded division, which is what
`float()` gives (an exponent or 16+ digits: `float()` itself); `-0` (a JSON integer, read as 0 by
`json`), long integers and non-finite results are handled as the exact path does. Header, events and the end record are
decoded by `json` itself.
"""
from __future__ import annotations

import gzip
import json
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from ltlcraft.errors import TraceError
from ltlcraft.trace.columnar import MODES, Columns
from ltlcraft.trace.model import (
    AGENT_FIELDS,
    AGENT_LAYOUT,
    FORMAT,
    RUN_FIELDS,
    RUN_LAYOUT,
    VERSION,
    Event,
    TraceEnd,
    event_from_json,
)
from ltlcraft.vocab import EndReason, EventKind

#: Sample lines per vectorised block (bounded temporary memory: ~1 MB per 2,000 lines).
BLOCK = 8192
_KINDS = frozenset(EventKind)
_DIGIT = np.zeros(256, dtype=bool)
_DIGIT[ord("0"):ord("9") + 1] = True
_NUMERIC = _DIGIT.copy()
for _c in b".eE+-":
    _NUMERIC[_c] = True
_EXPONENT = np.zeros(256, dtype=bool)
_EXPONENT[[ord("e"), ord("E")]] = True
_SLOT_CODES = {"num": 0, "object": 1, "mode": 2, "leader": 3}
_QUOTE, _COMMA, _COLON, _LBRACE, _RBRACE = (ord(c) for c in '",:{}')


class _Unexpected(Exception):
    """Something the fast path does not handle: take the exact path."""


def _layout(agents: tuple[str, ...]) -> tuple[bytes, list[tuple[str, str | None]]]:
    """The skeleton of one sample line (values removed, newline included) and its value slots in
    order: (kind, field) with kind "num", "mode" (field: agent), "leader" or "object"."""
    slots: list[tuple[str, str | None]] = [("num", "t"), ("object", None)]
    text = '{"t":,"agents":{'
    for k, name in enumerate(agents):
        text += ("," if k else "") + json.dumps(name) + ":{"
        slots.append(("object", None))
        for j, (field, _) in enumerate(AGENT_LAYOUT):
            text += ("," if j else "") + f'"{field}":'
            slots.append(("mode", name) if field == "mode" else ("num", f"{name}.{field}"))
        text += "}"
    text += '},"leader":'
    slots.append(("leader", None))
    for field, _ in RUN_LAYOUT:
        text += f',"{field}":'
        slots.append(("num", field))
    return (text + "}\n").encode("ascii"), slots


def _read_bytes(p: Path) -> bytes:
    try:
        data = p.read_bytes()
        return gzip.decompress(data) if p.suffix == ".gz" else data
    except (OSError, EOFError, zlib.error) as err:
        raise _Unexpected from err


def read_fast(p: Path) -> tuple[dict[str, Any], Columns, tuple[Event, ...], TraceEnd] | None:
    """(header record, columns, events, end) of the JSON Lines trace `p`, exactly as the exact reader
    would build them, or None: something is unexpected (the exact reader then decides)."""
    try:
        return _read(p)
    except (_Unexpected, ValueError, TypeError, KeyError, IndexError, UnicodeDecodeError, TraceError):
        return None


def _decode(line: bytes) -> Any:
    from ltlcraft.trace.read import DECODER

    return DECODER.decode(line.decode("utf-8"))


def _read(p: Path) -> tuple[dict[str, Any], Columns, tuple[Event, ...], TraceEnd]:
    data = _read_bytes(p)
    if not data.endswith(b"\n") or b"\r" in data or b"\n\n" in data:
        raise _Unexpected
    buf = np.frombuffer(data, dtype=np.uint8)
    nl = np.flatnonzero(buf == 10)
    starts = np.concatenate(([0], nl[:-1] + 1))
    if len(starts) < 3:
        raise _Unexpected
    header = _decode(data[:nl[0]])
    if not isinstance(header, dict) or header.get("format") != FORMAT or header.get("version") != VERSION:
        raise _Unexpected
    end = _decode(data[starts[-1]:nl[-1]])
    if not (isinstance(end, dict) and end.get("end") is True and isinstance(end.get("reason"), str)):
        raise _Unexpected
    body_starts, body_ends = starts[1:-1], nl[1:-1]
    # Classify each body line by the bytes after its time value: ',"agents":{' or ',"event":'.
    if not (buf[body_starts[:, None] + np.arange(5)] == np.frombuffer(b'{"t":', np.uint8)).all():
        raise _Unexpected
    commas = np.flatnonzero(buf == _COMMA)
    after_t = commas[np.searchsorted(commas, body_starts + 5)]
    window = buf[np.minimum(after_t[:, None] + np.arange(10), len(buf) - 1)]
    is_event = (window[:, :9] == np.frombuffer(b',"event":', np.uint8)).all(axis=1)
    is_sample = (window == np.frombuffer(b',"agents":', np.uint8)).all(axis=1)
    if not (is_event | is_sample).all() or not is_sample.any():
        raise _Unexpected
    events = _events(data, body_starts[is_event], body_ends[is_event], header)
    first = int(np.flatnonzero(is_sample)[0])
    agents = tuple(_decode(data[body_starts[first]:body_ends[first]])["agents"])
    skeleton, slots = _layout(agents)
    chunks = _sample_blocks(data, body_starts[is_sample], body_ends[is_sample])
    parts = [_samples(block, count, skeleton, slots, agents) for block, count in chunks]
    values = np.concatenate([v for v, _, _ in parts])
    leader = np.concatenate([ld for _, ld, _ in parts])
    modes = np.concatenate([m for _, _, m in parts])
    n = len(values)
    if (end.get("samples"), end.get("events")) != (n, len(events)) or type(end["samples"]) is not int:
        raise _Unexpected
    names = [name for kind, name in slots if kind == "num"]
    agent = np.stack([values[:, [names.index(f"{a}.{f}") for f in AGENT_FIELDS]] for a in agents], axis=1)
    run = values[:, [names.index(f) for f in RUN_FIELDS]]
    columns = Columns(agents, values[:, names.index("t")].copy(), leader, modes, run, agent)
    return header, columns, events, TraceEnd(EndReason(end["reason"]), n, len(events))


def _events(data: bytes, starts: np.ndarray, ends: np.ndarray, header: dict[str, Any]) -> tuple[Event, ...]:
    """The typed events, held to the exact reader's rules (any breach: the exact path)."""
    mission = header.get("mission")
    agents = mission.get("agents") if isinstance(mission, dict) else None
    if not isinstance(agents, list):
        raise _Unexpected
    names = {a.get("name") for a in agents if isinstance(a, dict)}
    out: list[Event] = []
    last = float("-inf")
    for s, e in zip(starts.tolist(), ends.tolist(), strict=True):
        rec = _decode(data[s:e])
        t = rec.get("t") if isinstance(rec, dict) else None
        if (not isinstance(t, (int, float)) or isinstance(t, bool) or t < last or rec.get("event") not in _KINDS
                or "end" in rec and rec["end"] is True or rec.get("agent") not in names
                or not isinstance(rec.get("agent"), str)):
            raise _Unexpected
        last = t
        out.append(event_from_json(rec))
    return tuple(out)


def _sample_blocks(data: bytes, starts: np.ndarray, ends: np.ndarray) -> list[tuple[bytes, int]]:
    """The sample lines as blocks of at most BLOCK lines of contiguous bytes (newlines kept)."""
    blocks = []
    for k in range(0, len(starts), BLOCK):
        s, e = starts[k:k + BLOCK], ends[k:k + BLOCK]
        gaps = np.flatnonzero(s[1:] != e[:-1] + 1)   # an event line between two samples
        cut = np.concatenate(([0], gaps + 1, [len(s)]))
        blocks.append((b"".join(data[s[a]:e[b - 1] + 1] for a, b in zip(cut[:-1].tolist(), cut[1:].tolist(),
                                                                         strict=True)), len(s)))
    return blocks


_POW10 = np.array([10 ** k for k in range(19)], dtype=np.int64)
_FPOW10 = 10.0 ** np.arange(23)


def _numbers(buf: np.ndarray, numeric: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The JSON numbers in the spans [lo, hi) (already checked to be JSON number texts), as `json`
    reads them: for -?D+(.D+)? the digits' integer N (exact in int64) divided by 10^decimals, one
    correctly rounded IEEE division, which is the float nearest to the decimal, as `float()` gives;
    an exponent, or 16+ digits, goes through `float()` itself."""
    chars = buf[numeric]
    length = hi - lo
    first = np.concatenate(([0], np.cumsum(length)[:-1]))
    digit = _DIGIT[chars]
    rank = np.cumsum(digit)                          # digits up to and including each char
    before = rank[first] - digit[first]              # digits before each span
    count = rank[first + length - 1] - before        # digits in each span
    span = np.repeat(np.arange(len(lo)), length)
    after = (count[span] - (rank - before[span]))[digit]   # digits after each digit in its span
    ok_width = count <= 15
    weights = _POW10[np.minimum(after, 18)] * (chars[digit] - ord("0")).astype(np.int64)
    n = np.add.reduceat(weights, before) if len(lo) else np.zeros(0, dtype=np.int64)
    dot = np.zeros(len(lo), dtype=np.int64)
    dots = np.flatnonzero(chars == ord("."))
    dot_span = span[dots]
    dot[dot_span] = count[dot_span] - (rank[dots] - before[dot_span])   # digits after the point
    exponent = np.zeros(len(lo), dtype=bool)
    exponent[span[_EXPONENT[chars]]] = True
    neg = chars[first] == ord("-")
    values = n.astype(np.float64) / _FPOW10[np.minimum(dot, 22)]
    values = np.where(neg, -values, values)
    values[neg & (n == 0) & (dot == 0)] = 0.0           # the JSON integer -0 is int 0: +0.0
    if (~ok_width & ~exponent & (dot == 0)).any():
        raise _Unexpected   # a long JSON integer: `json` makes it an int, which may not convert
    slow = np.flatnonzero(exponent | ~ok_width | (dot > 22))
    for i in slow.tolist():
        values[i] = float(buf[lo[i]:hi[i]].tobytes())
    if not np.isfinite(values).all():
        raise _Unexpected
    return values


def _strings(buf: np.ndarray, lo: np.ndarray, hi: np.ndarray, texts: list[str]) -> np.ndarray:
    """Index of each span's bytes among the JSON `texts` (anything else: the exact path)."""
    cands = [json.dumps(t).encode("utf-8") for t in texts]
    width = max(len(c) for c in cands)
    window = buf[np.minimum(lo[:, None] + np.arange(width), len(buf) - 1)]
    length = hi - lo
    out = np.full(len(lo), -1, dtype=np.int64)
    for i, cand in enumerate(cands):
        row = np.frombuffer(cand.ljust(width, b"\0"), dtype=np.uint8)
        hit = (length == len(cand)) & (window[:, :len(cand)] == row[:len(cand)]).all(axis=1)
        out[hit] = i
    if (out < 0).any():
        raise _Unexpected
    return out


def _samples(block: bytes, count: int, skeleton: bytes, slots: list[tuple[str, str | None]],
             agents: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(numeric values (count, n_num), leader codes, mode codes (count, m)) of one block."""
    buf = np.frombuffer(block, dtype=np.uint8)
    per = len(slots)
    colons = np.flatnonzero(buf == _COLON)
    if len(colons) != per * count:
        raise _Unexpected
    delims = np.flatnonzero((buf == _COMMA) | (buf == _RBRACE))
    lo = colons + 1
    hi = delims[np.minimum(np.searchsorted(delims, lo), len(delims) - 1)]
    kinds = np.tile(np.array([_SLOT_CODES[k] for k, _ in slots], dtype=np.int8), count)
    obj = kinds == _SLOT_CODES["object"]
    if not (buf[lo[obj]] == _LBRACE).all():
        raise _Unexpected
    hi[obj] = lo[obj]
    if ((hi - lo)[~obj] <= 0).any():
        raise _Unexpected
    marks = np.zeros(len(buf) + 1, dtype=np.int8)
    marks[lo[~obj]] = 1
    marks[hi[~obj]] = -1
    inside = np.cumsum(marks[:-1], dtype=np.int8).astype(bool)
    if buf[~inside].tobytes() != skeleton * count:
        raise _Unexpected
    num = kinds == _SLOT_CODES["num"]
    nlo, nhi = lo[num], hi[num]
    text_slot = kinds >= _SLOT_CODES["mode"]
    marks[:] = 0
    marks[lo[text_slot]] = 1
    marks[hi[text_slot]] = -1
    numeric = inside & ~np.cumsum(marks[:-1], dtype=np.int8).astype(bool)
    if not _NUMERIC[buf[numeric]].all():
        raise _Unexpected
    first = buf[nlo]
    neg = first == ord("-")
    lead = nlo + neg
    if not (_DIGIT[buf[lead]].all() and _DIGIT[buf[nhi - 1]].all()):
        raise _Unexpected
    second = np.minimum(lead + 1, nhi - 1)
    if ((buf[lead] == ord("0")) & (lead + 1 < nhi) & _DIGIT[buf[second]]).any():   # leading zero
        raise _Unexpected
    dots = np.flatnonzero(numeric & (buf == ord(".")))
    if not (_DIGIT[buf[dots - 1]].all() and _DIGIT[buf[dots + 1]].all()):
        raise _Unexpected
    signs = np.flatnonzero(numeric & ((buf == ord("+")) | (buf == ord("-"))))
    at_start = np.zeros(len(buf), dtype=bool)
    at_start[nlo] = True
    inner = signs[~at_start[signs]]
    if not _EXPONENT[buf[inner - 1]].all():
        raise _Unexpected
    values = _numbers(buf, numeric, nlo, nhi)
    n_num = int(num.sum()) // count
    lead_slot, mode_slot = kinds == _SLOT_CODES["leader"], kinds == _SLOT_CODES["mode"]
    leader = _strings(buf, lo[lead_slot], hi[lead_slot], list(agents))
    modes = _strings(buf, lo[mode_slot], hi[mode_slot], [str(m) for m in MODES])
    return values.reshape(count, n_num), leader, modes.reshape(count, len(agents))
