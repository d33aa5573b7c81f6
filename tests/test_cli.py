"""The CLI front: lazy command loading, help listing, exit codes of the front itself."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from ltlcraft.cli import COMMANDS, build_parser, main


def _subparsers(parser):  # type: ignore[no-untyped-def]
    return next(a for a in parser._actions if a.dest == "command")


def test_listing_matches_each_modules_own_help() -> None:
    """The summaries `ltlcraft --help` shows without importing a module are the modules' own."""
    full = _subparsers(build_parser())
    shown = {a.dest: a.help for a in full._choices_actions}
    assert shown == COMMANDS


def test_choosing_a_command_imports_only_that_module() -> None:
    code = ("import sys; from ltlcraft.cli import main; rc = main(['eval', 'a', '--word', 'cycle{a}']); "
            "heavy = [m for m in ('scipy', 'matplotlib', 'ltlcraft.mission.product', 'ltlcraft.sim.world') "
            "if m in sys.modules]; print(rc, heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip().splitlines()[-1] == "0 []"


def test_no_command_prints_help_and_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 2
    err = capsys.readouterr().err
    for name in COMMANDS:
        assert name in err


def test_unknown_command_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["frobnicate"])
    assert exc.value.code == 2
    assert "invalid choice" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [
    ["compile", "specs/paper.yaml"],
    ["run", "specs/paper.yaml", "--duration", "1", "--no-report", "--out", "{tmp}/run"],
    ["verify", "{trace}", "--min-cycles", "1"],
])
def test_commands_without_figures_import_no_matplotlib(argv: list[str], tmp_path) -> None:
    """`compile`, `run --no-report` and `verify` never import matplotlib (2 s of imports)."""
    root = Path(__file__).resolve().parents[1]
    trace = tmp_path / "run" / "trace.jsonl"
    if "{trace}" in argv:
        assert main(["run", str(root / "specs/paper.yaml"), "--duration", "1", "--no-report",
                     "--out", str(tmp_path / "run")]) == 0
    args = [a.replace("{tmp}", str(tmp_path)).replace("{trace}", str(trace)) for a in argv]
    code = ("import sys; from ltlcraft.cli import main; code = main(sys.argv[1:]); "
            "sys.exit(10 + code if 'matplotlib' in sys.modules else code)")
    done = subprocess.run([sys.executable, "-c", code, *args], cwd=root, capture_output=True, text=True)
    assert done.returncode in (0, 1), done.stderr   # (a 1 s run need not pass verification: 1)


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="counts threads through Linux's /proc")
@pytest.mark.parametrize(("command", "user", "one"), [
    ("verify", None, True),                       # no BLAS in `verify`: OpenBLAS asked for one thread
    ("verify", "OPENBLAS_NUM_THREADS=2", False),  # the user's choice stands
    ("verify", "OMP_NUM_THREADS=2", False),
    ("translate", None, False),                   # other commands keep OpenBLAS's default
])
def test_blas_threads_only_for_commands_without_blas(command: str, user: str | None, one: bool) -> None:
    """`NO_BLAS` commands set OPENBLAS_NUM_THREADS=1 before numpy starts its thread pool, unless
    the user set a thread count; the threads numpy leaves running show it."""
    import os

    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS",
                                                             "OMP_NUM_THREADS")}
    if user:
        key, value = user.split("=")
        env[key] = value
    code = ("import os, sys; from ltlcraft.cli import main\n"
            "try:\n    main([sys.argv[1], '--help'])\nexcept SystemExit:\n    pass\n"
            "import numpy\nprint(os.environ.get('OPENBLAS_NUM_THREADS'), len(os.listdir('/proc/self/task')))")
    out = subprocess.run([sys.executable, "-c", code, command], env=env, capture_output=True, text=True,
                         check=True).stdout.splitlines()[-1].split()   # (after the help text)
    assert (out[0] == "1") is (one and user is None)
    assert (int(out[1]) == 1) is one or os.cpu_count() == 1
