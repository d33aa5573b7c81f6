"""The compiled co-simulation (`--engine fast`) against the reference loop: the same trace, byte for
byte, and the same outcome, on missions with and without obstacles, several seeds, samples at
100 Hz and at other rates."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from ltlcraft.mission.product import synthesize
from ltlcraft.mission.spec import load_mission
from ltlcraft.cli import main
from ltlcraft.sim.backend import RunOptions, compiled, run
from ltlcraft.sim.fast import jit
from ltlcraft.sim.faults import parse_fault, resolve
from ltlcraft.sweep.engine import Task, run_task
from ltlcraft.sweep.params import parse_vary, run_seed

numba = pytest.importorskip("numba")

SPECS = Path(__file__).resolve().parents[1] / "specs"


def _both(tmp_path: Path, spec: str, seed: int, duration: float, rate: float | None = None,
          faults: tuple[str, ...] = ()) -> None:
    mission = load_mission(SPECS / f"{spec}.yaml")
    if rate is not None:
        mission = dataclasses.replace(mission, simulation=dataclasses.replace(mission.simulation, sample_rate=rate))
    plans = synthesize(mission)
    g = mission.controllers
    injected = resolve([parse_fault(f) for f in faults], [a.name for a in mission.agents], seed,
                       u_limit=g.uf_max, r_limit=g.rf_max)
    ref = run(mission, plans, RunOptions(tmp_path / "ref.jsonl", seed=seed, duration=duration, engine="python",
                                         faults=injected))
    fast = run(mission, plans, RunOptions(tmp_path / "fast.jsonl", seed=seed, duration=duration, engine="fast",
                                          faults=injected))
    assert fast == ref
    a, b = (tmp_path / "ref.jsonl").read_bytes(), (tmp_path / "fast.jsonl").read_bytes()
    if a != b:
        la, lb = a.splitlines(), b.splitlines()
        first = next(i for i, (x, y) in enumerate(zip(la, lb, strict=False)) if x != y) if la != lb[:len(la)] else len(la)
        pytest.fail(f"traces differ from line {first}:\n{la[first][:400]!r}\n{lb[first][:400]!r}")


@pytest.mark.parametrize(("spec", "seed"), [("paper", 0), ("paper", 3), ("until", 1), ("sequencing", 2)])
def test_fast_trace_is_the_reference(tmp_path: Path, spec: str, seed: int) -> None:
    _both(tmp_path, spec, seed, 60.0)


def test_fast_trace_with_obstacles(tmp_path: Path) -> None:
    _both(tmp_path, "office", 0, 60.0)


def test_fast_trace_other_sample_rate(tmp_path: Path) -> None:
    _both(tmp_path, "paper", 5, 30.0, rate=8.0)


@pytest.mark.parametrize(("seed", "faults"), [
    (0, ("dropout:rate=0.5,length=0.1", "burst:factor=5", "lag:lag=0.05")),
    (1, ("delay:delay=0.02", "saturation:scale=0.5", "bias:force=0.5", "quantise")),
    (2, ("dropout:rate=2,length=0.3", "burst:factor=7")),
])
def test_fast_trace_with_faults(tmp_path: Path, seed: int, faults: tuple[str, ...]) -> None:
    _both(tmp_path, "paper", seed, 80.0, faults=faults)


def test_sweep_records_are_the_same_on_both_engines() -> None:
    """The sweep's own records (outcome, verdicts, protocol figures, failed checks) of runs with
    drawn noise and faults are equal on both engines."""
    mission = load_mission(SPECS / "paper.yaml")
    mission = dataclasses.replace(mission, simulation=dataclasses.replace(mission.simulation, duration=60.0))
    ranges = (parse_vary("simulation.noise.scale=1:3"),)
    faults = (parse_fault("dropout:rate=0.5,length=0.1"), parse_fault("burst:factor=5"))
    for i in range(2):
        ref, fast = (run_task(Task(mission, i, run_seed(4, i), ranges, faults, engine=e)) for e in ("python", "fast"))
        assert fast == ref and ref.outcome != "error"


def test_fast_engine_without_numba_is_bad_input(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
                                                tmp_path: Path) -> None:
    monkeypatch.setattr(jit, "AVAILABLE", False)
    assert main(["run", str(SPECS / "paper.yaml"), "--engine", "fast", "--out", str(tmp_path), "--no-report"]) == 2
    err = capsys.readouterr().err
    assert "the fast engine needs numba: pip install 'ltlcraft[fast]'" in err and "Traceback" not in err
    assert not compiled("auto")
