"""The same spec and seed give the same trace, byte for byte: digests of `ltlcraft run specs/paper.yaml
--cycles 1` for seeds 0-2, pinned. A refactor that changes one byte of a trace (a field's order, a
float's text, the header) fails here; a deliberate format change updates the digests with a reason."""
from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

from ltlcraft.cli import main

ROOT = Path(__file__).resolve().parents[1]
# sha256 of trace.jsonl; the header records the spec path as given, so the run uses the relative
# "specs/paper.yaml" from the repository root (the digest does not depend on where the clone is).
# Re-pinned for issue 12 (physics): actuators, the joint-aware leader, u_cmd/r_cmd, robot limits.
DIGESTS = {
    0: "20b9574b747762b38c85b101f0015a7f5853c363781185263724d7ac323a09ed",
    1: "98962d6f1fd2ceb9a61b92348557799714cc71a234f0621d5e1f998a16dd425b",
    2: "846201b98c1e32f9d17e41e1b6f23c6c4de51e4ffd4e6ff6b64cbfdb4ab55087",
}


@pytest.mark.slow
@pytest.mark.parametrize("seed", sorted(DIGESTS))
def test_paper_trace_is_byte_identical(seed: int, tmp_path, monkeypatch, capsys) -> None:
    monkeypatch.chdir(ROOT)
    out = tmp_path / "run"
    assert main(["run", "specs/paper.yaml", "--seed", str(seed), "--cycles", "1", "--out", str(out),
                 "--no-report"]) == 0
    capsys.readouterr()
    assert hashlib.sha256((out / "trace.jsonl").read_bytes()).hexdigest() == DIGESTS[seed]
