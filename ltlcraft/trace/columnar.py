"""The columnar trace (`.npz`): the same trace as JSON Lines, stored as NumPy arrays, read in
milliseconds.

Why `.npz` (uncompressed `numpy.savez`) and not Arrow/Parquet: NumPy is already a dependency,
the columns are NumPy arrays in memory anyway, and an uncompressed member is read by one `read`
into its final array with no decoding at all, which is what makes a 360,000-sample hour of trace
load in well under 0.1 s. Parquet would add pyarrow (≈ 100 MB) for compression this job does not
need (the file is already ~2× smaller than the JSON Lines).

Members (`allow_pickle=False`; every array has a fixed dtype and shape):
- `meta`: UTF-8 JSON {"format": "ltlcraft-trace", "version": 1, "layout": "columns", "agents",
  "modes", "agent_fields", "run_fields", "header" (the JSON Lines header record without format
  and version), "end" (the end record)};
- `t` (n,), `run` (n, len(RUN_FIELDS)), `agent` (n, m, len(AGENT_FIELDS)) float64;
  `leader` (n,), `mode` (n, m), `violations` (n,) int64 (-1: no agent / unknown mode);
- `events`: the event records as UTF-8 JSON Lines, `event_at` (k,) int64: how many samples come
  before each event in the JSON Lines order (so `ltlcraft convert` round-trips byte for byte).
Float values are those of the JSON Lines (rounded to 6 decimals by the simulator's writer:
`round6` is Python's `round(x, 6)`, vectorised and exact).
"""
from __future__ import annotations

import io
import json
import math
import mmap
import zipfile
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, Literal

import numpy as np

from ltlcraft.errors import TraceError
from ltlcraft.trace.model import AGENT_FIELDS, FORMAT, RUN_FIELDS, VERSION
from ltlcraft.vocab import Mode

SUFFIX = ".npz"
LAYOUT = "columns"
MODES: tuple[Mode, ...] = tuple(Mode)
#: Rows gathered as tuples before they become one array chunk (bounded memory per row).
CHUNK = 4096
#: Alignment (bytes) of each member's array data in the file (numpy's own for .npy headers), and
#: the ID of the local header's padding extra field (Android's zipalign uses the same).
ALIGN = 64
_PAD_ID = 0xD935
_ARRAYS = {"t": (1, np.float64), "run": (2, np.float64), "agent": (3, np.float64), "leader": (1, np.int64),
           "mode": (2, np.int64), "violations": (1, np.int64), "events": (1, np.uint8), "event_at": (1, np.int64),
           "meta": (1, np.uint8)}


#: Elements `round6` works on at a time: its temporaries (8 bytes each) stay in malloc's reused
#: heap, while fresh arrays of a whole block would be new pages, which cost a VM more to touch
#: (~1 ms per MB) than the arithmetic on them.
ROUND_CHUNK = 8192


