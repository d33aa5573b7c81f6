"""Hypothesis settings for the whole suite: no per-example deadline (a loaded 2-core CI machine
is not a correctness signal), and in CI (`CI` set) a derandomized, database-free run so a landing
never depends on which examples happened to be drawn; locally examples stay random. Also the
session fixture of the physically valid synthetic trace (`physical.py`) and of a real run's trace."""
from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile("dev", deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("ci", parent=settings.get_profile("dev"), derandomize=True, database=None)
settings.load_profile("ci" if os.environ.get("CI") else "dev")


@pytest.fixture(scope="session")
def physical_trace_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The physically valid synthetic trace of `physical.py` (certified, every check passing)."""
    from physical import physical_trace

    return physical_trace(tmp_path_factory.mktemp("physical") / "shuttle.jsonl")


@pytest.fixture(scope="session")
def trace(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One real run of the paper's mission, one suffix cycle per agent (about 95 s simulated)."""
    from ltlcraft.cli import main

    out = tmp_path_factory.mktemp("run")
    spec = Path(__file__).parents[1] / "specs" / "paper.yaml"
    assert main(["run", str(spec), "-o", str(out), "--cycles", "1", "--no-report"]) == 0
    return out / "trace.jsonl"
