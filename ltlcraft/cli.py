"""argparse front end: one subcommand per module in `ltlcraft.commands`.

Exit codes follow Spot: 0 success, 1 negative verdict (no plan, violated trace), 2 bad input.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

from ltlcraft import __version__
from ltlcraft.errors import LtlcraftError

# Each name is a module `ltlcraft.commands.<name>` exposing `register(subparsers)`, which adds its
# parser and sets `func(args) -> int` as the default.
COMMANDS: tuple[str, ...] = ("eval", "translate", "report", "compile", "schema", "run", "verify", "sweep")


def build_parser() -> argparse.ArgumentParser:
    """The full parser; kept separate so tests and docs can inspect it."""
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
    for name in COMMANDS:
        importlib.import_module(f"ltlcraft.commands.{name.replace('-', '_')}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Parse `argv`, run the subcommand, and map user errors to exit code 2 (1 for negative results)."""
    parser = build_parser()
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


def entrypoint() -> None:
    """Console-script target."""
    raise SystemExit(main())
