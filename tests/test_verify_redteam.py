"""The holes an adversarial review found in `ltlcraft verify` (issue 13), each closed: a tampered
copy of a real `ltlcraft run` trace that the verifier certified before must now fail for the
right reason (or be refused as bad input), and the untampered trace must still pass."""
from __future__ import annotations

from pathlib import Path

from test_verify_tamper import SPEC, Records, check_line, provides, records, tamper, verify

from ltlcraft.mission.spec import load_mission
from ltlcraft.verify import verify_trace


def samples(recs: Records) -> list[dict]:
    return [r for r in recs if "agents" in r]


def failed(path: Path, *, spec: bool = True) -> dict[tuple[str, str | None], object]:
    """The failing checks of verifying `path` (against the paper spec unless `spec` is False)."""
    result = verify_trace(path, load_mission(SPEC) if spec else None, min_cycles=1)
    return {(c.name, c.agent): c for c in result.checks if c.ok is False}


# -- F1: events outside the samples' span ---------------------------------------------------------------

def test_provides_before_the_first_or_after_the_last_sample_are_invalid(trace: Path, tmp_path: Path,
                                                                       capsys) -> None:
    recs = records(trace)
    a_event = recs[provides(recs, "A")[0]]
    g_event = recs[provides(recs, "G")[0]]
    t_last = samples(recs)[-1]["t"]
    before = {**a_event, "t": -1000.0}
    after = {**g_event, "t": t_last + 100.0}

    def pad(rs: Records) -> None:
        rs.insert(1, before)
        rs.insert(len(rs) - 1, after)

    bad = tamper(trace, tmp_path / "t.jsonl", pad)
    fails = failed(bad)
    assert "-1000.000 s lies outside the samples" in fails[("validity", "A")].detail
    assert f"{t_last + 100.0:.3f} s lies outside the samples" in fails[("validity", "G")].detail
    code, out = verify(capsys, str(bad), "--strict", "--min-cycles", "1", "--spec", str(SPEC))
    assert code == 1 and "FAIL" in check_line(out, "validity", "A")

