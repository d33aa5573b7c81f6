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
# (own dF/dt), a behaviour change (the leader's speed differs where F moves towards a funnel edge);
# and for issue 14 (two leaders): the last leader claims TIE_OFFSET = 0.6 of a slot late, not 0.5.
DIGESTS = {
    0: "d4371297fee97979f87f4705d424a3456075af98024592e4f569481190261aed",
    1: "1d0757e8f73741a97f17490d3a13f5f4d6d9bfb8e40c16615071cb15a0f04b3a",
    2: "69caf40ecad4ea6917b018d49fb1a45552490a414fc5d62ab172b0fd26e4bef4",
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
