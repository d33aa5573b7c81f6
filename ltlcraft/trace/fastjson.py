"""A fast reader for JSON Lines traces in the exact layout the writer produces, vectorised with NumPy.

`read_fast(path)` returns the same `Trace` as the exact reader (`read.read_jsonl`: `json` on every
line) or None when anything is unexpected, and the caller then takes the exact path, which gives
the precise error or the result. Identical results are the contract (a Hypothesis test holds it).

How (two NumPy scans of the bytes, for newlines and colons; the rest works on positions): the
sample lines are found by their colons (a sample line has exactly one per value, and the bytes
before its second are `agents":`); each colon must end its skeleton piece of the field table
(keys, order, punctuation, the first sample's agent names), compared as 8-byte words, so a line
with a different key, order, spacing or escape falls back; a value runs from its colon to the
next piece. The three string slots must be one of the known JSON texts (a mode, an agent name);
every numeric slot must be a JSON number (sign, digits, one point with digits either side; no
leading zero), read right-aligned in a 16-byte window (two words, classified byte-parallel):
its digits as an exact integer divided by 10^decimals, one correctly rounded division, which is
what `float()` gives; with an exponent (M e X, M such a decimal) N · 10^(X − decimals) or
N / 10^(decimals − X), one rounding of exact operands; 17+ characters, 16+ digits or powers
beyond 10^22 go through `float()` itself after a JSON-number match; `-0` (a JSON integer, read
as 0 by `json`), long integers and non-finite results are handled as the exact path does.
Header, events and the end record are decoded by `json` itself.
"""
from __future__ import annotations

import gzip
import json
import mmap
import re
import zlib
from dataclasses import dataclass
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

#: Lines per vectorised block (bounded temporary memory: a few MB per 1,000 lines).
BLOCK = 2048
#: Width of the window a number is read in (two 8-byte words, right-aligned at its end).
WIDTH = 16
_KINDS = frozenset(EventKind)
_SLOT_CODES = {"num": 0, "object": 1, "mode": 2, "leader": 3}
_COLON, _RBRACE, _MINUS, _ZERO = (ord(c) for c in ":}-0")
# Byte-parallel arithmetic on 8-byte words (SWAR): every byte at once, no carry between bytes.
_U = np.uint64
_HIGH, _ONES = _U(0x8080808080808080), _U(0x0101010101010101)
_ASCII_ZERO, _TENS = _U(0x3030303030303030), _U(0x0A0A0A0A0A0A0A0A)
_RANKS = _U(0x0102030405060708)   # times 0/1 bytes, the top byte sums (index + 1) over the set ones
_PAIR_MASK, _MUL1, _MUL2 = _U(0x000000FF000000FF), _U(100 + (1000000 << 32)), _U(1 + (10000 << 32))
#: The word with its top n bytes set (a right-aligned text of n bytes), n = 0..8.
_TOP = np.array([((1 << 64) - 1) ^ ((1 << (8 * (8 - n))) - 1) for n in range(9)], dtype=np.uint64)
_IS_DIGIT = np.zeros(256, dtype=bool)
_IS_DIGIT[ord("0"):ord("9") + 1] = True
_POW10 = np.array([10 ** k for k in range(19)], dtype=np.int64)
_FPOW10 = 10.0 ** np.arange(23)
_JSON_NUMBER = re.compile(rb"-?(?:0|[1-9][0-9]*)(?:\.[0-9]+)?(?:[eE][+-]?[0-9]+)?")
# The 8 bytes before the second colon of a sample line and of an event line.
_AGENTS_WORD = int.from_bytes(b'agents":', "little")
_EVENT_WORD = int.from_bytes(b'"event":', "little")


#: The bytes of a trace: decompressed, or the file mapped.
Data = bytes | mmap.mmap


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


