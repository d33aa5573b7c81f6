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
# Re-pinned for issue 12 (physics): actuators, the joint-aware leader, u_cmd/r_cmd, robot limits;
# and for issue 13: the header records the verifier's tolerances (samples and events unchanged).
DIGESTS = {
    0: "6fc5f6428e7ad18cbaef76d714dedead11d4dcd2251f7839cbb342dcdc345ae6",
    1: "ef4e4651340c6ad5ad205e8bf953ae83bac99ec65367ec7ef38ad9448460b461",
    2: "50c095b137523fdf45a764b4d71020c6db9088e30a8c73dfb47e3786b889293e",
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
