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
    0: "1d55cecbe8d3c56236c3da42e3a319fe1aeb730e29564362c88fa6062a80ec55",
    1: "3f6cffddfa7ab722125bbdc6b06fd72dd9c726418e4d7b55937846b75c6dc2d4",
    2: "07ef7e44a0a45da1d510c0d7f22f7a0cadc714a5e1cb2f593e2eb6ad94c91eb5",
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
