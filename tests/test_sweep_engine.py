"""Sweeps end to end on short runs: engines agree, the CLI writes its files, a run replays alone."""
from __future__ import annotations

import json
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from ltlcraft.cli import main
from ltlcraft.mission.spec import load_mission
from ltlcraft.sweep.engine import Task, run_task, run_tasks
from ltlcraft.sweep.params import parse_vary, run_seed

SPEC = Path(__file__).resolve().parents[1] / "specs" / "paper.yaml"
SHORT = 12.0  # simulated seconds: the first leg and its provide


@pytest.fixture(scope="module")
def tasks() -> list[Task]:
    mission = load_mission(SPEC)
    mission = replace(mission, simulation=replace(mission.simulation, duration=SHORT, cycles=1))
    ranges = (parse_vary("simulation.noise.scale=1:3"), parse_vary("protocol.w2=1:4"))
    return [Task(mission, i, run_seed(5, i), ranges) for i in range(3)]


@pytest.fixture(scope="module")
def inline(tasks: list[Task]) -> list:
    return run_tasks(tasks, workers=1)


def test_runs_differ_and_follow_their_seeds(inline: list, tasks: list[Task]) -> None:
    assert [r.index for r in inline] == [0, 1, 2]
    assert [r.seed for r in inline] == [t.seed for t in tasks]
    assert len({r.overrides["protocol.w2"] for r in inline}) == 3
    assert all(r.outcome == "timeout" and r.provides["A"] >= 1 for r in inline)


def test_process_pool_gives_the_same_records(inline: list, tasks: list[Task]) -> None:
    assert run_tasks(tasks, workers=2) == inline


def test_dask_cluster_gives_the_same_records(inline: list, tasks: list[Task]) -> None:
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp",
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        assert run_tasks(tasks, scheduler=cluster.scheduler_address) == inline


def test_cli_sweep_writes_summary_and_plot_and_a_run_replays(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                            inline: list) -> None:
    argv = ["sweep", str(SPEC), "--runs", "3", "--seed", "5", "--duration", str(SHORT), "--cycles", "1",
            "--vary", "simulation.noise.scale=1:3", "--vary", "protocol.w2=1:4", "--workers", "1",
            "--out", str(tmp_path)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "runs                         3" in out and "replay: ltlcraft sweep" in out
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["runs"] == 3 and summary["sweep"]["seed"] == 5
    assert [r["seed"] for r in summary["records"]] == [r.seed for r in inline]
    assert summary["records"][1]["overrides"] == inline[1].overrides
    assert (tmp_path / "success.png").read_bytes()[:4] == b"\x89PNG"
    replay = summary["worst"][0]["replay"]
    assert replay.endswith(f"--replay {summary['worst'][0]['index']}") and "--seed 5" in replay
    assert main([*argv, "--replay", "1"]) == 1  # a 12 s run certifies nothing: not a success
    shown = capsys.readouterr().out
    assert f"run 1: seed {inline[1].seed}" in shown and (tmp_path / "run-1.jsonl.gz").exists()


def test_replayed_run_equals_its_sweep_record(tmp_path: Path, tasks: list[Task], inline: list) -> None:
    again = run_task(replace(tasks[2], trace=str(tmp_path / "t.jsonl")))
    assert again == inline[2] and (tmp_path / "t.jsonl").exists()


@pytest.mark.parametrize(("argv", "fragment"), [
    (["--vary", "object.stifness=1:2"], "did you mean 'object.stiffness'"),
    (["--fault", "bias:agent=B"], "unknown agent 'B'"),
    (["--out", str(SPEC)], "exists and is not a folder"),
])
def test_bad_requests_exit_2(argv: list[str], fragment: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sweep", str(SPEC), *argv]) == 2
    assert fragment in capsys.readouterr().err


@pytest.mark.parametrize(("argv", "fragment"), [
    (["--runs", "0"], "argument --runs: expected a positive integer, got '0'"),
    (["--seed", "-1"], "argument --seed: expected a non-negative integer, got '-1'"),
    (["--workers", "0"], "argument --workers: expected a positive integer"),
    (["--replay", "-1"], "argument --replay: expected a non-negative integer"),
    (["--duration", "nan"], "argument --duration: expected a positive number of seconds"),
])
def test_bad_numbers_exit_2_before_anything_runs(argv: list[str], fragment: str,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as stop:
        main(["sweep", str(SPEC), *argv])
    assert stop.value.code == 2 and fragment in capsys.readouterr().err


def test_scheduler_without_dask_exits_2(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
                                        tmp_path: Path) -> None:
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    argv = ["sweep", str(SPEC), "--runs", "1", "--duration", "1", "--scheduler", "tcp://127.0.0.1:1",
            "--out", str(tmp_path)]
    assert main(argv) == 2
    assert "pip install 'ltlcraft[dask]'" in capsys.readouterr().err
    assert not (tmp_path / "summary.json").exists()


def test_an_interrupted_sweep_keeps_its_finished_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                     inline: list, capsys: pytest.CaptureFixture[str]) -> None:
    from ltlcraft.commands import sweep as command

    def first_then_interrupt(tasks, *, on_result, **_):  # type: ignore[no-untyped-def]
        on_result(inline[0])
        raise KeyboardInterrupt

    monkeypatch.setattr(command, "run_tasks", first_then_interrupt)
    assert main(["sweep", str(SPEC), "--runs", "3", "--duration", "1", "--out", str(tmp_path)]) == 130
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["complete"] is False and summary["runs"] == 1
    assert "1 finished runs kept" in capsys.readouterr().err


def test_a_running_sweep_checkpoints_its_summary(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, inline: list) -> None:
    from ltlcraft.commands import sweep as command
    from ltlcraft.sweep.progress import SweepProgress

    monkeypatch.setattr(command, "CHECKPOINT", 0.0)
    sink = command._Sink(tmp_path / "summary.json", SweepProgress(3, enabled=False), agents=["A", "G"], request={},
                         replay="r {index}", rerun=None)
    for n, rec in enumerate(inline[:2], 1):
        sink(rec)
        summary = json.loads((tmp_path / "summary.json").read_text())
        assert summary["complete"] is False and summary["runs"] == n


def test_the_printed_replay_line_replays_a_run_past_the_default_count(tmp_path: Path,
                                                                      capsys: pytest.CaptureFixture[str]) -> None:
    """summary.json's replay line is the whole command: run 20 of a 21-run sweep replays from it
    alone and keeps its trace (without --runs it was refused: the default is 20 runs)."""
    import argparse
    import shlex

    from ltlcraft.commands.sweep import register, replay_command

    parser = argparse.ArgumentParser()
    register(parser.add_subparsers())
    args = parser.parse_args(["sweep", str(SPEC), "--runs", "21", "--duration", "2", "--out", str(tmp_path)])
    line = replay_command(args, 4).format(index=20)
    assert main(shlex.split(line)[1:]) == 1        # a 2 s run certifies nothing
    assert f"run 20: seed {run_seed(4, 20)}" in capsys.readouterr().out
    assert (tmp_path / "run-20.jsonl.gz").exists()