def _read_bytes(p: Path) -> Data:
    """The file's bytes: a gzip file decompressed, any other mapped read-only (its pages in place,
    no copy and no fresh memory)."""
    try:
        if p.suffix == ".gz":
            return gzip.decompress(p.read_bytes())
        with p.open("rb") as fh:
            populate = getattr(mmap, "MAP_POPULATE", 0)
            if hasattr(mmap, "MAP_SHARED"):
                return mmap.mmap(fh.fileno(), 0, flags=mmap.MAP_SHARED | populate, prot=mmap.PROT_READ)
            return mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ)   # (Windows)
    except (OSError, EOFError, ValueError, zlib.error) as err:   # (ValueError: an empty file cannot be mapped)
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
    if data[-1:] != b"\n" or data.find(b"\r") >= 0:
        raise _Unexpected
    buf = np.frombuffer(data, dtype=np.uint8)
    nl = np.flatnonzero(buf == 10)
    if len(nl) < 3 or nl[0] == 0 or (np.diff(nl) == 1).any():   # (a blank line)
        raise _Unexpected
    header = _decode(data[:nl[0]])
    if not isinstance(header, dict) or header.get("format") != FORMAT or header.get("version") != VERSION:
        raise _Unexpected
    end = _decode(data[nl[-2] + 1:nl[-1]])
    if not (isinstance(end, dict) and end.get("end") is True and isinstance(end.get("reason"), str)):
        raise _Unexpected
    n = end.get("samples")
    if type(n) is not int or not 0 < n <= len(nl) - 2:
        raise _Unexpected
    words = np.ndarray((len(data) - 7,), dtype="<u8", buffer=data, strides=(1,))   # the 8 bytes at each offset
    layout = _Layout.of(_first_agents(data, nl))
    agents, m = layout.agents, len(layout.agents)
    # The columns are filled in place, block by block, at the size the end record declares (a
    # file holding another number of samples takes the exact path): one row per field, in the
    # order `Columns` views them column-major, `t` first; the numeric slots that are no column
    # (`violations`) are not kept.
    rows = ["t", *(f"{a}.{f}" for f in AGENT_FIELDS for a in agents), *RUN_FIELDS]
    keep = [layout.numeric.index(name) for name in rows]
    values, leader = np.empty((len(rows), n)), np.empty(n, dtype=np.int64)
    mode = np.empty((n, m), dtype=np.int64, order="F")
    starts, stops, done = [], [], 0
    for k in range(0, len(nl) - 2, BLOCK):
        block, lead, modes, s, e = _block(data, buf, words, nl[k:min(k + BLOCK, len(nl) - 2) + 1], layout)
        size = block.shape[1]
        if done + size > n:
            raise _Unexpected
        values[:, done:done + size] = block[keep]
        leader[done:done + size], mode[done:done + size] = lead, modes
        starts.append(s)
        stops.append(e)
        done += size
    events = _events(data, np.concatenate(starts), np.concatenate(stops), header)
    if done != n or end.get("events") != len(events):
        raise _Unexpected
    agent = values[1:1 + len(AGENT_FIELDS) * m].reshape(len(AGENT_FIELDS), m, n).transpose(2, 1, 0)
    columns = Columns(agents, values[0], leader, mode, values[1 + len(AGENT_FIELDS) * m:].T, agent)
    return header, columns, events, TraceEnd(EndReason(end["reason"]), n, len(events))


def _first_agents(data: Data, nl: np.ndarray) -> tuple[str, ...]:
    """The agents of the first sample line, in its order."""
    for k in range(len(nl) - 2):
        rec = _decode(data[nl[k] + 1:nl[k + 1]])
        if isinstance(rec, dict) and isinstance(rec.get("agents"), dict):
            return tuple(rec["agents"])
        if not (isinstance(rec, dict) and "event" in rec):
            raise _Unexpected
    raise _Unexpected


