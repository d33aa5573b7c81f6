"""`ltlcraft convert IN OUT`: convert a trace between JSON Lines and the columnar format."""
from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `convert` subcommand."""
    p = sub.add_parser(
        "convert", help="convert a trace between JSON Lines (.jsonl, .jsonl.gz) and columnar (.npz)",
        description="Read the trace IN, check it as `ltlcraft verify` would, and write it to OUT in the "
        "format OUT's name gives: .jsonl or .jsonl.gz (JSON Lines, the interchange format) or .npz "
        "(columnar: the same trace as NumPy arrays, read many times faster). A trace `ltlcraft run` "
        "wrote converts to .npz and back byte for byte. OUT is written atomically.",
        epilog="Exit codes: 0 converted, 2 bad input (unknown suffix, unreadable or malformed trace, "
        "OUT the same file as IN, unwritable OUT).")
    p.add_argument("src", metavar="IN", help="trace to read (.jsonl, .jsonl.gz or .npz)")
    p.add_argument("dst", metavar="OUT", help="trace to write (.jsonl, .jsonl.gz or .npz)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Convert; print what was written."""
    from ltlcraft.trace.convert import convert

    out = convert(args.src, args.dst)
    print(f"{args.src} -> {out}")
    return 0
