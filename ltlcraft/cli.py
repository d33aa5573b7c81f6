"""argparse front end: one subcommand per module in `ltlcraft.commands`.

Exit codes follow Spot: 0 success, 1 negative verdict (no plan, violated trace), 2 bad input.
"""
from __future__ import annotations

import argparse
import atexit
import importlib
import os
import sys
from collections.abc import Sequence

from ltlcraft import __version__
from ltlcraft.errors import LtlcraftError

# Each name is a module `ltlcraft.commands.<name>` exposing `register(subparsers)`, which adds its
# parser and sets `func(args) -> int` as the default. Only the chosen command's module is imported
# (the others would pull in numpy/scipy for nothing: `ltlcraft eval` must start fast); the line here
# is what `ltlcraft --help` lists.
COMMANDS: dict[str, str] = {
    "compile": "plan each agent's cost-optimal lasso for a mission file",
    "run": "compile the plans and co-simulate the mission",
    "verify": "verify a recorded trace: validity, contact, protocol, LTL verdict per agent",
    "monitor": "monitor each agent's goal online from provide events (JSON Lines on stdin)",
    "export": "write a trace as a rosbag2-compatible MCAP file (Foxglove, ROS 2)",
    "convert": "convert a trace between JSON Lines (.jsonl, .jsonl.gz) and columnar (.npz)",
    "report": "draw a trace's figures and its self-contained HTML report",
    "sweep": "Monte Carlo runs over noise, parameters and faults, each verified",
    "translate": "translate LTL formulas to Büchi automata",
    "cross": "cross-check ltlcraft's automata against other LTL translators",
    "eval": "evaluate an LTL formula on an ultimately periodic word",
    "schema": "print the JSON Schema of mission files",
    "example": "list the example missions shipped with ltlcraft, or copy one",
}
# Commands whose work uses no BLAS. When numpy is first imported OpenBLAS starts one thread per
# core, which costs CPU time (~0.02 s on a 2-core machine, measured by bench/verify.py: a
# twentieth of `ltlcraft verify` of an hour's .npz trace) for threads these commands never use;
# so they ask for one, when numpy is not imported yet (a process's start, where the setting takes
# effect; never a caller's environment changed for nothing) and the user chose no thread count.
# The commands doing linear algebra keep OpenBLAS's default.
NO_BLAS = frozenset({"verify"})
BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS")   # (OpenBLAS reads these)


def _chosen(argv: Sequence[str]) -> str | None:
    """The subcommand named in `argv` (the first argument that is not an option), if any."""
    for arg in argv:
        if not arg.startswith("-"):
            return arg if arg in COMMANDS else None
    return None


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser with `command` fully registered (all of them when None); kept separate so tests
    and docs can inspect it."""
    parser = argparse.ArgumentParser(
        prog="ltlcraft",
        description="LTL missions for two robots carrying one object: "
        "translate formulas, compile plans, co-simulate, verify traces.",
        epilog="Exit codes: 0 success, 1 negative result (no plan / trace violates its goal), 2 bad input, "
        "3 internal error (a bug). Run `ltlcraft COMMAND --help` for a command's options and defaults.",
    )
    parser.add_argument("--version", action="version", version=f"ltlcraft {__version__}")
    parser.add_argument("--debug", action="store_true", help="show a traceback on errors (before COMMAND)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, summary in COMMANDS.items():
        if command is None or name == command:
            importlib.import_module(f"ltlcraft.commands.{name}").register(sub)
        else:
            sub.add_parser(name, help=summary)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Parse `argv`, run the subcommand, and map user errors to exit code 2 (1 for negative results)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    command = _chosen(argv)
    if command in NO_BLAS and "numpy" not in sys.modules and not any(name in os.environ for name in BLAS_THREADS):
        os.environ["OPENBLAS_NUM_THREADS"] = "1"
    parser = build_parser(command or "")
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        print("ltlcraft: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `ltlcraft translate ... | head`: the reader left; not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Exception as err:
        if args.debug:
            raise
        message, code = _describe(err)
        print(f"ltlcraft {args.command}: {message}", file=sys.stderr)
        return code


def _describe(err: Exception) -> tuple[str, int]:
    """The one-line message and exit code for an error: user errors as they are, resource limits
    as bad input, anything else as a bug (never a traceback unless --debug)."""
    if isinstance(err, LtlcraftError):
        return str(err), int(getattr(err, "exit_code", 2))
    if isinstance(err, RecursionError):
        return "input nested too deeply to process", 2
    if isinstance(err, MemoryError):
        return "out of memory (the input is too large)", 2
    bug = (f"internal error ({type(err).__name__}: {err}); this is a bug: please report it with the "
           "traceback that `ltlcraft --debug ...` prints")
    return bug, 3


# Commands whose process ends as soon as their output is out (see `entrypoint`): their work
# leaves nothing behind but what they printed and the files they wrote atomically before returning.
QUICK_EXIT = frozenset({"verify"})


# Commands that keep the optional `regex` module out of their process: lark imports it when it is
# installed (~0.014 s of `ltlcraft verify`'s CPU time) but uses it only for `Lark(regex=True)`,
# which ltlcraft never asks (its formula grammar's terminals are plain `re` patterns, and the
# parser's scanner is its own); a process-level choice, like NO_BLAS, never a caller's.
NO_REGEX = frozenset({"verify"})


def entrypoint() -> None:
    """Console-script and `python -m ltlcraft` target: the process-level setting of NO_REGEX, then
    `main`. For the commands of QUICK_EXIT the process exits without the interpreter's teardown
    (freeing every module, object and array one by one: ~0.045 s CPU after `ltlcraft verify` of an
    hour's trace, a tenth of its work) once stdout and stderr are flushed and the exit handlers
    have run: nothing is lost. Should a flush fail (a closed pipe), the ordinary exit reports it
    as it always does."""
    command = _chosen(sys.argv[1:])
    if command in NO_REGEX and "regex" not in sys.modules:
        sys.modules["regex"] = None   # type: ignore[assignment]  # (`import regex` then raises ImportError)
    code = main()
    if command in QUICK_EXIT:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        except Exception:   # (the ordinary exit below meets the same failure and reports it)
            raise SystemExit(code) from None
        atexit._run_exitfuncs()
        os._exit(code)
    raise SystemExit(code)
