"""A run among obstacles, end to end: the leader drives over the wall through the roadmap's
via-points, the verifier's obstacle check passes on the real trace and fails on one tampered to
drive through the wall."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from worlds import WALL_RUN

from ltlcraft.cli import main
from ltlcraft.geometry import Shapes
from ltlcraft.mission.spec import load_mission
from ltlcraft.verify import verify_trace
from ltlcraft.vocab import CheckName


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """One run of the wall mission, one suffix cycle per agent."""
    out = tmp_path_factory.mktemp("wall")
    spec = out / "wall.yaml"
    spec.write_text(WALL_RUN, encoding="utf-8")
    assert main(["run", str(spec), "-o", str(out / "run"), "--cycles", "1", "--duration", "600", "--no-report"]) == 0
    return spec, out / "run" / "trace.jsonl"


def samples(path: Path) -> list[dict]:
    return [r for r in map(json.loads, path.read_text().splitlines()) if "agents" in r]


@pytest.mark.slow
def test_the_pair_goes_round_the_wall_and_never_touches_it(run: tuple[Path, Path]) -> None:
    spec, trace = run
    mission = load_mission(spec)
    rows = samples(trace)
    xy = {a: np.array([[r["agents"][a]["x"], r["agents"][a]["y"]] for r in rows]) for a in ("A", "G")}
    # both sides of the wall were visited, and every crossing of its line x = 3 was above its top
    crossing = np.flatnonzero(np.diff(np.sign(xy["A"][:, 0] - 3.0)) != 0)
    assert len(crossing) and (xy["A"][crossing, 1] > 2.2).all()
    shapes = Shapes.of_obstacles(mission.obstacles)
    for a in ("A", "G"):
        assert (shapes.clearance(xy[a][:, 0], xy[a][:, 1]) >= mission.agent(a).robot.radius).all()
    assert (shapes.segment_clearance(xy["A"], xy["G"]) > 0).all()
    result = verify_trace(trace, mission, min_cycles=1)
    named = [c for c in result.checks if c.name == CheckName.OBSTACLES]
    assert len(named) == 3 and all(c.ok for c in named)
    assert all(c.ok is not False for c in result.checks), [c for c in result.checks if c.ok is False]


@pytest.mark.slow
def test_a_trace_tampered_to_drive_through_the_wall_fails_verify(run: tuple[Path, Path], tmp_path: Path,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    spec, trace = run
    lines = trace.read_text().splitlines()
    rows = [i for i, line in enumerate(lines) if '"agents"' in line]
    for i in rows[len(rows) // 2:len(rows) // 2 + 30]:   # 0.3 s of both robots inside the wall
        rec = json.loads(lines[i])
        for a, y in (("A", 1.0), ("G", 1.9)):
            rec["agents"][a]["x"], rec["agents"][a]["y"] = 3.0, y
        lines[i] = json.dumps(rec)
    bad = tmp_path / "through.jsonl"
    bad.write_text("\n".join(lines) + "\n")
    mission = load_mission(spec)
    failed = {(c.name, c.agent) for c in verify_trace(bad, mission, min_cycles=1).checks if c.ok is False}
    assert {(CheckName.OBSTACLES, "A"), (CheckName.OBSTACLES, "G"), (CheckName.OBSTACLES, None)} <= failed
    assert main(["verify", str(bad), "--spec", str(spec), "--min-cycles", "1"]) == 1
    out = capsys.readouterr()
    assert "obstacles" in out.out + out.err and "Traceback" not in out.err