def round6(values: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """`round(x, 6)` of every element, exactly (the float the JSON text of round(x, 6) reads back as),
    into `out` when given (an array of the same shape, e.g. a column block of a bigger one).

    n = rint(x·10⁶) is the right integer unless x·10⁶ lies within its rounding error of a
    half-integer, i.e. unless |x·10⁶ − n| (exact: n is the nearest integer) is that close to ½;
    then n/10⁶ is the correctly rounded quotient, i.e. the float nearest to the 6-decimal number.
    The few elements near a tie (and |x| ≥ 10⁹, NaN, inf) take Python's round. Rows are taken
    about ROUND_CHUNK elements at a time, through temporaries reused from chunk to chunk.
    """
    a = np.asarray(values, dtype=np.float64)
    if out is None:
        out = np.empty(a.shape)
    if a.ndim == 0:
        out[()] = round(float(a), 6)
        return out
    step = max(1, ROUND_CHUNK // max(1, math.prod(a.shape[1:])))
    shape = (min(step, len(a)), *a.shape[1:])
    scaled, d, risky = np.empty(shape), np.empty(shape), np.empty(shape, dtype=bool)
    with np.errstate(over="ignore", invalid="ignore"):
        for lo in range(0, len(a), step):
            x, n = a[lo:lo + step], out[lo:lo + step]
            s, e, r = scaled[:len(x)], d[:len(x)], risky[:len(x)]
            np.multiply(x, 1e6, out=s)
            np.rint(s, out=n)
            np.subtract(s, n, out=e)
            np.abs(e, out=e)
            e -= 0.5
            np.abs(e, out=e)                                  # distance of x·10⁶ from a half-integer
            np.abs(s, out=s)
            s *= 2.3e-16
            s += 1e-300                                       # the product's rounding error, bounded
            np.less_equal(e, s, out=r)
            np.abs(x, out=s)
            if not s.max() < 1e9:                             # NaN propagates: max is NaN, not < 1e9
                r |= ~(s < 1e9)
            n /= 1e6
            if r.any():
                idx = np.nonzero(r)
                n[idx] = [round(float(v), 6) for v in x[idx]]
    return out


class ColumnBuffer:
    """Samples gathered in memory as the writer receives them, in chunks of arrays: each row the
    floats of RUN/AGENT fields in the table's order (`t`, agent 0's, agent 1's, the run's) with
    its leader, modes and violation count. Rows given as records (`add`) are kept as they are
    (JSON writes repr); the simulator's encoder hands blocks (`add_block`), rounded as written,
    whose constant F_d is put in when the columns are made (one copy of each value in all)."""

    __slots__ = ("_chunks", "_pending", "agents", "n")

    def __init__(self, agents: tuple[str, ...]) -> None:
        self.agents = agents
        #: (floats, codes, F_d): F_d None when the floats hold its column, else the block's value
        self._chunks: list[tuple[np.ndarray, np.ndarray, float | None]] = []
        self._pending: list[tuple[Any, ...]] = []
        self.n = 0

    def add(self, row: tuple[Any, ...]) -> None:
        """One sample: (floats..., leader index, mode code 0, mode code 1, violations)."""
        self._pending.append(row)
        self.n += 1
        if len(self._pending) >= CHUNK:
            self._flush()

    def add_block(self, floats: np.ndarray, f_d: float, codes: np.ndarray) -> None:
        """Samples the simulator's encoder wrote: their floats without F_d (n, width - 1), rounded
        here to 6 decimals (into a fresh array: the caller may reuse its own), the run's F_d (kept as
        given: its JSON text is written) and codes (n, 4), kept as given."""
        if self._pending:
            self._flush()
        self._chunks.append((round6(floats), codes, f_d))
        self.n += len(floats)

    def _flush(self) -> None:
        rows = np.array(self._pending, dtype=np.float64)
        self._chunks.append((rows[:, :-4], rows[:, -4:].astype(np.int64), None))
        self._pending.clear()

    def columns(self) -> tuple[Columns, np.ndarray]:
        """The samples as `Columns` and each one's violation count: every chunk copied once, straight
        into the columns' own (column-major) arrays."""
        if self._pending:
            self._flush()
        m, k = len(self.agents), len(AGENT_FIELDS)
        n, split, at = self.n, 1 + m * k, RUN_FIELDS.index("F_d")
        t, leader, violations = np.empty(n), np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
        mode = np.empty((n, m), dtype=np.int64, order="F")
        run = np.empty((n, len(RUN_FIELDS)), order="F")
        agent = np.empty((n, m, k), order="F")
        lo = 0
        for floats, codes, f_d in self._chunks:
            hi = lo + len(floats)
            t[lo:hi], agent[lo:hi] = floats[:, 0], floats[:, 1:split].reshape(-1, m, k)
            if f_d is None:
                run[lo:hi] = floats[:, split:]
            else:
                run[lo:hi, :at], run[lo:hi, at], run[lo:hi, at + 1:] = floats[:, split:split + at], f_d, \
                    floats[:, split + at:]
            leader[lo:hi], mode[lo:hi], violations[lo:hi] = codes[:, 0], codes[:, 1:1 + m], codes[:, 3]
            lo = hi
        return Columns(self.agents, t, leader, mode, run, agent), violations


@dataclass(frozen=True, slots=True)
class Columns:
    """All samples as numpy arrays (row i = sample i), for vectorised checks and plots.

    `leader[i]` and `mode[i, a]` are indices into `agents` and `MODES` (-1: absent or unknown);
    a JSON null in a numeric field reads as NaN. `run`, `agent` and `mode` are held column-major
    (Fortran order; made so when given otherwise): each field's column is contiguous, which the
    vectorised checks read field by field (a row-major column strides over whole rows).
    """

    agents: tuple[str, ...]
    t: np.ndarray
    leader: np.ndarray
    mode: np.ndarray
    run: np.ndarray
    agent: np.ndarray

    def __post_init__(self) -> None:
        for name in ("mode", "run", "agent"):
            a = getattr(self, name)
            if not a.flags.f_contiguous:
                object.__setattr__(self, name, np.asfortranarray(a))

    def __len__(self) -> int:
        return len(self.t)

    def value(self, name: str) -> np.ndarray:
        """A run-level column (one of RUN_FIELDS), shape (n,)."""
        return self.run[:, RUN_FIELDS.index(name)]

    def per_agent(self, name: str) -> np.ndarray:
        """A per-agent column (one of AGENT_FIELDS), shape (n, len(agents))."""
        return self.agent[:, :, AGENT_FIELDS.index(name)]

    def of(self, name: str, agent: str) -> np.ndarray:
        """One agent's column of a per-agent field, shape (n,)."""
        return self.agent[:, self.agents.index(agent), AGENT_FIELDS.index(name)]


@dataclass(frozen=True, slots=True, eq=False)
class Stored:
    """A trace as stored: header record, sample columns with each sample's violation count, event
    records (compact JSON) with how many samples come before each, end record. What the columnar
    file holds and what `ltlcraft convert` moves between formats."""

    header: Mapping[str, Any]
    columns: Columns
    violations: np.ndarray
    events: tuple[str, ...]
    event_at: np.ndarray
    end: Mapping[str, Any]


def write_npz(fh: IO[bytes], stored: Stored) -> None:
    """Write `stored` as an uncompressed .npz to an open, seekable binary file: what
    `numpy.savez` writes, except that each member's array data starts on a multiple of
    `ALIGN` bytes in the file (a padding extra field in its local header, as Android's zipalign
    does) so that the reader can use the file's pages as the arrays, and with a fixed time stamp
    (the same trace gives the same bytes)."""
    c = stored.columns
    meta = {"format": FORMAT, "version": VERSION, "layout": LAYOUT, "agents": list(c.agents),
            "modes": [str(m) for m in MODES], "agent_fields": list(AGENT_FIELDS), "run_fields": list(RUN_FIELDS),
            "header": stored.header, "end": stored.end}
    text = "".join(line + "\n" for line in stored.events).encode("utf-8")
    members = {"meta": np.frombuffer(json.dumps(meta, separators=(",", ":")).encode("utf-8"), dtype=np.uint8),
               "t": c.t, "run": c.run, "agent": c.agent, "leader": c.leader, "mode": c.mode,
               "violations": stored.violations, "events": np.frombuffer(text, dtype=np.uint8),
               "event_at": stored.event_at}
    with zipfile.ZipFile(fh, "w", zipfile.ZIP_STORED, allowZip64=True) as z:
        for name, array in members.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            # The local header: 30 bytes, the name, this padding field (4 + n bytes), then the
            # 20-byte zip64 field zipfile adds; numpy pads its own header to a multiple of 64.
            unpadded = fh.tell() + 30 + len(info.filename) + 4 + 20
            info.extra = _PAD_ID.to_bytes(2, "little") + ((-unpadded) % ALIGN).to_bytes(2, "little")
            info.extra += bytes((-unpadded) % ALIGN)
            with z.open(info, "w", force_zip64=True) as out:
                np.lib.format.write_array(out, np.asanyarray(array), allow_pickle=False)


def read_npz(p: Path) -> Stored:
    """The stored trace of a .npz file; TraceError names what is wrong (never a NumPy traceback).

    The file is mapped into memory read-only and each stored member whose data is aligned (every
    file `write_npz` writes) becomes an array over the mapped pages: no copy and no fresh memory,
    which on a VM costs more than the bytes' checking (measured ~1 ms per MB first touched). The
    arrays are read-only; they keep the mapping (not the file) open. As with any memory map
    (`numpy.load(mmap_mode=...)`), truncating the file in place while they are in use ends the
    process (SIGBUS); ltlcraft's writers replace files atomically, which is safe."""
    try:
        with p.open("rb") as fh:
            if fh.read(4) != b"PK\x03\x04":
                raise TraceError(f"{p}: not a valid .npz trace (not a zip archive)")
            fh.seek(0)
            mapped = _map(fh)
            with zipfile.ZipFile(fh) as z:
                members = {info.filename.removesuffix(".npy"): info for info in z.infolist()}
                missing = sorted(set(_ARRAYS) - set(members))
                if missing:
                    raise TraceError(f"{p}: not an ltlcraft columnar trace (no member {', '.join(missing)})")
                arrays = {name: _member(fh, mapped, z, members[name]) for name in _ARRAYS}
    except FileNotFoundError:
        raise TraceError(f"{p}: no such trace file") from None
    except IsADirectoryError:
        raise TraceError(f"{p}: is a directory, not a trace file") from None
    except (zipfile.BadZipFile, EOFError, OSError, ValueError) as err:
        raise TraceError(f"{p}: not a valid .npz trace ({err})") from None
    for name, (ndim, dtype) in _ARRAYS.items():
        a = arrays[name]
        if a.ndim != ndim or a.dtype != dtype:
            raise TraceError(f"{p}: member {name!r} is {a.dtype}[{a.ndim}-d], expected {np.dtype(dtype)}[{ndim}-d]")
    try:
        meta = json.loads(arrays["meta"].tobytes().decode("utf-8"))
        events = tuple(arrays["events"].tobytes().decode("utf-8").splitlines())
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise TraceError(f"{p}: member 'meta' or 'events' is not UTF-8 JSON ({err})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT or meta.get("layout") != LAYOUT:
        raise TraceError(f"{p}: not an ltlcraft columnar trace (meta format {_get(meta, 'format')!r})")
    if meta.get("version") != VERSION:
        raise TraceError(f"{p}: unsupported trace version {meta.get('version')!r} (this ltlcraft reads {VERSION})")
    if (meta.get("modes"), meta.get("agent_fields"), meta.get("run_fields")) != (
            [str(m) for m in MODES], list(AGENT_FIELDS), list(RUN_FIELDS)):
        raise TraceError(f"{p}: the columns' layout (modes, fields) is not this ltlcraft's")
    agents = meta.get("agents")
    header, end = meta.get("header"), meta.get("end")
    if not (isinstance(agents, list) and all(isinstance(a, str) for a in agents) and isinstance(header, dict)
            and isinstance(end, dict)):
        raise TraceError(f"{p}: meta lacks the agents list, the header or the end record")
    n, m = len(arrays["t"]), len(agents)
    shapes = {"run": (n, len(RUN_FIELDS)), "agent": (n, m, len(AGENT_FIELDS)), "leader": (n,), "mode": (n, m),
              "violations": (n,), "event_at": (len(events),)}
    for name, shape in shapes.items():
        if arrays[name].shape != shape:
            raise TraceError(f"{p}: member {name!r} has shape {arrays[name].shape}, expected {shape}")
    at = arrays["event_at"]
    if at.size and (at.min() < 0 or at.max() > n or (np.diff(at) < 0).any()):
        raise TraceError(f"{p}: member 'event_at' is not a non-decreasing list of sample positions")
    columns = Columns(tuple(agents), arrays["t"], arrays["leader"], arrays["mode"], arrays["run"], arrays["agent"])
    return Stored(header, columns, arrays["violations"], events, at, end)


def _map(fh: io.BufferedReader) -> memoryview | None:
    """The whole file mapped read-only (its pages faulted in at once where the system can), or
    None where it cannot be mapped (an empty file, a pipe)."""
    try:
        populate = getattr(mmap, "MAP_POPULATE", 0)
        if hasattr(mmap, "MAP_SHARED"):
            whole = mmap.mmap(fh.fileno(), 0, flags=mmap.MAP_SHARED | populate, prot=mmap.PROT_READ)
        else:   # (Windows)
            whole = mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ)
    except (OSError, ValueError):
        return None
    return memoryview(whole)


def _member(fh: io.BufferedReader, mapped: memoryview | None, z: zipfile.ZipFile, info: zipfile.ZipInfo) -> np.ndarray:
    """One .npy member of the archive. A stored (uncompressed) one is the mapped bytes
    themselves when its data is aligned for its type, else read by one `readinto` into its
    array; its CRC-32 checked as zipfile would (ValueError, BadZipFile on a bad one). A
    compressed one through zipfile and `np.load`."""
    if info.compress_type != zipfile.ZIP_STORED:
        with z.open(info) as member:
            return np.lib.format.read_array(member, allow_pickle=False)
    fh.seek(info.header_offset)
    local = fh.read(30)
    if len(local) != 30 or local[:4] != b"PK\x03\x04":
        raise zipfile.BadZipFile(f"bad local header of {info.filename}")
    fh.seek(info.header_offset + 30 + int.from_bytes(local[26:28], "little") + int.from_bytes(local[28:30], "little"))
    begin = fh.tell()
    version = np.lib.format.read_magic(fh)
    if version == (1, 0):
        shape, fortran, dtype = np.lib.format.read_array_header_1_0(fh)
    elif version == (2, 0):
        shape, fortran, dtype = np.lib.format.read_array_header_2_0(fh)
    else:
        raise ValueError(f"member {info.filename}: .npy format version {version} is not read")
    if dtype.hasobject:
        raise ValueError(f"member {info.filename} holds Python objects")
    data = fh.tell()
    size = math.prod(shape) * dtype.itemsize
    if data - begin + size != info.file_size or (mapped is not None and data + size > len(mapped)):
        raise zipfile.BadZipFile(f"member {info.filename} is cut short")
    order: Literal["C", "F"] = "F" if fortran else "C"
    if mapped is not None and size and data % dtype.alignment == 0:
        if zlib.crc32(mapped[begin:data + size]) != info.CRC:
            raise zipfile.BadZipFile(f"bad CRC-32 for member {info.filename}")
        return np.frombuffer(mapped, dtype, math.prod(shape), data).reshape(shape, order=order)
    fh.seek(begin)
    crc = zlib.crc32(fh.read(data - begin))
    array = np.empty(shape, dtype=dtype, order=order)
    view = array.reshape(-1, order="A").data.cast("B")   # (a view: the array in memory order)
    if fh.readinto(view) != len(view):
        raise zipfile.BadZipFile(f"member {info.filename} is cut short")
    if zlib.crc32(view, crc) != info.CRC:
        raise zipfile.BadZipFile(f"bad CRC-32 for member {info.filename}")
    return array


def _get(meta: Any, key: str) -> Any:
    return meta.get(key) if isinstance(meta, dict) else None


def codes(values: Sequence[Any], names: Sequence[str]) -> list[int]:
    """Index of each value in `names` (-1: absent, not a string, or unknown)."""
    index = {n: i for i, n in enumerate(names)}
    return [index.get(v, -1) if isinstance(v, str) else -1 for v in values]
