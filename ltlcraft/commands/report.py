"""`ltlcraft report TRACE [--out DIR] [--format png|pdf|svg] [--dpi N] [--size column|page] [--legs 1-5,8] [--gif]`:
figures and a self-contained HTML page for a trace."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ltlcraft.commands.args import positive_int
from ltlcraft.fsutil import check_folder

FORMATS = ("png", "pdf", "svg")  # ltlcraft.report.style.ImageFormat, without importing matplotlib here
SIZES = ("column", "page")       # ltlcraft.report.style.PaperSize


def legs_list(text: str) -> frozenset[int]:
    """`--legs 1-5,8`: leg numbers and ranges (argparse turns a ValueError into exit 2)."""
    from ltlcraft.report.style import parse_legs

    try:
        return parse_legs(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the `report` subcommand."""
    p = subparsers.add_parser(
        "report", help="draw a trace's figures and its self-contained HTML report",
        description="Draw snapshots (one panel per leadership leg, as the paper's Fig. 1), trajectory, "
        "forces, sync, timeline and limits from a trace, at the printed width of a paper's column or page with "
        "fonts of at least 8 pt, and report.html, one page with the figures embedded, the verification, "
        "the legs, the plans and the mission as a spec file.",
        epilog="Exit codes: 0 report written, 2 bad input (unreadable or damaged trace, output not a folder, "
        "no chosen leg in the run).")
    p.add_argument("trace", type=Path, metavar="TRACE", help="a trace written by `ltlcraft run` (.jsonl or .jsonl.gz)")
    p.add_argument("-o", "--out", type=Path, metavar="DIR",
                   help="output folder (default: reports/<mission name>/)")
    p.add_argument("--format", choices=FORMATS, default="png",
                   help="figure files: png, or vector pdf or svg (default: png; the page embeds PNG or SVG)")
    p.add_argument("--dpi", type=positive_int, default=200, metavar="N", help="PNG resolution (default: 200)")
    p.add_argument("--size", choices=SIZES, default="page",
                   help="printed width: column (3.5 in) or page (7 in; default)")
    p.add_argument("--legs", type=legs_list, metavar="LIST",
                   help="legs the snapshots and sync zooms show, e.g. 1-5,8 (default: all, with the start)")
    p.add_argument("--gif", action="store_true", help="also write animation.gif (at most 200 frames)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the report into `--out` (default: where `ltlcraft run` writes) and print the page's path."""
    from ltlcraft.commands.run import FigureProgress, default_out_dir  # the folder `ltlcraft run` writes to
    from ltlcraft.errors import SpecError
    from ltlcraft.report.build import build_report
    from ltlcraft.report.data import load_run
    from ltlcraft.report.style import FigureStyle, ImageFormat, PaperSize

    run = load_run(args.trace)
    if args.legs is not None and not any(leg.index in args.legs for leg in run.legs):
        raise SpecError(f"--legs: none of the chosen legs is in {args.trace} (it has legs 1-{len(run.legs)})")
    out = check_folder(args.out if args.out is not None else default_out_dir(run.name))
    style = FigureStyle(PaperSize(args.size), args.dpi, args.legs)
    progress = FigureProgress(sys.stderr) if sys.stderr.isatty() else None
    try:
        page = build_report(args.trace, out, gif=args.gif, run=run, style=style, fmt=ImageFormat(args.format),
                            progress=progress)
    finally:
        if progress is not None:
            progress.clear()
    print(page)
    return 0
