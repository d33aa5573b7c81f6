"""The columnar trace (.npz), `ltlcraft convert`, the writer's in-memory columns and the fast JSON
Lines reader: each gives exactly what the exact JSON path gives."""
from __future__ import annotations

import hashlib
import json
import math
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ltlcraft.cli import main
from ltlcraft.errors import TraceError
from ltlcraft.mission.spec import load_mission
from ltlcraft.trace import AGENT_LAYOUT, RUN_LAYOUT, SampleEncoder, TraceHeader, TraceWriter, read_trace
from ltlcraft.trace.columnar import round6
from ltlcraft.trace.convert import convert
from ltlcraft.trace.read import read_exact, read_jsonl
from ltlcraft.vocab import Mode

MISSION = load_mission(Path(__file__).parents[1] / "specs" / "paper.yaml")
N_FLOATS = 1 + 2 * sum(how == "num" for _, how in AGENT_LAYOUT) + sum(how == "num" for _, how in RUN_LAYOUT)


def digest(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def same_trace(a, b) -> None:
    """Bit for bit the same columns, and the same header, events, end."""
    assert a.columns.agents == b.columns.agents
    for name in ("t", "leader", "mode", "run", "agent"):
        x, y = getattr(a.columns, name), getattr(b.columns, name)
        assert x.dtype == y.dtype and x.shape == y.shape, name
        assert (x.view(np.int64) == y.view(np.int64)).all() if x.dtype == float else (x == y).all(), name
    assert (a.header, a.events, a.end) == (b.header, b.events, b.end)


finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


@given(st.lists(st.one_of(finite, st.floats(-1e3, 1e3), st.integers(-10**9, 10**9).map(lambda k: k / 2e6),
                          st.integers(-10**6, 10**6).map(lambda k: (k + 0.5) / 1e6)), min_size=1, max_size=50))
def test_round6_is_pythons_round(values) -> None:
    got = round6(np.array(values, dtype=float))
    want = np.array([round(v, 6) for v in values])
    assert (got.view(np.int64) == want.view(np.int64)).all()


def test_round6_into_a_column_block_of_a_bigger_array() -> None:
    rng = np.random.default_rng(3)
    values = np.concatenate([rng.normal(0, 50, (200, 5)), (rng.integers(-10**6, 10**6, (200, 2)) + 0.5) / 1e6,
                             np.full((200, 1), 2e9)], axis=1)
    values[0, 0], values[1, 1], values[2, 2] = math.nan, math.inf, -0.0
    out = np.full((200, 12), 7.0)
    got = round6(values, out=out[:, 2:10])
    assert got.base is out or got.base is out.base
    want = np.array([[round(float(v), 6) for v in row] for row in values])
    assert (out[:, 2:10].view(np.int64) == want.view(np.int64)).all()
    assert (out[:, :2] == 7.0).all() and (out[:, 10:] == 7.0).all()
    assert round6(np.empty((0, 8))).shape == (0, 8)
    assert round6(np.float64(0.1234565)).item() == round(0.1234565, 6)


@settings(max_examples=40, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(rows=st.lists(st.tuples(*[st.one_of(finite, st.floats(-10, 10))] * N_FLOATS), min_size=1, max_size=30),
       modes=st.tuples(st.sampled_from(list(Mode)), st.sampled_from(list(Mode))), leader=st.integers(0, 1),
       suffix=st.sampled_from([".jsonl", ".npz"]))
def test_writer_memory_is_what_reading_the_file_gives(tmp_path: Path, rows, modes, leader, suffix) -> None:
    path = tmp_path / f"t{suffix}"
    if path.exists():
        path.unlink()
    with TraceWriter(path, TraceHeader(MISSION, {}, 0, 0.001, 100.0, "test"), keep=True) as w:
        enc = SampleEncoder(w, ("A", "G"), 5.0)
        for k, values in enumerate(rows):
            enc.sample(tuple(values), leader, *modes, k)
            if k == 2:
                enc.event(values[0], "provide", "A", {"region": "P1", "service": "pA1"})
        enc.flush()
        w.close("duration")
    same_trace(w.trace(), read_trace(path))


def test_a_writer_with_no_path_keeps_the_trace_and_writes_nothing(tmp_path: Path, monkeypatch) -> None:
    """What a sweep's unkept runs use: the trace a .npz writer would give, and no file anywhere."""
    monkeypatch.chdir(tmp_path)
    rows = [tuple(float(k * N_FLOATS + i) / 7 for i in range(N_FLOATS)) for k in range(5)]

    def write(path: Path | None):
        with TraceWriter(path, TraceHeader(MISSION, {}, 0, 0.001, 100.0, "test")) as w:
            enc = SampleEncoder(w, ("A", "G"), 5.0)
            for k, values in enumerate(rows):
                enc.sample(values, 0, Mode.LEAD, Mode.FOLLOW, k)
                if k == 2:
                    enc.event(values[0], "provide", "A", {"region": "P1", "service": "pA1"})
            enc.flush()
            w.close("duration")
        return w.trace()

    kept = write(None)
    assert list(tmp_path.iterdir()) == []
    assert str(kept.path) == "<memory>"
    same_trace(kept, write(tmp_path / "t.npz"))
    assert [p.name for p in tmp_path.iterdir()] == ["t.npz"]


def test_a_run_with_no_trace_file_must_keep_its_trace() -> None:
    from ltlcraft.sim.backend import RunOptions

    with pytest.raises(ValueError, match="keep"):
        RunOptions(out=None)
    assert RunOptions(out=None, keep=True).out is None


def test_convert_round_trips_byte_for_byte(physical_trace_path: Path, tmp_path: Path, capsys) -> None:
    npz, back, gz = tmp_path / "t.npz", tmp_path / "t.jsonl", tmp_path / "t.jsonl.gz"
    assert main(["convert", str(physical_trace_path), str(npz)]) == 0
    assert main(["convert", str(npz), str(gz)]) == 0
    assert main(["convert", str(gz), str(back)]) == 0
    assert digest(back) == digest(physical_trace_path)
    same_trace(read_trace(npz), read_trace(physical_trace_path))
    assert npz.stat().st_size < physical_trace_path.stat().st_size
    assert f"{physical_trace_path} -> {npz}" in capsys.readouterr().out


def test_a_gzip_trace_has_the_same_bytes_whenever_it_is_written(physical_trace_path: Path, tmp_path: Path,
                                                               monkeypatch) -> None:
    import time

    convert(physical_trace_path, tmp_path / "a.jsonl.gz")
    later = time.time() + 86400.0
    monkeypatch.setattr(time, "time", lambda: later)
    convert(physical_trace_path, tmp_path / "b" / "a.jsonl.gz")
    assert digest(tmp_path / "a.jsonl.gz") == digest(tmp_path / "b" / "a.jsonl.gz")


def test_run_writes_the_columnar_trace(tmp_path: Path, capsys) -> None:
    spec = Path(__file__).parents[1] / "specs" / "paper.yaml"
    main(["run", str(spec), "-o", str(tmp_path), "--duration", "5", "--no-report", "--trace-format", "npz"])
    out = capsys.readouterr().out
    assert [p.name for p in sorted(tmp_path.iterdir())] == ["plan.json", "trace.npz"]
    convert(tmp_path / "trace.npz", tmp_path / "trace.jsonl")
    same_trace(read_trace(tmp_path / "trace.npz"), read_exact(tmp_path / "trace.jsonl"))
    main(["verify", str(tmp_path / "trace.npz")])
    assert capsys.readouterr().out.splitlines()[-1].split(":")[0] in out.splitlines()[-1]


def data_offset(path: Path, info: zipfile.ZipInfo) -> int:
    """Where a stored member's array data starts in the file (after the local and .npy headers)."""
    raw = path.read_bytes()
    at = info.header_offset
    begin = at + 30 + int.from_bytes(raw[at + 26:at + 28], "little") + int.from_bytes(raw[at + 28:at + 30], "little")
    size = 10 + int.from_bytes(raw[begin + 8:begin + 10], "little") if raw[begin + 6] == 1 else \
        12 + int.from_bytes(raw[begin + 8:begin + 12], "little")
    return begin + size


def test_members_are_aligned_and_read_in_place(physical_trace_path: Path, tmp_path: Path) -> None:
    """The writer aligns each member's data to 64 bytes; the reader then uses the file's pages
    (read-only arrays that own no memory) and gives what numpy's own reader gives."""
    npz = convert(physical_trace_path, tmp_path / "t.npz")
    with zipfile.ZipFile(npz) as z:
        assert all(data_offset(npz, info) % 64 == 0 for info in z.infolist())
    trace = read_trace(npz)
    with np.load(npz) as z:
        for name in ("t", "leader", "mode", "run", "agent"):
            mine = getattr(trace.columns, name)
            assert not mine.flags.writeable and not mine.flags.owndata, name
            assert np.array_equal(mine, z[name]), name


def test_an_unaligned_file_reads_the_same(physical_trace_path: Path, tmp_path: Path) -> None:
    """A file numpy.savez wrote (members wherever they fall) reads as the aligned one does."""
    aligned = convert(physical_trace_path, tmp_path / "t.npz")
    with np.load(aligned) as z:
        arrays = {k: z[k] for k in z.files}
    np.savez(tmp_path / "u.npz", **arrays)
    with zipfile.ZipFile(tmp_path / "u.npz") as z:
        assert any(data_offset(tmp_path / "u.npz", info) % 8 for info in z.infolist())
    same_trace(read_trace(tmp_path / "u.npz"), read_trace(aligned))


@pytest.mark.parametrize("member", ["agent", "t"])
def test_a_changed_byte_of_a_mapped_member_is_a_crc_error(physical_trace_path: Path, tmp_path: Path, member) -> None:
    npz = convert(physical_trace_path, tmp_path / "t.npz")
    with zipfile.ZipFile(npz) as z:
        at = data_offset(npz, z.getinfo(f"{member}.npy")) + 100
    raw = bytearray(npz.read_bytes())
    raw[at] ^= 0x01
    npz.write_bytes(bytes(raw))
    with pytest.raises(TraceError, match=f"bad CRC-32 for member {member}.npy"):
        read_trace(npz)


def corrupt_member(src: Path, dst: Path, member: str, array: np.ndarray) -> Path:
    with np.load(src) as z:
        arrays = {k: z[k] for k in z.files}
    arrays[member] = array
    np.savez(dst, **arrays)
    return dst


@pytest.mark.parametrize(("make", "fragment"), [
    (lambda src, dst: dst.write_bytes(b"not a zip"), "not a valid .npz trace (not a zip archive)"),
    (lambda src, dst: dst.write_bytes(src.read_bytes()[:1000]), "not a valid .npz trace"),
    (lambda src, dst: corrupt_member(src, dst, "run", np.zeros((3, 2))), "member 'run' has shape (3, 2)"),
    (lambda src, dst: corrupt_member(src, dst, "leader", np.zeros(3)), "member 'leader' is float64"),
    (lambda src, dst: corrupt_member(src, dst, "meta", np.frombuffer(b"{}", np.uint8)),
     "not an ltlcraft columnar trace"),
])
def test_bad_columnar_files_are_trace_errors(physical_trace_path: Path, tmp_path: Path, make, fragment) -> None:
    src = convert(physical_trace_path, tmp_path / "good.npz")
    bad = tmp_path / "bad.npz"
    make(src, bad)
    with pytest.raises(TraceError) as err:
        read_trace(bad)
    assert fragment in str(err.value)


def test_a_member_missing_is_named(physical_trace_path: Path, tmp_path: Path) -> None:
    src = convert(physical_trace_path, tmp_path / "good.npz")
    bad = tmp_path / "bad.npz"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(bad, "w") as zout:
        for item in zin.infolist():
            if item.filename != "events.npy":
                zout.writestr(item, zin.read(item.filename))
    with pytest.raises(TraceError, match="no member events"):
        read_trace(bad)


@pytest.mark.parametrize(("dst", "fragment"), [
    ("t.csv", "unknown trace format; name the file with one of .jsonl, .jsonl.gz, .npz"),
    ("SAME", "refusing to overwrite the input file"),
])
def test_convert_refuses_bad_outputs(physical_trace_path: Path, tmp_path: Path, capsys, dst: str, fragment) -> None:
    target = str(physical_trace_path) if dst == "SAME" else str(tmp_path / dst)
    assert main(["convert", str(physical_trace_path), target]) == 2
    assert fragment in capsys.readouterr().err and not (tmp_path / dst).exists()


# -- the fast JSON Lines reader equals the exact one, or falls back ---------------------------------------

@pytest.fixture(scope="module")
def small_lines(physical_trace_path: Path) -> list[str]:
    """The first 150 samples (and their events) of the physical trace, end record recounted."""
    lines = physical_trace_path.read_text().splitlines(keepends=True)
    body, n = [], 0
    for line in lines[1:-1]:
        n += '"agents"' in line
        if n > 150:
            break
        body.append(line)
    end = {"end": True, "reason": "duration", "samples": sum('"agents"' in x for x in body),
           "events": sum('"event"' in x for x in body)}
    return [lines[0], *body, json.dumps(end) + "\n"]


def outcome(read, path: Path):
    try:
        return read(path)
    except TraceError as err:
        return str(err)


FORMS = ["0", "-0", "1", "-12", "0.5", "-0.0", "1e-05", "1E+2", "2.5e3", "01", "1.", ".5",
                                "-.5", "+1", "1e", "NaN", "Infinity", "null", "true", '"1"', "1.5.3", "1-2",
                                "123456789012345678", "1e400", "7.000001", "-3.141593", "  2",
                                # the fast reader's 16-byte window and 15-digit bound, either side
                                "1234567890.12345", "-123456.12345678", "99999999.99999999", "12345678.9",
                                "0.000001", "-9.87654321012345", "100000000000000", "-0.10", "5e-324", "1.0e+0",
                                # a sign outside the window (it is read without it), stray signs
                                "-1234567890.12345", "-0.00000000000001", "-1234567890123456", "--1", "-", "1-"]
NUMBER_FORMS = st.sampled_from(FORMS)


def fast_equals_exact(lines: list[str], tmp_path: Path) -> None:
    """The trace of `lines` read fast and exactly: the same trace, or the same error."""
    path = tmp_path / "t.jsonl"
    path.write_text("".join(lines))
    fast, exact = outcome(read_jsonl, path), outcome(read_exact, path)
    if isinstance(exact, str):
        assert fast == exact
    else:
        same_trace(fast, exact)
EDITS = st.lists(st.tuples(st.integers(1, 10**6), st.sampled_from(["number", "space", "key", "mode", "escape",
                                                                       "swap", "crlf", "blank", "leader"]),
                           NUMBER_FORMS, st.integers(0, 40)), max_size=3)


@settings(max_examples=60, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(edits=EDITS)
def test_fast_reader_equals_the_exact_one(small_lines: list[str], tmp_path: Path, edits) -> None:
    lines = list(small_lines)
    for at, kind, form, k in edits:
        i = 1 + at % (len(lines) - 2)
        line = lines[i]
        if kind == "number":
            colons = [j for j, ch in enumerate(line) if ch == ":"]
            j = colons[k % len(colons)] + 1
            end = min((p for p in (line.find(",", j), line.find("}", j)) if p >= 0), default=j)
            line = line[:j] + form + line[end:]
        elif kind == "space":
            line = line.replace(",", ", ", 1)
        elif kind == "key":
            line = line.replace('"x":', '"y":', 1) if k % 2 else line.replace('"theta":', '"thetb":', 1)
        elif kind == "mode":
            line = line.replace('"follow"', '"zigzag"' if k % 2 else '"lead"', 1)
        elif kind == "leader":
            line = line.replace('"leader":"A"', '"leader":"G"' if k % 2 else '"leader":"Z"', 1)
        elif kind == "escape":
            line = line.replace('"lead"', '"\\u006cead"', 1)
        elif kind == "swap":
            lines[i], lines[i + 1] = lines[i + 1], lines[i]
            continue
        elif kind == "crlf":
            line = line.replace("\n", "\r\n")
        else:
            lines.insert(i, "\n")
            continue
        lines[i] = line
    fast_equals_exact(lines, tmp_path)


def test_fast_reader_reads_a_real_trace_as_the_exact_one(physical_trace_path: Path, tmp_path: Path) -> None:
    from ltlcraft.trace.fastjson import read_fast

    assert read_fast(physical_trace_path) is not None   # the writer's layout takes the fast path
    same_trace(read_jsonl(physical_trace_path), read_exact(physical_trace_path))
    gz = convert(physical_trace_path, tmp_path / "t.jsonl.gz")
    same_trace(read_jsonl(gz), read_exact(physical_trace_path))
    assert math.isfinite(read_jsonl(gz).columns.t[-1])


@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("slot", [0, 5, 30])   # the colon before t, agent A's theta, phi_f
def test_fast_reader_equals_the_exact_one_on_every_number_form(small_lines: list[str], tmp_path: Path, form: str,
                                                              slot: int) -> None:
    lines = list(small_lines)
    i = next(k for k, line in enumerate(lines) if '"agents"' in line) + 2
    colons = [j for j, ch in enumerate(lines[i]) if ch == ":"]
    j = colons[slot] + 1
    end = min(p for p in (lines[i].find(",", j), lines[i].find("}", j)) if p >= 0)
    lines[i] = lines[i][:j] + form + lines[i][end:]
    fast_equals_exact(lines, tmp_path)
