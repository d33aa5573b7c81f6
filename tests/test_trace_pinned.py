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
# and for issue 13: the header records the verifier's tolerances (samples and events unchanged);
# and for issue 14 (combined run 571): the leader's force guard brakes for where its F is going
# (own dF/dt), a behaviour change (the leader's speed differs where F moves towards a funnel edge).
DIGESTS = {
    0: "9c4e2e0d12fc402ae8484f2fc2f0d735d687151003b9998907b67e87fa0d975d",
    1: "10f8332af1310b10769e538f1b5d5de572894695810d1b3cd8c8d26470dd15af",
    2: "7a80dba8fef201b63b11f0349ac84cda8c8846684a6298a70e871f549c902b21",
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
