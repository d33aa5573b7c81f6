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
DIGESTS = {
    0: "d8331dad073779d5b3efc13494845b5ab564c4f7f85b334aea9eaebd18e24eb1",
    1: "f96b4b865dcae22a2da213e062ae9ae4eac74c3a1677f37f156d16e3395b9c2e",
    2: "b8713d596a14bf1b2e35034d422362a3933a17825df5ad3afd1651791a27c089",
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