@dataclass(frozen=True, slots=True)
class _Layout:
    """A sample line as the reader checks it, one slot per colon: each slot's kind; the piece of
    skeleton ending with the slot's colon, as 8-byte words (which slots have a q-th word from
    the colon back, its bytes and mask); how far before the next colon (the last: before the
    newline) the slot's value ends; the agents and the numeric slots' names, in line order."""

    agents: tuple[str, ...]
    kinds: np.ndarray
    ends: np.ndarray
    word_slots: tuple[np.ndarray, ...]
    word_values: tuple[np.ndarray, ...]
    word_masks: tuple[np.ndarray, ...]
    numeric: tuple[str, ...]

    @classmethod
    def of(cls, agents: tuple[str, ...]) -> _Layout:
        skeleton, slots = _layout(agents)
        parts = skeleton[:-1].split(b":")   # the newline is not part of the line's text
        if len(parts) != len(slots) + 1:    # (an agent's name holds a colon)
            raise _Unexpected
        pieces = [part + b":" for part in parts[:-1]]
        ends = np.array([len(pc) - 1 for pc in pieces[1:]] + [len(parts[-1])], dtype=np.int64)
        w_slots, w_values, w_masks = [], [], []
        for q in range(-(-max(len(pc) for pc in pieces) // 8)):
            chosen = [j for j, pc in enumerate(pieces) if len(pc) > 8 * q]
            chunks = [pieces[j][max(0, len(pieces[j]) - 8 * (q + 1)):len(pieces[j]) - 8 * q] for j in chosen]
            w_slots.append(np.array(chosen, dtype=np.int64))
            w_values.append(np.array([int.from_bytes(bytes(8 - len(ch)) + ch, "little") for ch in chunks],
                                     dtype=np.uint64))
            w_masks.append(np.array([((1 << 64) - 1) ^ ((1 << (8 * (8 - len(ch)))) - 1) for ch in chunks],
                                    dtype=np.uint64))
        kinds = np.array([_SLOT_CODES[k] for k, _ in slots], dtype=np.int8)
        numeric = tuple(name or "" for k, name in slots if k == "num")
        return cls(agents, kinds, ends, tuple(w_slots), tuple(w_values), tuple(w_masks), numeric)


def _block(data: Data, buf: np.ndarray, words: np.ndarray, nl: np.ndarray,
           layout: _Layout) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(numeric values (numeric slots, n), leader codes, mode codes (n, m), event line starts, stops) of the
    body lines between consecutive newlines of `nl`."""
    starts, stops = nl[:-1] + 1, nl[1:]
    lo = int(starts[0])
    colons = np.flatnonzero(buf[lo:int(stops[-1])] == _COLON) + lo
    first = np.searchsorted(colons, starts)
    count = np.diff(np.append(first, len(colons)))
    if not (count >= 2).all():
        raise _Unexpected
    second = words[colons[first + 1] - 7]
    per = len(layout.kinds)
    is_sample = (second == _AGENTS_WORD) & (count == per)
    is_event = second == _EVENT_WORD
    if not (is_sample | is_event).all():
        raise _Unexpected
    n = int(is_sample.sum())
    c = colons[first[is_sample][:, None] + np.arange(per)]          # (n, per): each slot's colon
    line_start, line_stop = starts[is_sample], stops[is_sample]
    if not (c[:, 0] == line_start + 4).all() or not (buf[line_stop - 1] == _RBRACE).all():
        raise _Unexpected
    for q, (js, vals, masks) in enumerate(zip(layout.word_slots, layout.word_values, layout.word_masks, strict=True)):
        if not ((words[c[:, js] - 7 - 8 * q] & masks) == vals).all():
            raise _Unexpected
    value_lo = c + 1
    value_hi = np.empty_like(c)
    value_hi[:, :-1] = c[:, 1:] - layout.ends[:-1]
    value_hi[:, -1] = line_stop - layout.ends[-1]
    length = value_hi - value_lo
    obj = layout.kinds == _SLOT_CODES["object"]
    if (length[:, obj] != 0).any() or (length[:, ~obj] <= 0).any():
        raise _Unexpected
    num = layout.kinds == _SLOT_CODES["num"]
    values = _numbers(data, buf, words, value_hi[:, num].T.ravel(), length[:, num].T.ravel()).reshape(-1, n)
    lead, mode = layout.kinds == _SLOT_CODES["leader"], layout.kinds == _SLOT_CODES["mode"]
    leader = _strings(buf, words, value_lo[:, lead].ravel(), value_hi[:, lead].ravel(), list(layout.agents))
    modes = _strings(buf, words, value_lo[:, mode].ravel(), value_hi[:, mode].ravel(), [str(m) for m in MODES])
    return values, leader, modes.reshape(n, len(layout.agents)), starts[is_event], stops[is_event]


def _events(data: Data, starts: np.ndarray, ends: np.ndarray, header: dict[str, Any]) -> tuple[Event, ...]:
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


def _flags(x: np.ndarray) -> np.ndarray:
    """0/1 bytes from bit-7 flags."""
    return x >> _U(7)


def _byte_sum(x: np.ndarray) -> np.ndarray:
    """The sum of the bytes of each word (at most 255)."""
    return (x * _ONES) >> _U(56)


def _eight_digits(v: np.ndarray) -> np.ndarray:
    """The integer of 8 digit values (0-9 per byte, the lowest byte the most significant)."""
    v = v * _U(10) + (v >> _U(8))
    return (((v & _PAIR_MASK) * _MUL1 + ((v >> _U(16)) & _PAIR_MASK) * _MUL2) >> _U(32)) & _U(0xFFFFFFFF)


def _word(w: np.ndarray, inside: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(digits' integer, count of non-digits, rank of the non-digit (index + 1 from the lowest
    byte; summed if several), some non-digit is not a point) of the bytes of `w` that `inside`
    selects: the digits are 0-9 per byte after `^ '0'`; a point becomes 0x1E, which counts as a 0
    digit in the integer (see `_decimals`)."""
    t = (w & inside) ^ _ASCII_ZERO
    high = inside & _HIGH
    digit = ~(((t | _HIGH) - _TENS) | t) & high
    other = _flags(high ^ digit)                                 # 1 at each non-digit byte
    odd = (t & (other * _U(0xFF))) != other * _U(0x1E)           # one that is no point
    value = _eight_digits(t & (_flags(digit) * _U(0xFF)))
    return value, _byte_sum(other), (other * _RANKS) >> _U(56), odd


def _decimals(buf: np.ndarray, words: np.ndarray, hi: np.ndarray,
              length: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(N, decimals, negative, fast) of the texts ending before offsets `hi`, `length` bytes each:
    `fast` where the text is -?D+(.D+)? in JSON's form (no leading zero) with at most 15 digits,
    and then its value is ±N / 10^decimals, N exact.

    The text without its sign is read right-aligned in a WIDTH-byte window of two 8-byte words,
    classified byte by byte in parallel (digit or not; a non-digit must be the one point); the
    digits' integer comes from the two words (8 digits each, combined exactly; the point counts
    as a 0 digit, which shifts the digits left of it one place: N = (S − R)/10 + R with R the
    part right of the point). The high word is read only for texts longer than 8 bytes."""
    neg = buf[hi - length] == _MINUS
    unsigned = length - neg
    short = np.minimum(unsigned, WIDTH)
    low, others, rank_low, odd = _word(words[hi - 8], _TOP[np.minimum(short, 8)])
    total = low.astype(np.int64)
    rank_high = np.zeros(len(hi), dtype=np.uint64)
    wide = np.flatnonzero(short > 8)
    if wide.size:
        value, count, rank, strange = _word(words[hi[wide] - WIDTH], _TOP[short[wide] - 8])
        total[wide] += value.astype(np.int64) * 10**8
        others[wide] += count
        rank_high[wide] = rank
        odd[wide] |= strange
    point_count = others.astype(np.int64)
    decimals = np.where(rank_low > 0, 8 - rank_low.astype(np.int64), 16 - rank_high.astype(np.int64))
    decimals = np.where(point_count == 1, decimals, 0)
    n_digits = unsigned - point_count
    fast = ~odd & (unsigned <= WIDTH) & (n_digits >= 1) & (n_digits <= 15)
    fast &= (point_count == 0) | ((point_count == 1) & (decimals >= 1) & (n_digits - decimals >= 1))
    lead = hi - unsigned                                 # the first digit
    nxt = np.minimum(lead + 1, len(buf) - 1)
    fast &= ~((buf[lead] == _ZERO) & (lead + 1 < hi) & _IS_DIGIT[buf[nxt]])   # a leading zero
    right_part = total % _POW10[decimals]
    whole = np.where(point_count == 1, (total - right_part) // 10 + right_part, total)
    return whole, decimals, neg, fast


def _numbers(data: Data, buf: np.ndarray, words: np.ndarray, hi: np.ndarray, length: np.ndarray) -> np.ndarray:
    """The JSON numbers ending before offsets `hi`, `length` bytes each, as `json` reads them.

    A decimal (`_decimals`) is ±N / 10^decimals: one correctly rounded division of exact floats,
    the float nearest to the decimal, as `float()` gives; one with an exponent, M e X with M such a
    decimal, is N · 10^(X − decimals) or N / 10^(decimals − X), again one rounding of exact
    operands (powers up to 10^22). Anything else (a longer text, a larger power) is matched as
    a JSON number and read by `float()`; a text that is no JSON number, or a long JSON integer
    (`json` makes it an int), takes the exact path."""
    whole, decimals, neg, fast = _decimals(buf, words, hi, length)
    values = whole / _FPOW10[decimals]
    values = np.where(neg, -values, values)
    values[neg & (whole == 0) & (decimals == 0)] = 0.0   # the JSON integer -0 is int 0: +0.0
    slow = np.flatnonzero(~fast)
    if slow.size:
        read, slow_left = _exponents(buf, words, hi[slow], length[slow], slow)
        values[slow] = read
        slow = slow_left
    match = _JSON_NUMBER.fullmatch
    for i, end, size in zip(slow.tolist(), hi[slow].tolist(), length[slow].tolist(), strict=True):
        text = data[end - size:end]
        if not match(text) or not (b"." in text or b"e" in text or b"E" in text):
            raise _Unexpected
        values[i] = float(text)
    if not np.isfinite(values).all():
        raise _Unexpected
    return values


def _exponents(buf: np.ndarray, words: np.ndarray, hi: np.ndarray, length: np.ndarray,
               where: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(values, the positions in `where` still to read): the texts M e X (or E) with M a fast
    decimal and X an optional sign and 1-3 digits, read as `_numbers` says; NaN and kept for
    `float()` otherwise."""
    values = np.full(len(hi), np.nan)
    window = np.stack([words[hi - WIDTH], words[hi - 8]], axis=1).view(np.uint8)
    first = WIDTH - np.minimum(length, WIDTH)
    is_e = ((window == ord("e")) | (window == ord("E"))) & (np.arange(WIDTH) >= first[:, None])
    col = is_e.argmax(axis=1)
    ok = (is_e.sum(axis=1) == 1) & (length <= WIDTH) & (col > first)
    at = hi - WIDTH + col                                 # the e
    sign = np.where(ok, buf[np.minimum(at + 1, hi - 1)], 0)
    signed = (sign == _MINUS) | (sign == ord("+"))
    x_lo = at + 1 + signed
    x_len = hi - x_lo
    ok &= (x_len >= 1) & (x_len <= 3)
    x_digits = buf[np.minimum(x_lo[:, None] + np.arange(3), hi[:, None] - 1)] - np.uint8(_ZERO)
    within = np.arange(3) < x_len[:, None]
    ok &= ((x_digits < 10) | ~within).all(axis=1)
    power = (np.where(within, x_digits, 0).astype(np.int64) * np.array([100, 10, 1])).sum(axis=1)
    power //= _POW10[3 - np.clip(x_len, 1, 3)]            # (the digits sit left-aligned in 3 places)
    power = np.where(sign == _MINUS, -power, power)
    whole, decimals, neg, fast = _decimals(buf, words, at, at - (hi - length))
    ok &= fast
    shift = power - decimals
    ok &= np.abs(shift) <= 22
    scaled = np.where(shift >= 0, whole * _FPOW10[np.clip(shift, 0, 22)], whole / _FPOW10[np.clip(-shift, 0, 22)])
    values[ok] = np.where(neg, -scaled, scaled)[ok]
    return values, where[~ok]


def _strings(buf: np.ndarray, words: np.ndarray, lo: np.ndarray, hi: np.ndarray, texts: list[str]) -> np.ndarray:
    """Index of each span's bytes among the JSON `texts` (anything else: the exact path); a text
    of up to 8 bytes is compared as the one word ending at the span's end."""
    cands = [json.dumps(t).encode("utf-8") for t in texts]
    length = hi - lo
    out = np.full(len(lo), -1, dtype=np.int64)
    if max(len(c) for c in cands) <= 8:
        word = words[hi - 8] & _TOP[np.minimum(length, 8)]
        for i, cand in enumerate(cands):
            out[(length == len(cand)) & (word == _U(int.from_bytes(bytes(8 - len(cand)) + cand, "little")))] = i
    else:
        width = max(len(c) for c in cands)
        window = buf[np.minimum(lo[:, None] + np.arange(width), len(buf) - 1)]
        for i, cand in enumerate(cands):
            row = np.frombuffer(cand, dtype=np.uint8)
            out[(length == len(cand)) & (window[:, :len(cand)] == row).all(axis=1)] = i
    if (out < 0).any():
        raise _Unexpected
    return out
